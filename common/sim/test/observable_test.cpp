// The observable voxels of a truth: small_room (around the start, inside a closed box, within
// the bounds, finer rays see more), a .bt truth's reachable area, and a timing run on the lab
// (disabled: --gtest_also_run_disabled_tests).
#include "vsearch/sim/observable.hpp"
#include "vsearch/sim/start.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace vsearch::sim {
namespace {

Scene small_room() { return Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json"); }

bool observable_at(const Observable& o, double x, double y, double z) {
  const octomap::OcTreeNode* n = o.voxels->search(x, y, z);
  return n && o.voxels->isNodeOccupied(n);
}

ObservableParams coarse(double angle_step_deg) {
  ObservableParams p;
  p.position_step = 1.0;
  p.angle_step_deg = angle_step_deg;
  return p;
}

TEST(Observable, SmallRoom) {
  const Scene s = small_room();
  const core::RobotDescription robot;
  const Observable o = observable_voxels(s, robot, coarse(4.0));
  ASSERT_TRUE(o.voxels);
  EXPECT_GT(o.voxel_count, 0u);
  EXPECT_EQ(o.voxel_count, o.voxels->getNumLeafNodes());
  EXPECT_GT(o.positions, 1u);
  EXPECT_GT(o.reachable_cells, 0u);
  // The reachable area: 100 x 80 cells, less what is within 0.49 m of the walls and the table.
  EXPECT_LT(o.reachable_cells, 100u * 80u / 2);
  EXPECT_GT(o.reachable_cells, 100u * 80u / 5);
  // The count alone, without the rays: the same cells.
  EXPECT_EQ(reachable_cells(s, robot, coarse(4.0)), o.reachable_cells);

  // Around the start at head height, and the start's column down to the floor.
  const RobotStart& st = s.robot_start();
  const double head = robot.visual_plane_height;
  for (double dx : {-0.3, 0.0, 0.3}) {
    for (double dy : {-0.3, 0.0, 0.3}) {
      EXPECT_TRUE(observable_at(o, st.x + dx, st.y + dy, head)) << dx << " " << dy;
    }
  }
  EXPECT_TRUE(observable_at(o, st.x, st.y, 0.025));  // the voxel on the floor below the robot
  EXPECT_TRUE(observable_at(o, st.x, st.y, 2.475));  // and under the ceiling above it
  // The box on the table (0.3 x 0.2 x 0.2 about (3.2, 2.0, 0.85)): its inside is hidden, its
  // top surface is seen.
  EXPECT_FALSE(observable_at(o, 3.2, 2.0, 0.85));
  EXPECT_FALSE(observable_at(o, 3.21, 2.01, 0.82));
  EXPECT_TRUE(observable_at(o, 3.2, 2.0, 0.97));

  // Every leaf is a voxel at the resolution with its centre inside the bounds.
  const Eigen::Vector3d lo = s.bounds_min(), hi = s.bounds_max();
  std::size_t leaves = 0;
  for (auto it = o.voxels->begin_leafs(), end = o.voxels->end_leafs(); it != end; ++it, ++leaves) {
    ASSERT_NEAR(it.getSize(), 0.05, 1e-6);
    ASSERT_TRUE(o.voxels->isNodeOccupied(*it));
    ASSERT_GE(it.getX(), lo.x());
    ASSERT_LE(it.getX(), hi.x());
    ASSERT_GE(it.getY(), lo.y());
    ASSERT_LE(it.getY(), hi.y());
    ASSERT_GE(it.getZ(), lo.z());
    ASSERT_LE(it.getZ(), hi.z());
  }
  EXPECT_EQ(leaves, o.voxel_count);
  EXPECT_LE(o.voxel_count, 100u * 80u * 50u);
}

TEST(Observable, FinerRaysSeeMore) {
  const Scene s = small_room();
  const core::RobotDescription robot;
  const Observable coarser = observable_voxels(s, robot, coarse(8.0));
  const Observable finer = observable_voxels(s, robot, coarse(3.0));
  EXPECT_EQ(coarser.positions, finer.positions);
  EXPECT_EQ(coarser.reachable_cells, finer.reachable_cells);
  EXPECT_GE(finer.voxel_count, coarser.voxel_count);
  // More positions see more as well.
  ObservableParams dense = coarse(8.0);
  dense.position_step = 0.5;
  const Observable more = observable_voxels(s, robot, dense);
  EXPECT_GT(more.positions, coarser.positions);
  EXPECT_GE(more.voxel_count, coarser.voxel_count);
}

TEST(Observable, NarrowTiltSeesLess) {
  const Scene s = small_room();
  core::RobotDescription robot;
  robot.tilt_min = robot.tilt_max = 0.0;  // elevations within +-16.5 deg: not the floor below
  const Observable o = observable_voxels(s, robot, coarse(4.0));
  EXPECT_GT(o.voxel_count, 0u);
  EXPECT_FALSE(observable_at(o, s.robot_start().x, s.robot_start().y, 0.025));
  EXPECT_TRUE(observable_at(o, s.robot_start().x + 0.5, s.robot_start().y, robot.visual_plane_height));
}

TEST(Observable, OctreeTruth) {
  // A 3 x 3 m floor of voxels (0.1) with a pillar at its middle; the tree's bounds reach 2 m up.
  auto tree = std::make_shared<octomap::OcTree>(0.1);
  for (int i = 0; i < 30; ++i) {
    for (int k = 0; k < 30; ++k)
      tree->updateNode(tree->coordToKey(0.05 + 0.1 * i, 0.05 + 0.1 * k, 0.05), true);
  }
  for (int m = 1; m < 20; ++m) tree->updateNode(tree->coordToKey(1.55, 1.55, 0.05 + 0.1 * m), true);
  tree->updateNode(tree->coordToKey(2.95, 2.95, 1.95), false);
  Scene s = Scene::from_octree(tree);
  const core::RobotDescription robot;
  s.set_robot_start(choose_start(s, robot).start);  // not the bounds' centre: the pillar stands there
  ObservableParams p = coarse(6.0);
  p.resolution = 0.1;
  const Observable o = observable_voxels(s, robot, p);
  EXPECT_GT(o.voxel_count, 0u);
  EXPECT_GT(o.positions, 1u);
  // 900 cells less a disc of about 0.54 m about the pillar (0.1 m square).
  EXPECT_LT(o.reachable_cells, 900u - 80u);
  EXPECT_GT(o.reachable_cells, 900u - 160u);
  EXPECT_EQ(reachable_cells(s, robot, p), o.reachable_cells);
  const RobotStart& st = s.robot_start();
  EXPECT_TRUE(observable_at(o, st.x, st.y, robot.visual_plane_height));
  EXPECT_TRUE(observable_at(o, st.x, st.y, 0.05));  // the floor voxel below, the first hit
}

TEST(Observable, RejectsBadParams) {
  const Scene s = small_room();
  ObservableParams p;
  p.angle_step_deg = 0.0;
  EXPECT_THROW(observable_voxels(s, core::RobotDescription{}, p), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::sim
