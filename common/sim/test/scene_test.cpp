// Scenes: JSON expansion and its errors, the deploy scenes, ray casting against each primitive,
// and .bt truth.
#include "vsearch/sim/scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>
#include <unistd.h>

namespace vsearch::sim {
namespace {

using nlohmann::json;

// A room so large its walls never matter, with the given objects.
json open_scene(const json& objects) {
  return json{{"name", "test"},
              {"room", {{"size", {100, 100, 100}}, {"origin", {-50, -50, -50}}}},
              {"robot_start", {{"x", -40.0}, {"y", -40.0}}},
              {"objects", objects}};
}

std::string error_of(const json& j) {
  try {
    Scene::from_json(j);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void expect_error(const json& j, const std::string& part1, const std::string& part2 = "") {
  const std::string msg = error_of(j);
  ASSERT_FALSE(msg.empty()) << "expected an error naming " << part1;
  EXPECT_NE(msg.find(part1), std::string::npos) << msg;
  if (!part2.empty()) {
    EXPECT_NE(msg.find(part2), std::string::npos) << msg;
  }
}

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "sim_test_" + std::to_string(::getpid()) + "_" + name;
}

// 2D distance from (x, y) to a solid's footprint.
double footprint_distance(const Solid& s, double x, double y) {
  const double rx = x - s.center.x(), ry = y - s.center.y();
  if (s.kind == Solid::Kind::kCylinder) return std::max(0.0, std::hypot(rx, ry) - s.half_size.x());
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  const double lx = c * rx + sn * ry, ly = -sn * rx + c * ry;
  return std::hypot(std::max(0.0, std::abs(lx) - s.half_size.x()),
                    std::max(0.0, std::abs(ly) - s.half_size.y()));
}

TEST(Scene, LabLoads) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  EXPECT_EQ(s.name(), "lab");
  EXPECT_TRUE(s.bounds_min().isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(s.bounds_max().isApprox(Eigen::Vector3d(12, 6, 3)));
  EXPECT_GE(s.solids().size(), 40u);
  const RobotStart& st = s.robot_start();
  for (double z = 0.05; z < 1.6; z += 0.05) EXPECT_FALSE(s.occupied({st.x, st.y, z}));
  for (const Solid& solid : s.solids()) {
    const double z0 = solid.center.z() - solid.half_size.z(), z1 = solid.center.z() + solid.half_size.z();
    if (z1 <= 1e-9 || z0 > 1.6) continue;  // floor, ceiling
    EXPECT_GE(footprint_distance(solid, st.x, st.y), 0.5) << solid.name;
  }
}

TEST(Scene, SmallRoomLoads) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json");
  EXPECT_TRUE(s.bounds_max().isApprox(Eigen::Vector3d(5, 4, 2.5)));
  EXPECT_EQ(s.solids().size(), 6u + 5u + 1u);
  EXPECT_FALSE(s.occupied({s.robot_start().x, s.robot_start().y, 1.0}));
}

TEST(Scene, RoomWallsBoundTheInterior) {
  const Scene s = Scene::from_json(json{{"room", {{"size", {12, 6, 3}}, {"origin", {1, 2, 0}}}}});
  EXPECT_EQ(s.solids().size(), 6u);
  EXPECT_EQ(s.name(), "scene");
  const Eigen::Vector3d c(7, 5, 1.5);  // the interior's centre
  EXPECT_NEAR(*s.raycast(c, Eigen::Vector3d::UnitX(), 100), 6.0, 1e-9);
  EXPECT_NEAR(*s.raycast(c, -Eigen::Vector3d::UnitX(), 100), 6.0, 1e-9);
  EXPECT_NEAR(*s.raycast(c, Eigen::Vector3d::UnitY(), 100), 3.0, 1e-9);
  EXPECT_NEAR(*s.raycast(c, -Eigen::Vector3d::UnitY(), 100), 3.0, 1e-9);
  EXPECT_NEAR(*s.raycast(c, Eigen::Vector3d::UnitZ(), 100), 1.5, 1e-9);
  EXPECT_NEAR(*s.raycast(c, -Eigen::Vector3d::UnitZ(), 100), 1.5, 1e-9);
  EXPECT_FALSE(s.raycast(c, Eigen::Vector3d::UnitX(), 5.9).has_value());
  EXPECT_TRUE(s.occupied({7, 5, -0.05}));   // floor slab
  EXPECT_TRUE(s.occupied({0.95, 5, 1.0}));  // wall
  EXPECT_FALSE(s.occupied(c));
  EXPECT_DOUBLE_EQ(s.robot_start().x, 7.0);  // default: the room's centre
}

TEST(Scene, TableAndShelfExpand) {
  const Scene s = Scene::from_json(open_scene(json::array(
      {{{"type", "table"}, {"name", "t"}, {"center", {0, 0}}, {"size", {1.2, 0.8}}, {"height", 0.75}},
       {{"type", "shelf"}, {"name", "sh"}, {"center", {5, 0}}, {"size", {1.0, 0.4, 2.0}}, {"shelves", 4}}})));
  // In the open scene the floor is at z = -50.
  ASSERT_EQ(s.solids().size(), 6u + 5u + 7u);
  const Solid& top = s.solids()[6];
  EXPECT_EQ(top.name, "t/top");
  EXPECT_NEAR(top.center.z() + top.half_size.z(), -50 + 0.75, 1e-12);
  EXPECT_EQ(s.solids()[7].name, "t/leg1");
  EXPECT_NEAR(s.solids()[7].center.z() - s.solids()[7].half_size.z(), -50.0, 1e-12);
  EXPECT_EQ(s.solids()[11].name, "sh/left");
  EXPECT_EQ(s.solids()[17].name, "sh/board4");
  // Straight down onto the table top, between the legs under it.
  EXPECT_NEAR(*s.raycast({0, 0, -48}, -Eigen::Vector3d::UnitZ(), 10), 2.0 - 0.75, 1e-9);
  EXPECT_TRUE(s.occupied({0.57, 0.37, -49.5}));   // a leg
  EXPECT_FALSE(s.occupied({0.0, 0.0, -49.5}));    // under the top
  // Into the shelf's open side (-y) at mid height of the second board gap: the back panel.
  const double z = -50 + 0.01 + 1.5 * (2.0 - 0.02) / 3;
  EXPECT_NEAR(*s.raycast({5, -3, z}, Eigen::Vector3d::UnitY(), 10), 3.0 + 0.2 - 0.02, 1e-9);
}

TEST(Scene, CylinderSideAndCaps) {
  const Scene s = Scene::from_json(open_scene(json::array(
      {{{"type", "cylinder"}, {"name", "c"}, {"center", {4, 0, 1}}, {"radius", 0.5}, {"height", 2}}})));
  EXPECT_NEAR(*s.raycast({0, 0, 1}, Eigen::Vector3d::UnitX(), 10), 4.0 - 0.5, 1e-12);
  EXPECT_NEAR(*s.raycast({4, 0, 5}, -Eigen::Vector3d::UnitZ(), 10), 3.0, 1e-12);  // top cap
  EXPECT_NEAR(*s.raycast({4.3, 0, -3}, Eigen::Vector3d::UnitZ(), 10), 3.0, 1e-12);  // bottom cap
  EXPECT_FALSE(s.raycast({0, 0.6, 1}, Eigen::Vector3d::UnitX(), 10).has_value());  // beside it
  EXPECT_FALSE(s.raycast({0, 0, 2.1}, Eigen::Vector3d::UnitX(), 10).has_value());  // above it
  // Slanted, through the top rim region: enters the side at x = 3.5 when below the top.
  const Eigen::Vector3d d = Eigen::Vector3d(1, 0, 0.1).normalized();
  EXPECT_NEAR(*s.raycast({0, 0, 1}, d, 10), 3.5 / d.x(), 1e-9);
  EXPECT_TRUE(s.occupied({4, 0.49, 1.99}));
  EXPECT_FALSE(s.occupied({4, 0.51, 1.0}));
  EXPECT_DOUBLE_EQ(*s.raycast({4, 0, 1}, Eigen::Vector3d::UnitX(), 10), 0.0);  // from inside
}

TEST(Scene, RotatedBoxFaceAndEdge) {
  const double yaw = M_PI / 4;
  const Scene s = Scene::from_json(open_scene(json::array(
      {{{"type", "box"}, {"name", "b"}, {"center", {5, 0, 0.5}}, {"size", {1, 1, 1}}, {"yaw", yaw}}})));
  // Along +x the 45-degree box shows its vertical edge.
  EXPECT_NEAR(*s.raycast({0, 0, 0.5}, Eigen::Vector3d::UnitX(), 10), 5.0 - std::sqrt(0.5), 1e-12);
  // Along the box's own x axis, from 3 m out: the face at 0.5 m from the centre.
  const Eigen::Vector3d ax(std::cos(yaw), std::sin(yaw), 0);
  const Eigen::Vector3d o = Eigen::Vector3d(5, 0, 0.5) - 3.0 * ax;
  EXPECT_NEAR(*s.raycast(o, ax, 10), 2.5, 1e-12);
  // Slightly off the axis, still on the face: the plane distance / cos.
  const Eigen::Vector3d ay(-std::sin(yaw), std::cos(yaw), 0);
  const Eigen::Vector3d d = (ax + 0.1 * ay).normalized();
  EXPECT_NEAR(*s.raycast(o, d, 10), 2.5 / d.dot(ax), 1e-12);
  EXPECT_TRUE(s.occupied({5.0 + 0.6, 0, 0.5}));    // inside the rotated square, past the face of an unrotated one
  EXPECT_FALSE(s.occupied({5.45, 0.45, 0.5}));     // inside the unrotated square only
}

TEST(Scene, NearestOfSeveralSolids) {
  const Scene s = Scene::from_json(open_scene(json::array(
      {{{"type", "box"}, {"center", {8, 0, 0}}, {"size", {1, 1, 1}}},
       {{"type", "box"}, {"center", {3, 0, 0}}, {"size", {1, 1, 1}}},
       {{"type", "cylinder"}, {"center", {5, 0, 0}}, {"radius", 0.2}, {"height", 1}}})));
  EXPECT_NEAR(*s.raycast({0, 0, 0}, Eigen::Vector3d::UnitX(), 20), 2.5, 1e-12);
  EXPECT_NEAR(*s.raycast({4, 0, 0}, Eigen::Vector3d::UnitX(), 20), 0.8, 1e-12);
  EXPECT_EQ(s.solids()[6].name, "box0");  // default names: type + index
}

TEST(Scene, ErrorsNameTheField) {
  const json box = {{"type", "box"}, {"center", {0, 0, 0}}, {"size", {1, 1, 1}}};
  json j = open_scene(json::array({box, box}));
  j["objects"][1]["colour"] = "red";
  expect_error(j, "objects[1]", "colour");

  j = open_scene(json::array({box}));
  j["objects"][0]["size"] = {1, -1, 1};
  expect_error(j, "objects[0].size", "3 positive numbers");
  j["objects"][0]["size"] = {1, 1};
  expect_error(j, "objects[0].size");
  j["objects"][0]["size"] = {1.0, std::nan(""), 1.0};
  expect_error(j, "objects[0].size");
  j["objects"][0]["size"] = "big";
  expect_error(j, "objects[0].size");
  j["objects"][0].erase("size");
  expect_error(j, "objects[0].size", "missing");

  j = open_scene(json::array({{{"type", "cylinder"}, {"center", {0, 0, 0}}, {"radius", -1}, {"height", 1}}}));
  expect_error(j, "objects[0].radius");
  j = open_scene(json::array({{{"type", "cylinder"}, {"center", {0, 0, 0}}, {"radius", 1}, {"height", std::nan("")}}}));
  expect_error(j, "objects[0].height");
  j = open_scene(json::array({{{"type", "table"}, {"center", {0, 0}}, {"size", {1, 1}}, {"height", 0.7}, {"yaw", "x"}}}));
  expect_error(j, "objects[0].yaw");
  j = open_scene(json::array({{{"type", "shelf"}, {"center", {0, 0}}, {"size", {1, 0.4, 2}}, {"shelves", 2.5}}}));
  expect_error(j, "objects[0].shelves");
  j = open_scene(json::array({{{"type", "sphere"}, {"center", {0, 0, 0}}}}));
  expect_error(j, "objects[0].type", "sphere");
  j = open_scene(json::array({box, box}));
  j["objects"][0]["name"] = "same";
  j["objects"][1]["name"] = "same";
  expect_error(j, "objects[1].name", "duplicate");

  j = open_scene(json::array());
  j["room"]["size"] = {10, 0, 3};
  expect_error(j, "room.size");
  j = open_scene(json::array());
  j["room"]["wall_thikness"] = 0.2;
  expect_error(j, "room", "wall_thikness");
  j = open_scene(json::array());
  j.erase("room");
  expect_error(j, "room", "missing");
  j = open_scene(json::array());
  j["lights"] = 3;
  expect_error(j, "scene", "lights");
  j = open_scene(json::array());
  j["robot_start"]["x"] = 60.0;
  expect_error(j, "robot_start", "outside");
  j = open_scene(json::array({box}));
  j["robot_start"] = {{"x", 0.0}, {"y", 0.0}};
  j["objects"][0]["center"] = {0, 0, -49.5};
  expect_error(j, "robot_start", "box0");
}

TEST(Scene, LoadErrorsNameTheFile) {
  const std::string path = temp_path("bad.json");
  {
    std::ofstream out(path);
    out << R"({"room": {"size": [5, 4, 2.5]}, "objects": [{"type": "box", "center": [1, 1, 1], "size": [1, 1, 1], "mass": 3}]})";
  }
  try {
    Scene::load(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("objects[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("mass"), std::string::npos) << msg;
  }
  std::remove(path.c_str());
  EXPECT_THROW(Scene::load(temp_path("missing.json")), std::runtime_error);
  EXPECT_THROW(Scene::load(temp_path("missing.bt")), std::runtime_error);
  EXPECT_THROW(Scene::load(temp_path("scene.obj")), std::runtime_error);
}

TEST(Scene, OctreeTruth) {
  octomap::OcTree tree(0.1);
  // Free along x from the first voxel, occupied at the voxel centred on x = 2.05.
  tree.insertRay(octomap::point3d(0.05f, 0.05f, 0.05f), octomap::point3d(2.05f, 0.05f, 0.05f));
  ASSERT_TRUE(tree.isNodeOccupied(tree.search(2.05, 0.05, 0.05)));
  tree.updateNode(octomap::point3d(2.15f, 0.05f, 0.05f), true);  // a surface is never one voxel alone...
  tree.updateNode(octomap::point3d(0.55f, 1.55f, 0.55f), true);  // ...a stray return is: load() removes it
  const std::string path = temp_path("truth.bt");
  ASSERT_TRUE(tree.writeBinary(path));
  const Scene s = Scene::load(path);
  std::remove(path.c_str());
  ASSERT_TRUE(s.octree());
  EXPECT_TRUE(s.solids().empty());
  EXPECT_EQ(s.name(), "sim_test_" + std::to_string(::getpid()) + "_truth");
  const auto t = s.raycast({0.05, 0.05, 0.05}, Eigen::Vector3d::UnitX(), 10);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 1.95, 1e-4);  // the face of the hit voxel
  EXPECT_FALSE(s.raycast({0.05, 0.05, 0.05}, Eigen::Vector3d::UnitX(), 1.5).has_value());
  EXPECT_FALSE(s.raycast({0.05, 0.05, 0.05}, -Eigen::Vector3d::UnitX(), 10).has_value());
  EXPECT_TRUE(s.occupied({2.05, 0.05, 0.05}));
  EXPECT_FALSE(s.occupied({1.05, 0.05, 0.05}));
  EXPECT_EQ(s.isolated_removed(), 1u);
  EXPECT_FALSE(s.occupied({0.55, 1.55, 0.55}));
  EXPECT_LE(s.bounds_min().x(), 0.0 + 1e-6);
  EXPECT_GE(s.bounds_max().x(), 2.1 - 1e-6);
  const RobotStart& st = s.robot_start();
  EXPECT_GE(st.x, s.bounds_min().x());
  EXPECT_LE(st.x, s.bounds_max().x());
  EXPECT_THROW(Scene::from_octree(nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::sim
