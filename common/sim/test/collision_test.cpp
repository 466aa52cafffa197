// The body's collision: boxes hit and missed, turned boxes (and a turned body), cylinders and
// their corners, the room's floor and walls, and .bt truth voxels.
#include "vsearch/sim/collision.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <memory>

namespace vsearch::sim {
namespace {

using nlohmann::json;

constexpr double kHl = 0.30, kHw = 0.25, kZmin = 0.05, kZmax = 1.55;

// A room so large its walls never matter, with the given objects.
Scene open_scene(const json& objects) {
  return Scene::from_json(json{{"name", "test"},
                               {"room", {{"size", {100, 100, 100}}, {"origin", {-50, -50, -50}}}},
                               {"robot_start", {{"x", -40.0}, {"y", -40.0}}},
                               {"objects", objects}});
}

Scene one_box(double yaw, const json& center = {0, 0, 0.5}, const json& size = {1.0, 0.2, 1.0}) {
  return open_scene(
      json::array({{{"type", "box"}, {"name", "crate"}, {"center", center}, {"size", size}, {"yaw", yaw}}}));
}

std::optional<Contact> hit(const Scene& s, double x, double y, double yaw = 0.0, double z_min = kZmin,
                           double z_max = kZmax) {
  return body_collision(s, x, y, yaw, kHl, kHw, z_min, z_max);
}

// The contact point lies in the body (x, y, yaw) and in the solid of that name.
void expect_point_in_both(const Scene& s, const Contact& c, double x, double y, double yaw) {
  const double tol = 1e-9;
  const double rx = c.point.x() - x, ry = c.point.y() - y;
  EXPECT_LE(std::abs(std::cos(yaw) * rx + std::sin(yaw) * ry), kHl + tol);
  EXPECT_LE(std::abs(-std::sin(yaw) * rx + std::cos(yaw) * ry), kHw + tol);
  EXPECT_GE(c.point.z(), kZmin - tol);
  EXPECT_LE(c.point.z(), kZmax + tol);
  for (const Solid& so : s.solids()) {
    if (so.name != c.solid) continue;
    const Eigen::Vector3d r = c.point - so.center;
    EXPECT_LE(std::abs(r.z()), so.half_size.z() + tol);
    if (so.kind == Solid::Kind::kCylinder) {
      EXPECT_LE(std::hypot(r.x(), r.y()), so.half_size.x() + tol);
    } else {
      EXPECT_LE(std::abs(std::cos(so.yaw) * r.x() + std::sin(so.yaw) * r.y()), so.half_size.x() + tol);
      EXPECT_LE(std::abs(-std::sin(so.yaw) * r.x() + std::cos(so.yaw) * r.y()), so.half_size.y() + tol);
    }
    return;
  }
  ADD_FAILURE() << "no solid named '" << c.solid << "'";
}

TEST(Collision, BoxHitAndMissed) {
  const Scene s = one_box(0.0);  // x in [-0.5, 0.5], y in [-0.1, 0.1], z in [0, 1]
  EXPECT_FALSE(hit(s, 0.81, 0.0));
  EXPECT_FALSE(hit(s, 0.0, 0.36));
  const auto c = hit(s, 0.75, 0.0);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->solid, "crate");
  expect_point_in_both(s, *c, 0.75, 0.0, 0.0);
  const auto d = hit(s, 0.0, 0.34);
  ASSERT_TRUE(d);
  expect_point_in_both(s, *d, 0.0, 0.34, 0.0);
  EXPECT_TRUE(hit(s, 0.8, 0.0));  // touching counts
  EXPECT_TRUE(hit(s, 0.0, 0.0));  // inside
}

TEST(Collision, HeightInterval) {
  const Scene high = one_box(0.0, {0, 0, 2.5});  // z in [2, 3]
  EXPECT_FALSE(hit(high, 0.0, 0.0));
  EXPECT_TRUE(hit(high, 0.0, 0.0, 0.0, kZmin, 2.1));
  const Scene low = one_box(0.0, {0, 0, 0.02}, {1.0, 0.2, 0.04});  // z in [0, 0.04]
  EXPECT_FALSE(hit(low, 0.0, 0.0));
  EXPECT_TRUE(hit(low, 0.0, 0.0, 0.0, 0.03, kZmax));
}

TEST(Collision, TurnedBox) {
  // A 1 x 0.2 bar along the diagonal: its bounding box meets the body at (0.5, -0.5) in both
  // cases, the bar itself only when it runs towards the body.
  const Scene away = one_box(M_PI / 4);
  const Scene towards = one_box(-M_PI / 4);
  EXPECT_FALSE(hit(away, 0.5, -0.5));
  const auto c = hit(towards, 0.5, -0.5);
  ASSERT_TRUE(c);
  expect_point_in_both(towards, *c, 0.5, -0.5, 0.0);
  // Just off the bar's long side (distance 0.1 + the body's reach along the bar's normal).
  const double reach = (kHl + kHw) * std::sqrt(0.5) + 0.1;
  const double n[2] = {-std::sqrt(0.5), std::sqrt(0.5)};  // away's normal
  EXPECT_FALSE(hit(away, (reach + 0.01) * n[0], (reach + 0.01) * n[1]));
  EXPECT_TRUE(hit(away, (reach - 0.01) * n[0], (reach - 0.01) * n[1]));
}

TEST(Collision, TurnedBody) {
  const Scene s = one_box(0.0);               // x in [-0.5, 0.5]
  EXPECT_TRUE(hit(s, 0.78, 0.0, 0.0));        // half_length 0.30 reaches x = 0.48
  EXPECT_FALSE(hit(s, 0.78, 0.0, M_PI / 2));  // half_width 0.25 reaches x = 0.53
  EXPECT_FALSE(hit(s, 0.78, 0.0, -M_PI / 2));
  const auto c = hit(s, 0.70, 0.0, M_PI / 2);
  ASSERT_TRUE(c);
  expect_point_in_both(s, *c, 0.70, 0.0, M_PI / 2);
  // Turned by 45 deg the body's corner reaches (hl + hw) / sqrt(2) = 0.389 along x.
  EXPECT_TRUE(hit(s, 0.88, 0.0, M_PI / 4));
  EXPECT_FALSE(hit(s, 0.90, 0.0, M_PI / 4));
}

TEST(Collision, Cylinder) {
  const Scene s = open_scene(json::array(
      {{{"type", "cylinder"}, {"name", "post"}, {"center", {0, 0, 0.5}}, {"radius", 0.2}, {"height", 1.0}}}));
  EXPECT_FALSE(hit(s, 0.52, 0.0));
  const auto c = hit(s, 0.49, 0.0);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->solid, "post");
  expect_point_in_both(s, *c, 0.49, 0.0, 0.0);
  // The body's corner: the circle's bounding square meets the rectangle, the circle does not.
  EXPECT_FALSE(hit(s, 0.45, 0.40));   // corner at (0.15, 0.15): 0.212 from the axis
  const auto d = hit(s, 0.43, 0.38);  // corner at (0.13, 0.13): 0.184
  ASSERT_TRUE(d);
  expect_point_in_both(s, *d, 0.43, 0.38, 0.0);
  // Turned body: along its width the reach is 0.25.
  EXPECT_TRUE(hit(s, 0.0, 0.44, 0.0));
  EXPECT_FALSE(hit(s, 0.0, 0.46, 0.0));
  EXPECT_TRUE(hit(s, 0.0, 0.49, M_PI / 2));
  // Above the cylinder.
  EXPECT_FALSE(hit(s, 0.0, 0.0, 0.0, 1.05, 2.0));
}

