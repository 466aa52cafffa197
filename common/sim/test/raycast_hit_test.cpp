// Scene::raycast_hit (what a ray met: solid, face, normal, local point) against raycast and the
// primitives' geometry, and Scene::add_solid.
#include "vsearch/sim/scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace vsearch::sim {
namespace {

using nlohmann::json;

json open_scene(const json& objects) {
  return json{{"room", {{"size", {100, 100, 100}}, {"origin", {-50, -50, -50}}}},
              {"robot_start", {{"x", -40.0}, {"y", -40.0}}},
              {"objects", objects}};
}

std::vector<std::uint32_t> all_of(const Scene& s) {
  std::vector<std::uint32_t> v(s.solids().size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint32_t>(i);
  return v;
}

TEST(RaycastHit, BoxFacesNormalsAndLocalPoint) {
  const Scene s = Scene::from_json(open_scene(
      json::array({{{"type", "box"}, {"name", "b"}, {"center", {3, 1, 0.5}}, {"size", {1, 2, 3}}}})));
  const std::uint32_t b = 6;  // after the room's six solids
  ASSERT_EQ(s.solids()[b].name, "b");
  struct Case {
    Eigen::Vector3d origin, dir;
    int face;
    Eigen::Vector3d normal;
    double distance;
  };
  const Case cases[] = {
      {{0, 1, 0.5}, {1, 0, 0}, RayHit::kNegX, {-1, 0, 0}, 2.5},
      {{6, 1, 0.5}, {-1, 0, 0}, RayHit::kPosX, {1, 0, 0}, 2.5},
      {{3, -4, 0.5}, {0, 1, 0}, RayHit::kNegY, {0, -1, 0}, 4.0},
      {{3, 5, 0.5}, {0, -1, 0}, RayHit::kPosY, {0, 1, 0}, 3.0},
      {{3, 1, 5}, {0, 0, -1}, RayHit::kPosZ, {0, 0, 1}, 3.0},
      {{3, 1, -3}, {0, 0, 1}, RayHit::kNegZ, {0, 0, -1}, 2.0},
  };
  for (const Case& c : cases) {
    const auto hit = s.raycast_hit(c.origin, c.dir, 10.0);
    ASSERT_TRUE(hit);
    EXPECT_EQ(hit->solid, b);
    EXPECT_EQ(hit->face, c.face);
    EXPECT_NEAR(hit->distance, c.distance, 1e-12);
    EXPECT_NEAR((hit->normal - c.normal).norm(), 0.0, 1e-12);
    const Eigen::Vector3d want = c.origin + c.distance * c.dir - s.solids()[b].center;
    EXPECT_NEAR((hit->local - want).norm(), 0.0, 1e-12);
    EXPECT_NEAR(*s.raycast(c.origin, c.dir, 10.0), hit->distance, 0.0);
  }
  EXPECT_FALSE(s.raycast_hit({0, 1, 0.5}, {1, 0, 0}, 2.0));  // beyond max_range
}

TEST(RaycastHit, RotatedBoxLocalFrame) {
  const double yaw = 0.6;
  const Scene s = Scene::from_json(
      open_scene(json::array({{{"type", "box"}, {"center", {0, 0, 0}}, {"size", {1, 2, 1}}, {"yaw", yaw}}})));
  // Along the box's -y axis towards its centre: enters its -y face (local y = -1).
  const Eigen::Vector3d ey(-std::sin(yaw), std::cos(yaw), 0.0);
  const auto hit = s.raycast_hit(-5.0 * ey, ey, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->face, RayHit::kNegY);
  EXPECT_NEAR(hit->distance, 4.0, 1e-12);
  EXPECT_NEAR((hit->normal + ey).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hit->local - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, 1e-12);
}

TEST(RaycastHit, CylinderSideCapsAndInside) {
  const Scene s = Scene::from_json(open_scene(
      json::array({{{"type", "cylinder"}, {"center", {2, 0, 0}}, {"radius", 0.5}, {"height", 2}}})));
  auto hit = s.raycast_hit({0, 0, 0.3}, {1, 0, 0}, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->face, RayHit::kSide);
  EXPECT_NEAR(hit->distance, 1.5, 1e-12);
  EXPECT_NEAR((hit->normal - Eigen::Vector3d(-1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hit->local - Eigen::Vector3d(-0.5, 0, 0.3)).norm(), 0.0, 1e-12);

  hit = s.raycast_hit({2.2, 0.1, 4}, {0, 0, -1}, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->face, RayHit::kPosZ);
  EXPECT_NEAR(hit->distance, 3.0, 1e-12);
  EXPECT_NEAR(hit->normal.z(), 1.0, 1e-12);

  // An oblique ray into the bottom cap, below the side's reach.
  const Eigen::Vector3d d = Eigen::Vector3d(0.1, 0, 1).normalized();
  hit = s.raycast_hit({2.0, 0, -3}, d, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->face, RayHit::kNegZ);
  EXPECT_NEAR(hit->normal.z(), -1.0, 1e-12);

  // From inside: distance 0, the normal faces the ray.
  hit = s.raycast_hit({2.0, 0.1, 0.2}, {0, 1, 0}, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->distance, 0.0);
  EXPECT_NEAR((hit->normal - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, 1e-12);
}

TEST(RaycastHit, AgreesWithRaycastOnTheLab) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  const auto all = all_of(s);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int hits = 0;
  for (int k = 0; k < 3000; ++k) {
    const Eigen::Vector3d o(0.3 + 11.4 * u(rng), 0.3 + 5.4 * u(rng), 0.1 + 2.8 * u(rng));
    if (s.occupied(o)) continue;
    const Eigen::Vector3d d = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized();
    const auto t = s.raycast(o, d, 8.0);
    const auto hit = s.raycast_hit(o, d, 8.0, all);
    ASSERT_EQ(t.has_value(), hit.has_value());
    if (!t) continue;
    ++hits;
    ASSERT_EQ(*t, hit->distance);
    ASSERT_LT(hit->solid, s.solids().size());
    EXPECT_NEAR(hit->normal.norm(), 1.0, 1e-12);
    EXPECT_LE(hit->normal.dot(d), 1e-12) << "the normal faces the ray";
    // The hit point lies on the reported face of the reported solid.
    const Solid& sd = s.solids()[hit->solid];
    if (sd.kind == Solid::Kind::kBox) {
      ASSERT_GE(hit->face, 0);
      ASSERT_LT(hit->face, 6);
      const int axis = hit->face / 2;
      const double sign = hit->face % 2 == 0 ? 1.0 : -1.0;
      EXPECT_NEAR(hit->local[axis], sign * sd.half_size[axis], 1e-9);
      for (int a = 0; a < 3; ++a) EXPECT_LE(std::abs(hit->local[a]), sd.half_size[a] + 1e-9);
      const double c = std::cos(sd.yaw), sn = std::sin(sd.yaw);
      const Eigen::Vector3d p = o + hit->distance * d - sd.center;
      EXPECT_NEAR(c * p.x() + sn * p.y(), hit->local.x(), 1e-9);
      EXPECT_NEAR(-sn * p.x() + c * p.y(), hit->local.y(), 1e-9);
    }
  }
  EXPECT_GT(hits, 2000);
}

TEST(RaycastHit, OctreeVoxelFace) {
  octomap::OcTree tree(0.1);
  for (float y = -1.0f; y <= 1.0f; y += 0.1f) {
    for (float z = -1.0f; z <= 1.0f; z += 0.1f)
      tree.updateNode(octomap::point3d(3.05f, y + 0.05f, z + 0.05f), true);
  }
  const Scene s = Scene::from_octree(std::make_shared<const octomap::OcTree>(tree));
  const Eigen::Vector3d o(0.05, 0.05, 0.05);
  const auto hit = s.raycast_hit(o, {1, 0, 0}, 10.0, {});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->solid, RayHit::kNoSolid);
  EXPECT_EQ(hit->face, RayHit::kNegX);
  EXPECT_NEAR(hit->distance, *s.raycast(o, {1, 0, 0}, 10.0), 1e-12);
  EXPECT_NEAR(hit->distance, 2.95, 1e-4);
  EXPECT_NEAR((hit->normal - Eigen::Vector3d(-1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hit->local - Eigen::Vector3d(3.0, 0.05, 0.05)).norm(), 0.0, 1e-4);
  EXPECT_THROW(Scene(s).add_solid(Solid{}), std::logic_error);
}

TEST(AddSolid, JoinsRaysOccupancyAndCones) {
  Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json");
  const std::size_t before = s.solids().size();
  const Eigen::Vector3d o(1.0, 2.0, 1.0);
  const double wall = *s.raycast(o, {0, -1, 0}, 10.0);
  Solid b;
  b.center = Eigen::Vector3d(1.0, 1.0, 1.0);
  b.half_size = Eigen::Vector3d(0.2, 0.1, 0.3);
  b.yaw = 0.0;
  b.name = "extra";
  const std::uint32_t i = s.add_solid(b);
  EXPECT_EQ(i, before);
  ASSERT_EQ(s.solids().size(), before + 1);
  EXPECT_EQ(s.solids().back().name, "extra");
  EXPECT_NEAR(*s.raycast(o, {0, -1, 0}, 10.0), 0.9, 1e-12);
  EXPECT_LT(0.9, wall);
  const auto hit = s.raycast_hit(o, {0, -1, 0}, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->solid, i);
  EXPECT_EQ(hit->face, RayHit::kPosY);
  EXPECT_TRUE(s.occupied(b.center));
  std::vector<std::uint32_t> cone;
  s.solids_in_cone(o, {0, -1, 0}, 0.1, 5.0, cone);
  EXPECT_NE(std::find(cone.begin(), cone.end(), i), cone.end());

  Solid bad = b;
  bad.half_size.z() = 0.0;
  EXPECT_THROW(s.add_solid(bad), std::invalid_argument);
  bad = b;
  bad.center.x() = std::nan("");
  EXPECT_THROW(s.add_solid(bad), std::invalid_argument);
  bad = b;
  bad.kind = Solid::Kind::kCylinder;  // half_size.x != half_size.y
  EXPECT_THROW(s.add_solid(bad), std::invalid_argument);
  EXPECT_EQ(s.solids().size(), before + 1);
}

}  // namespace
}  // namespace vsearch::sim
