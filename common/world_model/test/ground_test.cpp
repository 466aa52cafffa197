// The ground model: a floor below z = 0 and tilted, stray voxels under it, a table, a crate, a
// wall, unseen gaps; from an octree (truth) and from a dense view (the robot's map).
#include "test_util.hpp"
#include "vsearch/world_model/ground.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vsearch::world {
namespace {

constexpr double kRes = 0.1;

// A solid column at voxel (x, y): occupied from z = 0 up to top, free above it below z = free_to.
void solid_column(std::vector<test::VoxelSet>& voxels, int x, int y, int top, int free_to) {
  for (int z = 0; z <= top; ++z) voxels.push_back({x, y, z, VoxelState::kOccupied});
  for (int z = top + 1; z < free_to; ++z) voxels.push_back({x, y, z, VoxelState::kFree});
}

// A 6 x 4 m floor whose top is at -0.3 + 0.02 x (a slope of about 1 degree), one voxel thick;
// a table top at 0.7 m above it over x in [1, 2), a 0.4 m crate at x in [3, 3.5), y in [1, 1.5),
// a 2.5 m wall at x in [5, 5.1), stray voxels 1 m below the floor, a hole of unseen floor.
octomap::OcTree scene_tree() {
  octomap::OcTree t(kRes);
  auto floor_top = [](double x) { return -0.3 + 0.02 * x; };
  auto occ = [&](double x, double y, double z) { t.updateNode(octomap::point3d(x, y, z), true); };
  for (double x = 0.05; x < 6.0; x += kRes)
    for (double y = 0.05; y < 4.0; y += kRes) {
      const bool hole = x > 2.5 && x < 2.8 && y > 2.0 && y < 2.6;
      if (!hole) occ(x, y, floor_top(x) - 0.05);
      if (x > 1.0 && x < 2.0 && y > 1.0 && y < 2.0) occ(x, y, floor_top(x) + 0.65);
      if (x > 3.0 && x < 3.5 && y > 1.0 && y < 1.5)
        for (double z = 0.05; z < 0.4; z += kRes) occ(x, y, floor_top(x) + z);
      if (x > 5.0 && x < 5.1)
        for (double z = 0.05; z < 2.5; z += kRes) occ(x, y, floor_top(x) + z);
    }
  for (int i = 0; i < 20; ++i) occ(0.35 + 0.27 * i, 0.45 + 0.13 * i, -1.35);
  return t;
}

TEST(Ground, LargestFloorOfATruthIgnoresStraysTablesAndFindsSteps) {
  const octomap::OcTree t = scene_tree();
  const Surfaces s = surfaces_of(t, 0.0, 0.0, -2.0, 5.99, 3.99, 3.0);
  ASSERT_EQ(s.nx, 60);
  ASSERT_EQ(s.ny, 40);
  const GroundModel g = GroundModel::largest(s);
  ASSERT_FALSE(g.empty());
  auto floor_top = [](double x) { return -0.3 + 0.02 * x; };
  int checked = 0;
  for (double x = 0.15; x < 4.9; x += 0.3)
    for (double y = 0.15; y < 3.9; y += 0.3) {
      const bool crate = x > 2.9 && x < 3.6 && y > 0.9 && y < 1.6;
      if (crate) continue;
      const auto h = g.height_at(x, y);
      ASSERT_TRUE(h.has_value()) << x << ", " << y;
      EXPECT_NEAR(*h, floor_top(x), kRes + 1e-6) << x << ", " << y;  // not the table top, not a stray
      ++checked;
    }
  EXPECT_GT(checked, 150);
  // The crate's rim is a step of the floor, its top a floor of its own (region 1, not joined);
  // the hole inferred at the floor's height; under the table the floor.
  int ix, iy;
  ASSERT_TRUE(g.cell_of(3.05, 1.25, ix, iy));
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kStep);
  EXPECT_EQ(g.region(ix, iy), 0);
  ASSERT_TRUE(g.cell_of(3.25, 1.25, ix, iy));
  EXPECT_NE(g.region(ix, iy), 0);
  EXPECT_NEAR(g.height(ix, iy), floor_top(3.25) + 0.4, kRes + 1e-6);
  ASSERT_TRUE(g.cell_of(2.65, 2.35, ix, iy));
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kInferred);
  EXPECT_NEAR(g.height(ix, iy), floor_top(2.65), 2 * kRes);
  ASSERT_TRUE(g.cell_of(1.5, 1.5, ix, iy));
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kFloor);
  EXPECT_EQ(g.region(ix, iy), 0);
  // Beyond the wall the floor goes on (the wall is walked under as far as the ground goes: its
  // top is out of reach; the band of the projection makes it an obstacle).
  const auto beyond = g.height_at(5.55, 2.0);
  ASSERT_TRUE(beyond.has_value());
  EXPECT_NEAR(*beyond, floor_top(5.55), kRes + 1e-6);
  EXPECT_NEAR(g.median_floor(), floor_top(3.0), 0.1);
}

