// DenseView (incl. pruned blocks), boundary voxels and the 2D projection on hand-made maps.
#include "test_util.hpp"

#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/projection.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

namespace vsearch::world {
namespace {

using test::box;
using test::set_voxels;
constexpr VoxelState kF = VoxelState::kFree;
constexpr VoxelState kO = VoxelState::kOccupied;
constexpr VoxelState kU = VoxelState::kUnknown;

// The view of voxels [x0, x1] x ... (voxel i spans [0.05 i, 0.05 (i + 1)]).
DenseView view_of(const OccupancyMap& map, int x0, int x1, int y0, int y1, int z0, int z1) {
  const double r = map.resolution();
  Box b;
  b.min = Eigen::Vector3d(x0 * r, y0 * r, z0 * r);
  b.max = Eigen::Vector3d((x1 + 1) * r, (y1 + 1) * r, (z1 + 1) * r);
  return DenseView::of(map, b);
}

TEST(DenseView, GeometryOfTheBox) {
  OccupancyMap map;
  set_voxels(map, {{1, 2, 3, kO}, {0, 0, 0, kF}});
  const DenseView v = view_of(map, 0, 3, 0, 4, 0, 5);
  EXPECT_EQ(v.dims(), Eigen::Vector3i(4, 5, 6));
  EXPECT_TRUE(v.origin().isApprox(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(v.origin_key() == test::key_at(0, 0, 0));
  EXPECT_EQ(v.at(1, 2, 3), kO);
  EXPECT_EQ(v.at(0, 0, 0), kF);
  EXPECT_EQ(v.at(1, 1, 1), kU);
  EXPECT_EQ(v.at(-1, 0, 0), kU);
  EXPECT_EQ(v.at(4, 0, 0), kU);
  EXPECT_TRUE(v.center(1, 2, 3).isApprox(Eigen::Vector3d(0.075, 0.125, 0.175)));
  EXPECT_TRUE(v.key(1, 2, 3) == test::key_at(1, 2, 3));
  // region edges not on voxel boundaries grow outward
  Box b;
  b.min = Eigen::Vector3d(0.01, 0.01, 0.01);
  b.max = Eigen::Vector3d(0.06, 0.06, 0.06);
  EXPECT_EQ(DenseView::of(map, b).dims(), Eigen::Vector3i(2, 2, 2));
  // negative coordinates
  b.min = Eigen::Vector3d(-0.1, -0.1, -0.1);
  b.max = Eigen::Vector3d(0.0, 0.0, 0.0);
  const DenseView n = DenseView::of(map, b);
  EXPECT_EQ(n.dims(), Eigen::Vector3i(2, 2, 2));
  EXPECT_TRUE(n.origin().isApprox(Eigen::Vector3d(-0.1, -0.1, -0.1)));
  // of_known covers exactly the known voxels
  const DenseView k = DenseView::of_known(map);
  EXPECT_EQ(k.dims(), Eigen::Vector3i(2, 3, 4));
  EXPECT_EQ(k.at(1, 2, 3), kO);
}

TEST(DenseView, PrunedBlocksFillTheirVoxels) {
  // 32^3 free voxels with one occupied voxel, pruned into large leaves.
  OccupancyMap map;
  auto voxels = box(0, 31, 0, 31, 0, 31, kF);
  voxels.push_back({5, 6, 7, kO});
  set_voxels(map, voxels);
  const std::size_t before = map.octree().size();
  map.prune();
  EXPECT_LT(map.octree().size(), before / 10);
  std::size_t max_leaf = 0;
  for (auto it = map.octree().begin_leafs(), e = map.octree().end_leafs(); it != e; ++it)
    max_leaf = std::max<std::size_t>(max_leaf, 16 - it.getDepth());
  EXPECT_GE(max_leaf, 4u);  // a 16^3 block
  EXPECT_EQ(map.count(kF), 32u * 32 * 32 - 1);
  EXPECT_EQ(map.count(kO), 1u);
  const DenseView v = view_of(map, -2, 33, -2, 33, -2, 33);
  std::size_t n_free = 0, n_occ = 0;
  for (int z = 0; z < v.dims().z(); ++z)
    for (int y = 0; y < v.dims().y(); ++y)
      for (int x = 0; x < v.dims().x(); ++x) {
        const bool inside = x >= 2 && y >= 2 && z >= 2 && x < 34 && y < 34 && z < 34;
        const VoxelState s = v.at(x, y, z);
        if (!inside) {
          EXPECT_EQ(s, kU);
        }
        n_free += s == kF;
        n_occ += s == kO;
      }
  EXPECT_EQ(n_free, 32u * 32 * 32 - 1);
  EXPECT_EQ(n_occ, 1u);
  EXPECT_EQ(v.at(7, 8, 9), kO);
  // a view cutting a pruned block in the middle
  const DenseView part = view_of(map, 10, 20, 3, 4, 30, 35);
  EXPECT_EQ(part.at(0, 0, 0), kF);
  EXPECT_EQ(part.at(10, 1, 1), kF);
  EXPECT_EQ(part.at(0, 0, 2), kU);
  // the same through a pruned .bt written by OctoMap itself
  octomap::OcTree t(0.05);
  for (const auto& s : voxels) t.updateNode(test::key_at(s.x, s.y, s.z), s.state == kO, true);
  t.updateInnerOccupancy();
  std::stringstream bt;
  t.writeBinary(bt);  // prunes
  const OccupancyMap from_bt = OccupancyMap::from_bt_bytes(bt.str());
  EXPECT_EQ(view_of(from_bt, -2, 33, -2, 33, -2, 33).cells(), v.cells());
}

TEST(BoundaryVoxels, FreeBoxWithOneOccupiedVoxel) {
  OccupancyMap map;
  auto voxels = box(0, 4, 0, 4, 0, 4, kF);
  voxels.push_back({2, 2, 2, kO});
  set_voxels(map, voxels);
  const auto b = boundary_voxels(view_of(map, 0, 4, 0, 4, 0, 4));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0], Eigen::Vector3i(2, 2, 2));
}

TEST(BoundaryVoxels, UnknownNextToFree) {
  OccupancyMap map;
  set_voxels(map, {{0, 0, 0, kF}});
  const auto b = boundary_voxels(view_of(map, 0, 2, 0, 0, 0, 0));  // free, unknown, unknown
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0], Eigen::Vector3i(1, 0, 0));
  // in 3D: the 6 face neighbours of a lone free voxel, in index order, no diagonals
  const auto c = boundary_voxels(view_of(map, -1, 1, -1, 1, -1, 1));
  const std::vector<Eigen::Vector3i> want = {{1, 1, 0}, {1, 0, 1}, {0, 1, 1},
                                             {2, 1, 1}, {1, 2, 1}, {1, 1, 2}};
  EXPECT_EQ(c, want);
}

