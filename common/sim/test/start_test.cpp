// The robot's start on a .bt truth: chosen where the whole body fits on the largest connected
// floor (not on a table, not outside the mapped part, not on a small platform), relative to a
// floor below z = 0; a given start in contact is found.
#include "vsearch/sim/start.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace vsearch::sim {
namespace {

constexpr double kRes = 0.1;

// A scan of two rooms at a floor 0.5 m below z = 0: a large one (6 x 4 m, x in [0, 6)) and a
// small one (2 x 2 m, x in [8, 10)), walls 2 m high around each, free space inside up to 1.8 m;
// a table (top 0.7 m above the floor) at the large room's middle, where the bounds' centre falls.
std::shared_ptr<octomap::OcTree> two_rooms() {
  auto t = std::make_shared<octomap::OcTree>(kRes);
  const double f = -0.5;
  auto room = [&](double x0, double x1, double y0, double y1) {
    for (double x = x0 + 0.05; x < x1; x += kRes)
      for (double y = y0 + 0.05; y < y1; y += kRes) {
        t->updateNode(octomap::point3d(x, y, f - 0.05), true);
        const bool wall = x < x0 + kRes || x > x1 - kRes || y < y0 + kRes || y > y1 - kRes;
        for (double z = f + 0.05; z < f + 2.0; z += kRes) t->updateNode(octomap::point3d(x, y, z), wall);
      }
  };
  room(0.0, 6.0, 0.0, 4.0);
  room(8.0, 10.0, 0.0, 2.0);
  for (double x = 4.45; x < 5.6; x += kRes)
    for (double y = 1.45; y < 2.6; y += kRes) t->updateNode(octomap::point3d(x, y, f + 0.65), true);
  t->updateInnerOccupancy();
  return t;
}

TEST(Start, ChosenWhereTheBodyFitsOnTheLargestFloor) {
  Scene s = Scene::from_octree(two_rooms());
  const core::RobotDescription robot;
  EXPECT_NEAR(s.floor_at(2.0, 2.0), -0.55, 1e-6);  // the floor voxel's centre
  // The bounds' centre (5, 2) is under the table: in contact.
  EXPECT_TRUE(body_contact(s, robot, 5.0, 2.0, 0.0).has_value());
  const StartChoice c = choose_start(s, robot);
  EXPECT_LT(c.start.x, 6.0);  // the large room
  EXPECT_GT(c.floor_cells, 100u);
  EXPECT_GE(c.clearance, 0.0);
  EXPECT_FALSE(body_contact(s, robot, c.start.x, c.start.y, c.start.yaw).has_value());
  EXPECT_FALSE(body_contact(s, robot, c.start.x, c.start.y, M_PI / 4).has_value());
  // Not under the table's square (reach 0.49 m about the footprint).
  EXPECT_FALSE(c.start.x > 4.4 - 0.5 && c.start.x < 5.6 + 0.5 && c.start.y > 1.4 - 0.5 && c.start.y < 2.6 + 0.5)
      << c.start.x << ", " << c.start.y;
}

TEST(Start, NoPlaceForTheBodyIsAnError) {
  auto t = std::make_shared<octomap::OcTree>(kRes);
  for (double x = 0.05; x < 1.0; x += kRes)  // a 1 m corridor of 0.4 m height: no body fits
    for (double y = 0.05; y < 1.0; y += kRes) {
      t->updateNode(octomap::point3d(x, y, -0.05), true);
      t->updateNode(octomap::point3d(x, y, 0.45), true);
    }
  const Scene s = Scene::from_octree(t);
  EXPECT_THROW(choose_start(s, core::RobotDescription{}), std::runtime_error);
}

}  // namespace
}  // namespace vsearch::sim