TEST(Ground, GrowFromTheRobotsFeetOnADenseView) {
  OccupancyMap map(MapParams{kRes});
  std::vector<test::VoxelSet> voxels;
  // Floor voxels at z index -4 (centre -0.35, its top face -0.3), free above, with a 1 m unseen gap at x 20..29
  // where the floor then continues 0.1 m higher (a slope seen again), and a stray at z -14.
  for (int x = 0; x < 50; ++x)
    for (int y = 0; y < 10; ++y) {
      if (x >= 20 && x < 30) continue;
      const int zf = x >= 30 ? -3 : -4;
      voxels.push_back({x, y, zf, VoxelState::kOccupied});
      for (int z = zf + 1; z < zf + 10; ++z) voxels.push_back({x, y, z, VoxelState::kFree});
    }
  voxels.push_back({25, 5, -14, VoxelState::kOccupied});
  test::set_voxels(map, voxels);
  const DenseView v = DenseView::of(map, Box{{0.0, 0.0, -2.0}, {5.0, 1.0, 1.0}});
  const Surfaces s = surfaces_of(v);
  const GroundModel g = GroundModel::grow(s, 0.55, 0.55, -0.3);
  ASSERT_FALSE(g.empty());
  EXPECT_NEAR(*g.height_at(0.55, 0.55), -0.35, 1e-5);  // the floor voxel's centre
  EXPECT_NEAR(*g.height_at(2.55, 0.55), -0.35, 1e-5);  // inferred over the gap, not the stray
  int ix, iy;
  ASSERT_TRUE(g.cell_of(2.55, 0.55, ix, iy));
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kInferred);
  EXPECT_NEAR(*g.height_at(4.05, 0.55), -0.25, 1e-5);  // the floor seen again, 0.1 higher
  ASSERT_TRUE(g.cell_of(4.05, 0.55, ix, iy));
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kFloor);
  // A seed outside the grid: empty.
  EXPECT_TRUE(GroundModel::grow(s, 50.0, 0.5, 0.0).empty());
}

// A box on the floor a little higher than the robot steps (0.15 m at 5 cm: three voxels above the
// floor's top voxel), whose side seen at a graze leaves a surface one voxel up on its rim: one-voxel
// steps up, floor to rim to top, are each allowed, but together they rise faster than any slope the
// robot walks. The top is not the floor (small_room seed 12 walked into the target that way).
TEST(Ground, AStairOfVoxelsUpABoxIsNoFloor) {
  OccupancyMap map(MapParams{0.05});
  std::vector<test::VoxelSet> voxels;
  for (int x = 0; x < 40; ++x)
    for (int y = 0; y < 15; ++y) {
      const bool box = x >= 20 && x < 25 && y >= 5 && y < 10, rim = x == 19 && y >= 5 && y < 10;
      solid_column(voxels, x, y, box ? 2 : rim ? 1 : 0, 30);
    }
  test::set_voxels(map, voxels);
  const DenseView v = DenseView::of(map, Box{{0.0, 0.0, -0.5}, {2.0, 0.75, 1.5}});
  const GroundModel g = GroundModel::grow(surfaces_of(v), 0.3, 0.3, 0.0);
  ASSERT_FALSE(g.empty());
  int ix, iy;
  // The box: its rim a step (an obstacle), its inside not reached (unknown to the projection);
  // never floor at its top.
  ASSERT_TRUE(g.cell_of(1.025, 0.375, ix, iy));
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kStep);
  for (const double x : {1.075, 1.125, 1.175, 1.225}) {
    ASSERT_TRUE(g.cell_of(x, 0.375, ix, iy));
    EXPECT_TRUE(g.kind(ix, iy) == GroundModel::Kind::kStep || g.kind(ix, iy) == GroundModel::Kind::kNone) << x;
  }
  EXPECT_NEAR(*g.height_at(0.5, 0.375), 0.025, 1e-5);  // the floor before it
  EXPECT_NEAR(*g.height_at(1.6, 0.375), 0.025, 1e-5);  // and beyond
  // A ramp the robot walks (a voxel up every third cell, 1 in 3) is still floor all the way.
  OccupancyMap ramp(MapParams{0.05});
  voxels.clear();
  for (int x = 0; x < 40; ++x)
    for (int y = 0; y < 5; ++y) {
      const int top = x < 10 ? 0 : std::min((x - 10) / 3, 6);
      voxels.push_back({x, y, top, VoxelState::kOccupied});
      for (int z = top + 1; z < top + 20; ++z) voxels.push_back({x, y, z, VoxelState::kFree});
    }
  test::set_voxels(ramp, voxels);
  const GroundModel r =
      GroundModel::grow(surfaces_of(DenseView::of(ramp, Box{{0.0, 0.0, -0.5}, {2.0, 0.25, 1.5}})), 0.2, 0.1, 0.0);
  ASSERT_TRUE(r.cell_of(1.7, 0.1, ix, iy));
  EXPECT_EQ(r.kind(ix, iy), GroundModel::Kind::kFloor);
  EXPECT_NEAR(r.height(ix, iy), 0.325, 1e-5);
}