TEST(BoundaryVoxels, ViewEdgeSeesUnknownOutside) {
  OccupancyMap map;
  // free at x = -1 (outside the view), occupied at 0, unknown at 1, free at 2
  set_voxels(map, {{-1, 0, 0, kF}, {0, 0, 0, kO}, {2, 0, 0, kF}});
  const auto b = boundary_voxels(view_of(map, 0, 2, 0, 0, 0, 0));
  // voxel 0's only free neighbour is outside: not a boundary; voxel 1 (unknown) is
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0], Eigen::Vector3i(1, 0, 0));
  // a wider view sees it
  const auto w = boundary_voxels(view_of(map, -1, 2, 0, 0, 0, 0));
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0], Eigen::Vector3i(1, 0, 0));
  EXPECT_EQ(w[1], Eigen::Vector3i(2, 0, 0));
  EXPECT_TRUE(boundary_voxels(DenseView()).empty());
}

TEST(Projection, ColumnsOccupiedUnknownFree) {
  OccupancyMap map;
  // columns x = 0..3, z = 0..39 (0 to 2 m), all free, then:
  auto voxels = box(0, 3, 0, 0, 0, 39, kF);
  set_voxels(map, voxels);
  set_voxels(map, {{0, 0, 16, kO},    // table top at 0.8 m
                   {3, 0, 38, kO}});  // above the head (1.9 m)
  // column 1: one unknown voxel at 0.5 m: rebuild it without that voxel
  OccupancyMap m2;
  auto v2 = voxels;
  v2.erase(std::remove_if(v2.begin(), v2.end(),
                          [](const test::VoxelSet& s) { return s.x == 1 && s.z == 10; }),
           v2.end());
  set_voxels(m2, v2);
  set_voxels(m2, {{0, 0, 16, kO}, {3, 0, 38, kO}});
  const DenseView view = view_of(m2, 0, 3, 0, 0, 0, 39);
  // (single voxels here: lone ones are not ignored in this test, see IsolatedVoxelsAreNotObstacles)
  const Grid2D g = project_obstacles(view, 0.0, 1.8, false);
  ASSERT_EQ(g.width, 4);
  ASSERT_EQ(g.height, 1);
  EXPECT_DOUBLE_EQ(g.resolution, 0.05);
  EXPECT_NEAR(g.origin_x, 0.0, 1e-12);
  EXPECT_EQ(g.at(0, 0), Cell2D::kOccupied);
  EXPECT_EQ(g.at(1, 0), Cell2D::kUnknown);
  EXPECT_EQ(g.at(2, 0), Cell2D::kFree);
  EXPECT_EQ(g.at(3, 0), Cell2D::kFree);  // 1.9 m is above z_max
  EXPECT_EQ(g.at(-1, 0), Cell2D::kUnknown);
  EXPECT_EQ(g.at(0, 1), Cell2D::kUnknown);
  // with the head higher the voxel at 1.9 m counts
  EXPECT_EQ(project_obstacles(view, 0.0, 1.95, false).at(3, 0), Cell2D::kOccupied);
  // z range [1.0, 1.8] leaves out the table top and the unknown voxel
  const Grid2D high = project_obstacles(view, 1.0, 1.8, false);
  EXPECT_EQ(high.at(0, 0), Cell2D::kFree);
  EXPECT_EQ(high.at(1, 0), Cell2D::kFree);
  // a range without any voxel of the view: unknown
  EXPECT_EQ(project_obstacles(view, 5.0, 6.0).at(2, 0), Cell2D::kUnknown);
  (void)map;
}

