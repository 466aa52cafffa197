// The target belief on a real occupancy map: the prior's grid, visibility through the map
// (known free passes, unknown and occupied hide), a miss that lowers p only where the camera
// saw (not behind a wall, not outside the frustum), a detection that concentrates the mass
// near it and a second that confirms it, sum p = 1 after every update, bad input refused with
// p unchanged.
#include "vsearch/probability/target_belief.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace vsearch::probability {
namespace {

// A 4 x 2 x 2 m box; the camera at (0.2, 1, 1.4) looks along +x; a wall (occupied voxels) at
// x = 2.5 m for y in [0.5, 1.5], z in [0.8, 2.0], seen from the camera (free space up to it).
world::OccupancyMap seen_map() {
  world::OccupancyMap map;
  std::vector<Eigen::Vector3f> wall;
  for (float y = 0.5f; y <= 1.5f; y += 0.025f)
    for (float z = 0.8f; z <= 2.0f; z += 0.025f) wall.emplace_back(2.5f, y, z);
  map.insert_cloud({0.2, 1.0, 1.4}, wall, 6.0);
  return map;
}

TargetBeliefParams params() {
  TargetBeliefParams p;
  p.resolution = 0.1;
  p.z_max = 2.0;
  p.detector.rmin = 0.5;
  p.detector.rmax = 3.5;
  p.detector.rho_range = 3.5;  // b = p_max everywhere in range
  p.detector.p_max = 0.9;
  p.detector.z_head = 1.4;
  p.support_depth = 0;  // the Bayesian updates alone; SupportRule tests the rest
  return p;
}

TEST(TargetBelief, PriorIsUniformOverTheBoxUpToZMax) {
  TargetBelief b({0, 0, 0}, {4, 2, 3}, params());
  const auto& g = b.grid();
  EXPECT_EQ(g.nx, 40);
  EXPECT_EQ(g.ny, 20);
  EXPECT_EQ(g.nz, 20);  // 2 m of the 3
  EXPECT_NEAR(g.sum(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(g.p.front(), 1.0 / 16000);
  EXPECT_DOUBLE_EQ(g.p.back(), 1.0 / 16000);
  EXPECT_EQ(b.summary().version, 0u);
  EXPECT_FALSE(b.summary().has_position);
  EXPECT_THROW(TargetBelief({0, 0, 0}, {0, 2, 3}, params()), std::invalid_argument);
}

TEST(TargetBelief, VisibleOnlyThroughKnownFreeSpace) {
  const world::OccupancyMap map = seen_map();
  const Eigen::Vector3d cam(0.2, 1.0, 1.4);
  EXPECT_TRUE(TargetBelief::visible(map, cam, {2.0, 1.0, 1.4}));    // in front of the wall
  EXPECT_FALSE(TargetBelief::visible(map, cam, {3.0, 1.0, 1.4}));   // behind it
  EXPECT_FALSE(TargetBelief::visible(map, cam, {1.0, 1.0, 0.3}));   // below the rays: unknown on the way
  EXPECT_TRUE(TargetBelief::visible(map, cam, {2.45, 1.0, 1.4}));   // the wall's own surface voxels
}

TEST(TargetBelief, AMissLowersOnlyWhatTheCameraSaw) {
  const world::OccupancyMap map = seen_map();
  TargetBelief b({0, 0, 0}, {4, 2, 2}, params());
  const auto& g = b.grid();
  auto at = [&](double x, double y, double z) {
    const int ix = static_cast<int>(x / 0.1), iy = static_cast<int>(y / 0.1), iz = static_cast<int>(z / 0.1);
    return g.p[static_cast<std::size_t>(ix + g.nx * (iy + g.ny * iz))];
  };
  const double before_front = at(2.05, 1.05, 1.45), before_behind = at(3.05, 1.05, 1.45);
  ViewDetections v;
  v.view_id = 1;
  v.camera = {0.2, 1.0, 0.0, 0.0};
  const BeliefSummary s = b.update(v, map);
  EXPECT_EQ(s.version, 1u);
  EXPECT_FALSE(s.detected);
  EXPECT_GT(s.detection_prior, 0.0);
  EXPECT_NEAR(g.sum(), 1.0, 1e-9);
  // Seen in front of the wall: p (1 - 0.9) / N; behind it, or behind the camera: p / N.
  const double n = 1.0 - s.detection_prior;
  EXPECT_NEAR(at(2.05, 1.05, 1.45), before_front * 0.1 / n, 1e-15);
  EXPECT_NEAR(at(3.05, 1.05, 1.45), before_behind / n, 1e-15);
  EXPECT_NEAR(at(0.05, 0.05, 0.05), before_behind / n, 1e-15);
}

// The camera's view along +x with one detection at (2, 1, 0.9), likelihood 0.999, 40 inliers.
ViewDetections detection_view(std::uint64_t id) {
  ViewDetections v;
  v.view_id = id;
  v.camera = {0.2, 1.0, 0.0, 0.0};
  v.poses.push_back({Eigen::Vector3d(2.0, 1.0, 0.9), 0.999, 40});
  return v;
}

TEST(TargetBelief, DetectionsConcentrateTheMassAndConfirm) {
  const world::OccupancyMap map = seen_map();
  TargetBelief b({0, 0, 0}, {4, 2, 2}, params());
  ViewDetections v = detection_view(1);
  const BeliefSummary s1 = b.update(v, map);
  EXPECT_TRUE(s1.detected);
  EXPECT_TRUE(s1.has_position);
  EXPECT_EQ(s1.detections, 1u);
  EXPECT_EQ(s1.inliers, 40u);
  EXPECT_NEAR(s1.best.x(), 2.0, 1e-12);
  EXPECT_NEAR(b.grid().sum(), 1.0, 1e-9);
  // The mass near the detection against a brute-force sum over the grid.
  double brute = 0;
  for (std::size_t i = 0; i < b.grid().p.size(); ++i)
    if ((b.grid().centre(i) - Eigen::Vector3d(2.0, 1.0, 0.9)).norm() <= 0.25) brute += b.grid().p[i];
  EXPECT_NEAR(s1.confidence, brute, 1e-12);
  EXPECT_NEAR(b.mass_near({2.0, 1.0, 0.9}, 0.25), brute, 1e-12);
  // By hand: p_k(v) = p0 (1 - L + L k(v))^k / N_k, the kernel k(v) = exp(-|c(v) - x|^2 / (2 0.1^2)).
  auto expected = [&](int times) {
    double near = 0, all = 0;
    for (std::size_t i = 0; i < b.grid().p.size(); ++i) {
      const double d = (b.grid().centre(i) - Eigen::Vector3d(2.0, 1.0, 0.9)).norm();
      const double f = std::pow(1 - 0.999 + 0.999 * std::exp(-d * d / (2 * 0.1 * 0.1)), times);
      all += f;
      if (d <= 0.25) near += f;
    }
    return near / all;
  };
  EXPECT_NEAR(s1.confidence, expected(1), 1e-9);
  EXPECT_GT(s1.confidence, 0.4);  // from 0.003 under the prior (about 57 of 16000 voxels)
  v.view_id = 2;
  const BeliefSummary s2 = b.update(v, map);
  EXPECT_NEAR(s2.confidence, expected(2), 1e-9);
  EXPECT_GT(s2.confidence, 0.98);  // a second detection confirms it
  EXPECT_EQ(s2.detections, 2u);
  EXPECT_NEAR(b.grid().sum(), 1.0, 1e-9);
}

// A service restarted on its state directory goes on with the same belief: saved after a
// detection, loaded into a fresh prior, then both take the same next view to the same p; a
// truncated file, a foreign file and another grid's file are refused, the belief unchanged.
TEST(TargetBelief, SavedAndLoadedItGoesOnAsBefore) {
  const world::OccupancyMap map = seen_map();
  TargetBelief b({0, 0, 0}, {4, 2, 2}, params());
  ViewDetections v = detection_view(1);
  b.update(v, map);
  const std::string file = ::testing::TempDir() + "/belief.bel";
  b.save(file);
  TargetBelief c({0, 0, 0}, {4, 2, 2}, params());
  c.load(file);
  EXPECT_EQ(c.grid().p, b.grid().p);
  EXPECT_EQ(c.summary().detections, 1u);
  EXPECT_EQ(c.summary().version, b.summary().version);
  EXPECT_NEAR(c.summary().confidence, b.summary().confidence, 0);
  v.view_id = 2;
  const BeliefSummary sb = b.update(v, map), sc = c.update(v, map);
  EXPECT_EQ(c.grid().p, b.grid().p);
  EXPECT_EQ(sc.detections, 2u);
  EXPECT_EQ(sc.version, sb.version);
  EXPECT_DOUBLE_EQ(sc.confidence, sb.confidence);

  TargetBelief fresh({0, 0, 0}, {4, 2, 2}, params());
  const std::vector<double> prior = fresh.grid().p;
  {  // truncated: the first half of the file
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(file + ".half", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    std::ofstream(file + ".foreign", std::ios::binary) << "not a belief at all";
  }
  for (const std::string& bad : {file + ".half", file + ".foreign", file + ".missing"}) {
    EXPECT_THROW(fresh.load(bad), std::runtime_error) << bad;
    EXPECT_EQ(fresh.grid().p, prior) << bad;
  }
  TargetBelief other({0, 0, 0}, {3, 2, 2}, params());  // another box: another grid
  try {
    other.load(file);
    ADD_FAILURE() << "another grid's belief was loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("grid"), std::string::npos) << e.what();
  }
}

// A table top at z = 0.71 (x in [1.5, 2.5], y in [0.5, 1.5]) seen from the camera at (0.2, 1, 1.4).
world::OccupancyMap table_map() {
  world::OccupancyMap map;
  std::vector<Eigen::Vector3f> top;
  for (float x = 1.5f; x <= 2.5f; x += 0.025f)
    for (float y = 0.5f; y <= 1.5f; y += 0.025f) top.emplace_back(x, y, 0.71f);
  map.insert_cloud({0.2, 1.0, 1.4}, top, 6.0);
  return map;
}

// A target resting on the table would make the voxel at its centre occupied: where the map knows
// that voxel free, nothing rests there, even right above the support; the top itself (occupied)
// and what lies under it (unknown) still can hold it.
TEST(TargetBelief, SupportRuleNeedsTheCentreNotFree) {
  const world::OccupancyMap map = table_map();
  ASSERT_EQ(map.state_at({1.8, 1.0, 0.85}), world::VoxelState::kFree);
  ASSERT_EQ(map.state_at({1.8, 1.0, 0.78}), world::VoxelState::kFree);
  ASSERT_EQ(map.state_at({1.8, 1.0, 0.72}), world::VoxelState::kOccupied);
  ASSERT_EQ(map.state_at({1.8, 1.0, 0.30}), world::VoxelState::kUnknown);
  EXPECT_FALSE(TargetBelief::supported(map, {1.8, 1.0, 0.85}, 0.25));  // free, the top 0.15 m below
  EXPECT_FALSE(TargetBelief::supported(map, {1.8, 1.0, 0.78}, 0.25));  // free, just above the top
  EXPECT_TRUE(TargetBelief::supported(map, {1.8, 1.0, 0.72}, 0.25));   // the top's own voxel
  EXPECT_TRUE(TargetBelief::supported(map, {1.8, 1.0, 0.30}, 0.25));   // under the table: unknown
}

// Inside a wall (occupied from the floor up, seen from the camera at (0.2, 1, 1.4)) nothing rests:
// a voxel of the wall with the wall above it has no room for the object's top; the wall's own top
// (free above) is a support as any.
TEST(TargetBelief, SupportRuleLeavesOutSolidMatter) {
  world::OccupancyMap map;
  std::vector<Eigen::Vector3f> wall;
  for (float z = 0.025f; z <= 1.2f; z += 0.025f)
    for (float y = 0.5f; y <= 1.5f; y += 0.025f) wall.emplace_back(2.0f, y, z);
  map.insert_cloud({0.2, 1.0, 1.4}, wall, 6.0);
  const double x = 2.0;
  ASSERT_EQ(map.state_at({x, 1.0, 0.6}), world::VoxelState::kOccupied);
  ASSERT_EQ(map.state_at({x, 1.0, 0.9}), world::VoxelState::kOccupied);
  EXPECT_FALSE(TargetBelief::supported(map, {x, 1.0, 0.6}, 0.25));  // the wall goes on above
  EXPECT_FALSE(TargetBelief::supported(map, {x, 1.0, 0.3}, 0.25));
  const double top = 1.2 - 0.01;  // the wall's top voxel: nothing above it
  ASSERT_EQ(map.state_at({x, 1.0, top}), world::VoxelState::kOccupied);
  EXPECT_TRUE(TargetBelief::supported(map, {x, 1.0, top}, 0.25));
}

// Voxels the map knows to float in free space cannot hold the target: they keep
// kUnsupportedShare of p, the rest is renormalised.
TEST(TargetBelief, SupportRule) {
  const world::OccupancyMap map = seen_map();
  const Eigen::Vector3d cam(0.2, 1.0, 1.4);
  // In the free space the view crossed, free down to 0.25 m below: no support.
  EXPECT_FALSE(TargetBelief::supported(map, {1.5, 1.0, 1.45}, 0.25));
  // On the wall's top: occupied (the wall) within the depth; near the floor: unknown below.
  EXPECT_TRUE(TargetBelief::supported(map, {2.5, 1.0, 2.01}, 0.25));
  // At the wall's foot the wall goes on above: no room for the object.
  EXPECT_FALSE(TargetBelief::supported(map, {2.5, 1.0, 0.85}, 0.25));
  EXPECT_TRUE(TargetBelief::supported(map, {1.0, 1.0, 0.15}, 0.25));
  auto p = params();
  p.support_depth = 0.25;
  TargetBelief b({0, 0, 0}, {4, 2, 2}, p);
  const auto& g = b.grid();
  const std::size_t floating = static_cast<std::size_t>(15 + g.nx * (10 + g.ny * 14));  // (1.55, 1.05, 1.45)
  const std::size_t low = static_cast<std::size_t>(10 + g.nx * (10 + g.ny * 1));        // (1.05, 1.05, 0.15)
  ASSERT_FALSE(TargetBelief::supported(map, g.centre(floating), 0.25)) << g.centre(floating).transpose();
  ASSERT_TRUE(TargetBelief::supported(map, g.centre(low), 0.25));
  ViewDetections v;
  v.view_id = 1;
  v.camera = {0.2, 1.0, 0.0, -0.5};  // looking down, away from both voxels' rays that matter
  const double before = g.p[low];
  b.update(v, map);
  EXPECT_NEAR(g.p[floating] / g.p[low], TargetBelief::kUnsupportedShare, 1e-12);
  EXPECT_GT(g.p[low], before);  // the mass moved onto the voxels that can still hold it
  EXPECT_GT(b.unsupported(), 0u);
  EXPECT_NEAR(g.sum(), 1.0, 1e-9);
  // Once: a second view does not shrink it again.
  const double ratio = g.p[floating] / g.p[low];
  const std::uint64_t pruned = b.unsupported();
  v.view_id = 2;
  b.update(v, map);
  EXPECT_EQ(b.unsupported(), pruned);
  EXPECT_NEAR(g.p[floating] / g.p[low], ratio, 1e-12);
  (void)cam;
}

// A room 2 x 1 m at 5 cm, known everywhere but inside a closed box: the floor (z voxel 0)
// occupied, free above it up to 1.6 m; a box (x 1.4-1.9, y 0.25-0.75, z 0.05-0.65) whose shell is
// occupied and whose inside is unknown; a small target on the floor (x, y 0.3-0.45, z 0.05-0.15).
// A map at 5 cm from a voxel rule over [0, nx) x [0, ny) x [0, nz) (voxel 0 spans [0, 0.05)): the
// rule's free and occupied voxels set, its unknown ones left unknown.
world::OccupancyMap map_of(int nx, int ny, int nz, const std::function<world::VoxelState(int, int, int)>& state) {
  world::OccupancyMap map;
  world::MapDelta d;
  d.version = 1;
  d.resolution = map.resolution();
  for (int x = 0; x < nx; ++x)
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) {
        const world::VoxelState s = state(x, y, z);
        if (s == world::VoxelState::kUnknown) continue;
        world::VoxelUpdate u;
        u.key = octomap::OcTreeKey(static_cast<octomap::key_type>(32768 + x),
                                   static_cast<octomap::key_type>(32768 + y),
                                   static_cast<octomap::key_type>(32768 + z));
        u.state = s;
        u.log_odds =
            octomap::logodds(s == world::VoxelState::kOccupied ? map.params().clamp_max : map.params().clamp_min);
        d.voxels.push_back(u);
      }
  map.apply_delta(d);
  return map;
}

// The centre of map_of's voxel (x, y, z).
Eigen::Vector3d at(int x, int y, int z) { return {0.025 + 0.05 * x, 0.025 + 0.05 * y, 0.025 + 0.05 * z}; }

world::OccupancyMap room_with_a_closed_box() {
  return map_of(40, 20, 32, [](int x, int y, int z) {
    const bool in_box = x >= 28 && x < 38 && y >= 5 && y < 15 && z >= 1 && z <= 12;
    const bool shell = in_box && (x == 28 || x == 37 || y == 5 || y == 14 || z == 1 || z == 12);
    const bool target = x >= 6 && x <= 8 && y >= 6 && y <= 8 && z >= 1 && z <= 2;
    if (z == 0 || shell || target) return world::VoxelState::kOccupied;
    return in_box ? world::VoxelState::kUnknown : world::VoxelState::kFree;
  });
}

// A camera sees a voxel only from where the map leaves a way to it: the inside of a closed box
// is not exposed, its top, a seen floor, the target standing on it and a frontier are.
TEST(TargetBelief, ExposedVoxelsAreThoseACameraCouldSee) {
  const world::OccupancyMap map = room_with_a_closed_box();
  ASSERT_EQ(map.state_at(at(33, 10, 6)), world::VoxelState::kUnknown);
  EXPECT_TRUE(TargetBelief::exposed(map, at(3, 3, 0), 0.25));      // the floor, free above
  EXPECT_TRUE(TargetBelief::exposed(map, at(7, 7, 1), 0.25));      // the target: up through itself
  EXPECT_TRUE(TargetBelief::exposed(map, at(33, 10, 12), 0.25));   // the box's top
  EXPECT_FALSE(TargetBelief::exposed(map, at(33, 10, 6), 0.25));   // inside the box
  EXPECT_FALSE(TargetBelief::exposed(map, at(29, 10, 6), 0.25));   // inside, next to the shell
  EXPECT_FALSE(TargetBelief::exposed(map, at(33, 10, 11), 0.25));  // inside, under the lid
  EXPECT_FALSE(TargetBelief::exposed(map, at(33, 10, 1), 0.25));   // its bottom: not seen along the floor
  // The unknown beyond the room's end (x >= 2 m) is exposed at its frontier only.
  EXPECT_TRUE(TargetBelief::exposed(map, at(41, 10, 5), 0.25));
  EXPECT_FALSE(TargetBelief::exposed(map, at(50, 10, 5), 0.25));
  EXPECT_TRUE(TargetBelief::exposed(map, at(3, 3, 5), 0.25));  // free: nothing hides it
}

// The places are places of exposed mass: the closed box holds far more p than the target's
// column (it may be in there), yet its place holds only its rim's (its top may hold the target),
// and the target's column is a place.
TEST(TargetBelief, PlacesLeaveOutWhatNoViewCanSee) {
  const world::OccupancyMap map = room_with_a_closed_box();
  auto p = params();
  p.support_depth = 0.25;
  TargetBelief b({0, 0, 0}, {2, 1, 1}, p);
  ViewDetections v;
  v.view_id = 1;
  v.camera = {0.2, 0.5, 3.1, 0.0};  // looking at the wall behind it: a miss that sees none of them
  b.update(v, map);
  const auto& g = b.grid();
  auto mass_in = [&](double x0, double x1, double y0, double y1) {
    double m = 0;
    for (std::size_t i = 0; i < g.p.size(); ++i) {
      const Eigen::Vector3d c = g.centre(i);
      if (c.x() > x0 && c.x() < x1 && c.y() > y0 && c.y() < y1) m += g.p[i];
    }
    return m;
  };
  const double box = mass_in(1.4, 1.9, 0.25, 0.75), target = mass_in(0.3, 0.45, 0.3, 0.45);
  ASSERT_GT(target, 0);
  EXPECT_GT(box, 10 * target);
  bool target_place = false;
  for (const auto& pl : b.places()) {
    if (pl.position.x() > 1.4 && pl.position.x() < 1.9) {
      EXPECT_LT(pl.mass, 0.5 * box) << pl.position.transpose();
    }
    target_place |= std::hypot(pl.position.x() - 0.35, pl.position.y() - 0.35) < 0.11;
  }
  EXPECT_TRUE(target_place);
}

// The thing evidence: p on the voxels of a thing of the object's size is thing_evidence times p
// elsewhere, and a view of the thing's near side checks the whole thing (were the target that
// thing, its face would be there): the miss lowers even the voxel its top hides.
TEST(TargetBelief, ThingEvidenceAndItsMiss) {
  const world::OccupancyMap map = room_with_a_closed_box();
  const Eigen::Vector3d far(0.35, 0.35, 0.05);  // the target's voxel (7, 7, 1)
  ASSERT_TRUE(TargetBelief::thing_sized(map, far, 0.283, 0.25));
  EXPECT_FALSE(TargetBelief::thing_sized(map, {0.15, 0.15, 0.0}, 0.283, 0.25));  // the floor
  EXPECT_FALSE(TargetBelief::thing_sized(map, {1.425, 0.5, 0.35}, 0.283, 0.25));  // the box's side
  EXPECT_FALSE(TargetBelief::thing_sized(map, {1.625, 0.5, 0.625}, 0.283, 0.25));  // its lid
  const core::SensorConfiguration cam{1.3, 0.35, 3.14159265358979323846, -0.95};
  const Eigen::Vector3d origin = core::sensor_pose(cam, 1.4).translation();
  EXPECT_FALSE(TargetBelief::visible(map, origin, far));  // its top hides it
  EXPECT_TRUE(TargetBelief::visible(map, origin, far, 0.283));
  auto p = params();
  p.support_depth = 0.25;
  p.object_size = 0.283;
  p.thing_evidence = 50;
  TargetBelief b({0, 0, 0}, {2, 1, 1}, p);
  ViewDetections away;
  away.view_id = 1;
  away.camera = {0.2, 0.5, 3.1, 0.0};  // sees none of it
  b.update(away, map);
  const auto& g = b.grid();
  const std::size_t i = g.index(3, 3, 0),
                    floor_like = g.index(16, 4, 0);  // (0.35, 0.35, 0.05); (1.65, 0.45, 0.05)
  ASSERT_NEAR((g.centre(i) - far).norm(), 0.0, 1e-9);
  ASSERT_GT(g.p[floor_like], 0.0);  // the box's bottom: occupied, supported, no thing
  EXPECT_NEAR(g.p[i] / g.p[floor_like], 50.0, 1e-6);
  const double before = g.p[i];
  ViewDetections look;
  look.view_id = 2;
  look.camera = cam;
  b.update(look, map);
  EXPECT_LT(g.p[i], 0.5 * before);
}

// A box standing free is a thing, and so is one against a shelf's back panel; the panel, depth
// noise on its face and a partition with a hole through it are not.
TEST(TargetBelief, ThingsAreSmallAllRound) {
  const world::OccupancyMap map = map_of(26, 12, 32, [](int x, int y, int z) {
    const bool floor = z == 0, panel = y == 10 && z <= 30 && x < 20;
    const bool hole = (z >= 10 && z <= 13) || (z >= 4 && z <= 5);
    const bool partition = x >= 22 && x <= 23 && z <= 30 && !(y >= 3 && y <= 8 && hole);
    const bool box = x >= 5 && x <= 7 && y >= 4 && y <= 6 && z >= 1 && z <= 3;
    const bool by_panel = x >= 1 && x <= 3 && y >= 7 && y <= 9 && z >= 1 && z <= 3;
    const bool noise = x >= 12 && x <= 15 && y == 9 && z >= 10 && z <= 11;  // one voxel off the face
    return floor || panel || box || by_panel || noise || partition ? world::VoxelState::kOccupied
                                                                   : world::VoxelState::kFree;
  });
  EXPECT_TRUE(TargetBelief::thing_sized(map, at(6, 5, 2), 0.283, 0.25));   // the box
  EXPECT_TRUE(TargetBelief::thing_sized(map, at(5, 4, 1), 0.283, 0.25));
  EXPECT_TRUE(TargetBelief::thing_sized(map, at(2, 9, 2), 0.283, 0.25));  // the box against the panel
  EXPECT_TRUE(TargetBelief::thing_sized(map, at(1, 7, 1), 0.283, 0.25));
  EXPECT_FALSE(TargetBelief::thing_sized(map, at(13, 9, 11), 0.283, 0.25));  // noise on the panel's face
  EXPECT_FALSE(TargetBelief::thing_sized(map, at(2, 10, 5), 0.283, 0.25));  // the panel
  EXPECT_FALSE(TargetBelief::thing_sized(map, at(2, 10, 30), 0.283, 0.25));  // its top edge
  EXPECT_FALSE(TargetBelief::thing_sized(map, at(6, 5, 5), 0.283, 0.25));   // free above the box
  EXPECT_FALSE(TargetBelief::thing_sized(map, at(22, 5, 9), 0.283, 0.25));  // under a hole in the partition
}

TEST(TargetBelief, BadInputIsRefusedAndPKept) {
  const world::OccupancyMap map = seen_map();
  TargetBelief b({0, 0, 0}, {4, 2, 2}, params());
  const auto before = b.grid().p;
  ViewDetections v;
  v.view_id = 3;
  v.camera = {std::numeric_limits<double>::quiet_NaN(), 1.0, 0.0, 0.0};
  EXPECT_THROW(b.update(v, map), std::invalid_argument);
  v.camera = {0.2, 1.0, 0.0, 0.0};
  v.poses.push_back({Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 1, 1), 0.9, 20});
  EXPECT_THROW(b.update(v, map), std::invalid_argument);
  v.poses.back().position = {2, 1, 1};
  v.poses.back().likelihood = 1.5;
  EXPECT_THROW(b.update(v, map), std::invalid_argument);
  EXPECT_EQ(b.grid().p, before);
  EXPECT_EQ(b.summary().version, 0u);
}

}  // namespace
}  // namespace vsearch::probability