// The same box turned on the floor (office random seed 17 walked into the target so): its rim seen
// at a graze runs along the box's side, so the growth climbs the rim cell after cell, each a slow
// rise from the last, and onto the top from the rim's far end. The top stands two voxels above the
// floor cells beside it: measured from those, it is no floor.
TEST(Ground, ABoxClimbedAlongItsRimIsNoFloor) {
  for (const int turn : {0, 1, 2, 3}) {
    OccupancyMap map(MapParams{0.05});
    std::vector<test::VoxelSet> voxels;
    for (int x = 0; x < 40; ++x)
      for (int y = 0; y < 40; ++y) {
        const int u = x - 20, v = y - 20;
        const int a = (turn % 2 ? v : u) * (turn < 2 ? 1 : -1), b = (turn % 2 ? u : v) * (turn < 2 ? 1 : -1);
        const bool box = std::abs(a) + std::abs(b) <= 3,
                   rim = !box && a < 0 && std::abs(a) + std::abs(b) == 4;
        solid_column(voxels, x, y, box ? 2 : rim ? 1 : 0, 30);
      }
    test::set_voxels(map, voxels);
    const DenseView v = DenseView::of(map, Box{{0.0, 0.0, -0.5}, {2.0, 2.0, 1.5}});
    const GroundModel g = GroundModel::grow(surfaces_of(v), 0.1, 0.1, 0.0);
    ASSERT_FALSE(g.empty());
    int floors_on_top = 0;
    for (int x = 17; x <= 23; ++x)
      for (int y = 17; y <= 23; ++y)
        if (std::abs(x - 20) + std::abs(y - 20) <= 3 && g.kind(x, y) == GroundModel::Kind::kFloor)
          ++floors_on_top;
    EXPECT_EQ(floors_on_top, 0) << "turn " << turn;
    EXPECT_NEAR(*g.height_at(1.9, 1.9), 0.025, 1e-5);  // the floor beyond
  }
}