// A lone occupied voxel (a stereo mismatch in mid-air) is unknown, not an obstacle; two touching
// ones (even diagonally) are an obstacle.
TEST(Projection, IsolatedVoxelsAreNotObstacles) {
  OccupancyMap map;
  set_voxels(map, box(0, 9, 0, 0, 0, 39, kF));
  // A lone voxel (column 1), a speck of three across columns 4 and 5, a surface of four (7, 8).
  set_voxels(map, {{1, 0, 16, kO}, {4, 0, 20, kO}, {5, 0, 21, kO}, {5, 0, 22, kO}});
  set_voxels(map, {{7, 0, 10, kO}, {7, 0, 11, kO}, {8, 0, 12, kO}, {8, 0, 13, kO}});
  const DenseView view = view_of(map, 0, 9, 0, 0, 0, 39);
  const Grid2D g = project_obstacles(view, 0.0, 1.8);
  EXPECT_EQ(g.at(1, 0), Cell2D::kUnknown);
  EXPECT_EQ(g.at(4, 0), Cell2D::kUnknown);
  EXPECT_EQ(g.at(5, 0), Cell2D::kUnknown);
  EXPECT_EQ(g.at(7, 0), Cell2D::kOccupied);
  EXPECT_EQ(g.at(8, 0), Cell2D::kOccupied);
  EXPECT_EQ(g.at(2, 0), Cell2D::kFree);
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, false).at(1, 0), Cell2D::kOccupied);
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, false).at(4, 0), Cell2D::kOccupied);
}