TEST(Collision, RoomFloorAndWalls) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json");
  // Standing in the middle of the free part, and at the start, is free (the floor is not hit).
  EXPECT_FALSE(hit(s, 1.5, 1.0));
  EXPECT_FALSE(hit(s, s.robot_start().x, s.robot_start().y, 1.0));
  for (double yaw = 0.0; yaw < 2 * M_PI; yaw += 0.3) EXPECT_FALSE(hit(s, 1.0, 1.0, yaw));
  // The floor itself, when the body reaches down into it.
  const auto f = hit(s, 1.5, 1.0, 0.0, -0.01, kZmax);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->solid, "room/floor");
  // Touching and crossing walls.
  const auto w = hit(s, 0.30, 1.0);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->solid, "room/wall_xmin");
  expect_point_in_both(s, *w, 0.30, 1.0, 0.0);
  EXPECT_FALSE(hit(s, 0.31, 1.0));
  EXPECT_FALSE(hit(s, 0.26, 1.0, M_PI / 2));
  const auto e = hit(s, 4.9, 1.0);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->solid, "room/wall_xmax");
  const auto n = hit(s, 1.0, 3.8, M_PI / 2);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->solid, "room/wall_ymax");
  EXPECT_FALSE(hit(s, 1.0, 3.69, M_PI / 2));
  // The table: its top is in the body's height, so reaching under it is a collision.
  const auto t = hit(s, 2.4, 2.0);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->solid.rfind("table/", 0), 0u) << t->solid;
}

TEST(Collision, OctreeTruth) {
  auto tree = std::make_shared<octomap::OcTree>(0.1);
  // Occupied voxel x in [1.0, 1.1], y in [0.0, 0.1], z in [0.5, 0.6]; a free one beside it.
  tree->updateNode(tree->coordToKey(1.05, 0.05, 0.55), true);
  tree->updateNode(tree->coordToKey(1.05, 0.65, 0.55), false);
  tree->updateNode(tree->coordToKey(-1.05, -1.05, 0.05), false);
  const Scene s = Scene::from_octree(tree);
  const auto c = body_collision(s, 1.35, 0.05, 0.0, kHl, kHw, kZmin, kZmax);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->solid, "");
  EXPECT_NEAR(c->point.x(), 1.05, 1e-9);
  EXPECT_NEAR(c->point.y(), 0.05, 1e-9);
  EXPECT_NEAR(c->point.z(), 0.55, 1e-9);
  EXPECT_FALSE(body_collision(s, 1.40, 0.05, 0.0, kHl, kHw, kZmin, kZmax));  // faces touch only
  EXPECT_FALSE(body_collision(s, 1.45, 0.05, 0.0, kHl, kHw, kZmin, kZmax));
  EXPECT_TRUE(body_collision(s, 1.05, 0.36, M_PI / 2, kHl, kHw, kZmin, kZmax));
  EXPECT_FALSE(body_collision(s, 1.05, 0.36, 0.0, kHl, kHw, kZmin, kZmax));
  EXPECT_FALSE(body_collision(s, 1.05, 0.65, 0.0, 0.04, 0.04, kZmin, kZmax));  // free voxel
  EXPECT_FALSE(body_collision(s, 1.05, 0.05, 0.0, kHl, kHw, 0.6, kZmax));      // above it
  EXPECT_TRUE(body_collision(s, 1.05, 0.05, 0.0, kHl, kHw, 0.59, kZmax));
  // A turned body whose bounding box meets the voxel but whose rectangle does not.
  EXPECT_FALSE(body_collision(s, 1.45, 0.45, M_PI / 4, kHl, kHw, kZmin, kZmax));
}

}  // namespace
}  // namespace vsearch::sim