// A box on the floor whose top is two voxels up, its rim one voxel up and, between the rim and the
// top, columns never seen (small room random seed 5 walked into the target so): the growth carries
// the rim's height across the unseen columns, rising slowly enough, and steps onto the top from
// there. The top is a patch raised above the floor around it, smaller than the body's footprint:
// no floor to stand on but an obstacle. A platform of the same height, larger than the footprint
// and reached by a ramp, stays floor, and so does a floor seen with noise (measured from the
// lowest floor around, a row of columns a voxel high beside columns a voxel low was a bump: lab
// oracle seed 6 found such rows across the room, inflated them and was refused 20 times).
TEST(Ground, ARaisedPatchSmallerThanTheBodyIsNoFloor) {
  OccupancyMap map(MapParams{0.05});
  std::vector<test::VoxelSet> voxels;
  for (int x = 0; x < 80; ++x)
    for (int y = 0; y < 40; ++y) {
      const bool box = x >= 22 && x < 26 && y >= 5 && y < 10, unseen = x >= 20 && x < 22 && y >= 5 && y < 10;
      const bool rim = (x == 19 && y >= 4 && y <= 10) || ((y == 4 || y == 10) && x >= 19 && x < 22);
      // the platform, 1.5 x 1.5 m at x in [60, 80), y in [10, 40), and its ramp, a voxel up every 8 cells
      const int platform = x >= 44 && y >= 10 ? std::min((x - 44) / 8, 2) : 0;
      if (unseen) continue;
      // Floor seen with noise at x in [2, 40), y in [20, 40): every fifth column's surface a voxel
      // low, and a diagonal row of columns a voxel high (a graze): nothing there is a bump.
      if (x >= 2 && x < 40 && y >= 20 && x + y != 45 && (x * 7 + y * 3) % 5 == 0) {
        voxels.push_back({x, y, -1, VoxelState::kOccupied});
        for (int z = 0; z < 30; ++z) voxels.push_back({x, y, z, VoxelState::kFree});
        continue;
      }
      if (x >= 2 && x < 40 && y >= 20 && x + y == 45) {
        solid_column(voxels, x, y, 1, 30);
        continue;
      }
      if (box) {  // seen from above only: its top voxel and the free space over it
        voxels.push_back({x, y, 2, VoxelState::kOccupied});
        for (int z = 3; z < 30; ++z) voxels.push_back({x, y, z, VoxelState::kFree});
        continue;
      }
      solid_column(voxels, x, y, rim ? 1 : platform, 30);
    }
  test::set_voxels(map, voxels);
  const DenseView v = DenseView::of(map, Box{{0.0, 0.0, -0.5}, {4.0, 2.0, 1.5}});
  const Surfaces s = surfaces_of(v);
  auto floors_on_top = [](const GroundModel& g) {
    int n = 0;
    for (int x = 22; x < 26; ++x)
      for (int y = 5; y < 10; ++y) n += g.kind(x, y) == GroundModel::Kind::kFloor;
    return n;
  };
  GroundParams without;
  without.body_area = 0.0;
  const GroundModel before = GroundModel::grow(s, 0.1, 0.1, 0.0, without);
  ASSERT_FALSE(before.empty());
  EXPECT_EQ(floors_on_top(before), 20);  // the way the box's top was taken for the floor
  const GroundModel g = GroundModel::grow(s, 0.1, 0.1, 0.0);
  EXPECT_EQ(floors_on_top(g), 0);
  for (int x = 22; x < 26; ++x)
    for (int y = 5; y < 10; ++y) {
      EXPECT_EQ(g.kind(x, y), GroundModel::Kind::kStep) << x << ", " << y;
      EXPECT_NEAR(g.height(x, y), 0.025, 1e-5);  // at the floor beside it: an obstacle above that
    }
  EXPECT_NEAR(*g.height_at(0.5, 0.375), 0.025, 1e-5);  // the floor before the box and beyond
  EXPECT_NEAR(*g.height_at(1.6, 0.375), 0.025, 1e-5);
  int noisy_steps = 0;
  for (int x = 2; x < 40; ++x)
    for (int y = 20; y < 40; ++y) noisy_steps += g.kind(x, y) == GroundModel::Kind::kStep;
  EXPECT_EQ(noisy_steps, 0) << "a floor seen with noise raises no bump";
  int ix, iy;
  ASSERT_TRUE(g.cell_of(3.5, 1.5, ix, iy));  // the platform: floor, two voxels up
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kFloor);
  EXPECT_NEAR(g.height(ix, iy), 0.125, 1e-5);
  ASSERT_TRUE(g.cell_of(3.05, 0.55, ix, iy));  // and its edge, raised above the floor beside it
  EXPECT_EQ(g.kind(ix, iy), GroundModel::Kind::kFloor);
}

TEST(Ground, AGridTooLargeIsRefusedByName) {
  octomap::OcTree t(0.05);
  t.updateNode(octomap::point3d(0, 0, 0), true);
  EXPECT_THROW(surfaces_of(t, -500, -500, -1, 500, 500, 1, 1'000'000), std::length_error);
}

}  // namespace
}  // namespace vsearch::world