// A column seen in part: unknown by default, free from min_known_free of it seen free, and
// occupied whatever the share when a voxel of it is.
TEST(Projection, PartlySeenColumns) {
  OccupancyMap map;
  set_voxels(map, box(0, 2, 0, 0, 0, 24, kF));  // voxels 0..24 of 0..35 (0.0..1.8 m): 25 of 36 free
  set_voxels(map, {{2, 0, 5, kO}, {2, 0, 6, kO}, {2, 0, 7, kO}, {2, 0, 8, kO}});
  const DenseView view = view_of(map, 0, 2, 0, 0, 0, 39);
  auto rule = [](double share) { return PartlySeen{share, 0.6, 0.9}; };
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8).at(0, 0), Cell2D::kUnknown);
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, true, rule(0.69)).at(0, 0), Cell2D::kFree);
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, true, rule(0.70)).at(0, 0), Cell2D::kUnknown);
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, true, rule(0.5)).at(2, 0), Cell2D::kOccupied);
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, true, rule(0.5)).at(1, 0), Cell2D::kFree);
  // Seen from afar: the top known free, the low band not: unknown (a crate may hide there).
  OccupancyMap far;
  set_voxels(far, box(0, 0, 0, 0, 10, 35, kF));  // 0.5..1.8 m free, 0..0.5 m unseen: 26 of 36
  const DenseView fv = view_of(far, 0, 0, 0, 0, 0, 39);
  // Without a low band its share is enough, but its lowest voxel is not known free: still unknown;
  // seen down to the floor it is free.
  EXPECT_EQ(project_obstacles(fv, 0.0, 1.8, true, PartlySeen{0.7, 0.0, 0.9}).at(0, 0), Cell2D::kUnknown);
  EXPECT_EQ(project_obstacles(fv, 0.0, 1.8, true, PartlySeen{0.7, 0.6, 0.9}).at(0, 0), Cell2D::kUnknown);
  set_voxels(far, {{0, 0, 0, kF}});
  EXPECT_EQ(project_obstacles(view_of(far, 0, 0, 0, 0, 0, 39), 0.0, 1.8, true, PartlySeen{0.7, 0.0, 0.9}).at(0, 0),
            Cell2D::kFree);
  // All seen free but the lowest voxel: a box one voxel high may stand there, unknown.
  OccupancyMap low;
  set_voxels(low, box(0, 0, 0, 0, 1, 35, kF));  // 35 of 36 free, the low band 11 of 12
  EXPECT_EQ(project_obstacles(view_of(low, 0, 0, 0, 0, 0, 39), 0.0, 1.8, true, PartlySeen{0.7, 0.6, 0.9, 0.5}).at(0, 0),
            Cell2D::kUnknown);
  set_voxels(low, {{0, 0, 0, kF}});
  EXPECT_EQ(project_obstacles(view_of(low, 0, 0, 0, 0, 0, 39), 0.0, 1.8, true, PartlySeen{0.7, 0.6, 0.9}).at(0, 0),
            Cell2D::kFree);
}

// An unknown sliver (free above, below and on both sides along x or y: a gap rays grazed past) in
// a column seen free otherwise leaves it free under the partly seen rules; an unknown plate (the
// whole layer unseen, as a table top seen edge-on) or a gap with unknown beside it does not.
TEST(Projection, UnknownSliversAreNoObstacles) {
  auto without = [](std::vector<test::VoxelSet> v, auto gap) {
    v.erase(std::remove_if(v.begin(), v.end(), gap), v.end());
    return v;
  };
  const PartlySeen rule{0.7, 0.6, 0.9};
  // 3 x 3 columns seen free from the floor to 1.8 m but voxel (1, 1, 2) (0.10..0.15 m), the
  // band's lowest (from 0.1 m): there an object one voxel high would hide, but not in free space.
  OccupancyMap one;
  set_voxels(one, without(box(0, 2, 0, 2, 0, 35, kF),
                          [](const auto& s) { return s.x == 1 && s.y == 1 && s.z == 2; }));
  const DenseView v1 = view_of(one, 0, 2, 0, 2, 0, 39);
  EXPECT_EQ(project_obstacles(v1, 0.1, 1.8, true, rule).at(1, 1), Cell2D::kFree);
  EXPECT_EQ(project_obstacles(v1, 0.1, 1.8).at(1, 1), Cell2D::kUnknown);  // the strict rule: unknown
  // A line of them along y (x sides free): still free.
  OccupancyMap line;
  set_voxels(line, without(box(0, 2, 0, 2, 0, 35, kF), [](const auto& s) { return s.x == 1 && s.z == 2; }));
  EXPECT_EQ(project_obstacles(view_of(line, 0, 2, 0, 2, 0, 39), 0.1, 1.8, true, rule).at(1, 1),
            Cell2D::kFree);
  // The whole layer unknown: a plate may be there.
  OccupancyMap plate;
  set_voxels(plate, without(box(0, 2, 0, 2, 0, 35, kF), [](const auto& s) { return s.z == 2; }));
  EXPECT_EQ(project_obstacles(view_of(plate, 0, 2, 0, 2, 0, 39), 0.1, 1.8, true, rule).at(1, 1),
            Cell2D::kUnknown);
  // Two voxels high (free neither above nor below the one or the other): unknown.
  OccupancyMap tall;
  set_voxels(tall, without(box(0, 2, 0, 2, 0, 35, kF),
                           [](const auto& s) { return s.x == 1 && s.y == 1 && (s.z == 2 || s.z == 3); }));
  EXPECT_EQ(project_obstacles(view_of(tall, 0, 2, 0, 2, 0, 39), 0.1, 1.8, true, rule).at(1, 1),
            Cell2D::kUnknown);
}

// Seen in part for the body's way: a column not free by the rule but with seen_fraction of it and
// of its low band known free, nothing occupied, is kSeen; less seen, or an occupied voxel, is not.
TEST(Projection, SeenForTheWay) {
  OccupancyMap map;
  set_voxels(map, box(0, 0, 0, 0, 0, 19, kF));  // column 0: 0..1.0 m free of 0..1.8 m: 20 of 36, low band all
  set_voxels(map, box(1, 1, 0, 0, 0, 14, kF));  // column 1: 15 of 36 (42 %)
  set_voxels(map, box(2, 2, 0, 0, 0, 19, kF));  // column 2: as column 0, with an occupied voxel above
  set_voxels(map, {{2, 0, 30, kO}, {2, 0, 31, kO}, {2, 0, 32, kO}, {2, 0, 33, kO}});
  set_voxels(map, box(3, 3, 0, 0, 12, 35, kF));  // column 3: 24 of 36 but its low band (0..0.6 m) unseen
  const DenseView view = view_of(map, 0, 3, 0, 0, 0, 39);
  const PartlySeen rule{0.7, 0.6, 0.9, 0.5, 0.9};
  const Grid2D g = project_obstacles(view, 0.0, 1.8, true, rule);
  EXPECT_EQ(g.at(0, 0), Cell2D::kSeen);
  EXPECT_EQ(g.at(1, 0), Cell2D::kUnknown);
  EXPECT_EQ(g.at(2, 0), Cell2D::kOccupied);
  EXPECT_EQ(g.at(3, 0), Cell2D::kUnknown);
  // A table top unseen (0.70 m) in a column seen free below and a little above it (20 of 36): the
  // share is enough for kSeen, the gap is not.
  OccupancyMap table;
  set_voxels(table, box(0, 0, 0, 0, 0, 13, kF));  // 0..0.70 m
  set_voxels(table, box(0, 0, 0, 0, 15, 20, kF));  // 0.75..1.05 m
  const DenseView tv = view_of(table, 0, 0, 0, 0, 0, 39);
  EXPECT_EQ(project_obstacles(tv, 0.0, 1.8, true, rule).at(0, 0), Cell2D::kUnknown);
  set_voxels(table, {{0, 0, 14, kF}});
  EXPECT_EQ(project_obstacles(view_of(table, 0, 0, 0, 0, 0, 39), 0.0, 1.8, true, rule).at(0, 0), Cell2D::kSeen);
  // Off by default: unknown.
  EXPECT_EQ(project_obstacles(view, 0.0, 1.8, true, PartlySeen{0.7, 0.6, 0.9}).at(0, 0), Cell2D::kUnknown);
}

}  // namespace
}  // namespace vsearch::world
