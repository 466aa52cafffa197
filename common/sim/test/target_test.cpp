// The search target: supports, seeded placement (determinism, resting on the support, no
// overlap, clearance, bounds, too-small supports), validation, and the target added to a scene.
#include "vsearch/sim/target.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <set>
#include <string>

namespace vsearch::sim {
namespace {

using nlohmann::json;

const Eigen::Vector3d kSize(0.2, 0.2, 0.138);

Scene deploy(const std::string& name) {
  return Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/" + name);
}

const Solid* solid_named(const Scene& s, const std::string& name) {
  for (const Solid& sd : s.solids()) {
    if (sd.name == name) return &sd;
  }
  return nullptr;
}

// A point of the placement's local frame in the world.
Eigen::Vector3d at(const TargetPlacement& t, double lx, double ly, double lz) {
  const double c = std::cos(t.yaw), s = std::sin(t.yaw);
  return t.center + Eigen::Vector3d(c * lx - s * ly, s * lx + c * ly, lz);
}

// Checks the placement against the contract, with a denser grid than place_target's own.
void expect_valid(const Scene& s, const TargetPlacement& t, const Eigen::Vector3d& size, double clearance) {
  EXPECT_NEAR((t.half_size - 0.5 * size).norm(), 0.0, 1e-15);
  EXPECT_GE(t.yaw, -M_PI);
  EXPECT_LE(t.yaw, M_PI);
  const Solid* sup = solid_named(s, t.support);
  ASSERT_NE(sup, nullptr) << t.support;
  ASSERT_EQ(sup->kind, Solid::Kind::kBox);
  // Resting on the support: bottom on its top, the footprint's centre on its top rectangle.
  EXPECT_NEAR(t.center.z() - t.half_size.z(), sup->center.z() + sup->half_size.z(), 1e-9);
  const double c = std::cos(sup->yaw), sn = std::sin(sup->yaw);
  for (double lx : {-1.0, 1.0}) {
    for (double ly : {-1.0, 1.0}) {
      const Eigen::Vector3d p = at(t, lx * t.half_size.x(), ly * t.half_size.y(), 0.0) - sup->center;
      EXPECT_LE(std::abs(c * p.x() + sn * p.y()), sup->half_size.x() - 0.02 + 1e-9) << t.support;
      EXPECT_LE(std::abs(-sn * p.x() + c * p.y()), sup->half_size.y() - 0.02 + 1e-9) << t.support;
      for (double lz : {-1.0, 1.0}) {
        const Eigen::Vector3d q = at(t, lx * t.half_size.x(), ly * t.half_size.y(), lz * t.half_size.z());
        for (int a = 0; a < 3; ++a) {
          EXPECT_GE(q[a], s.bounds_min()[a] - 1e-9);
          EXPECT_LE(q[a], s.bounds_max()[a] + 1e-9);
        }
      }
    }
  }
  // No solid inside the target's box, 1 cm grid (just above the support).
  const Eigen::Vector3d& h = t.half_size;
  for (double z = -h.z() + 1e-6; z <= h.z() + 1e-12; z += 0.01) {
    for (double x = -h.x(); x <= h.x() + 1e-12; x += 0.01) {
      for (double y = -h.y(); y <= h.y() + 1e-12; y += 0.01) {
        ASSERT_FALSE(s.occupied(at(t, x, y, z))) << t.support << " at " << x << "," << y << "," << z;
      }
    }
  }
  // The clearance's corners and the point above the centre are free too.
  const double gx = h.x() + clearance, gy = h.y() + clearance;
  for (double lx : {-gx, gx}) {
    for (double ly : {-gy, gy}) EXPECT_FALSE(s.occupied(at(t, lx, ly, h.z() + clearance))) << t.support;
  }
  EXPECT_FALSE(s.occupied(at(t, 0, 0, h.z() + clearance)));
}

TEST(Target, Supports) {
  const Scene s = deploy("small_room.json");
  std::set<std::string> names;
  for (const Support& sup : supports(s)) {
    const Solid& sd = s.solids()[sup.solid];
    names.insert(sd.name);
    EXPECT_EQ(sd.kind, Solid::Kind::kBox);
    EXPECT_DOUBLE_EQ(sup.top_z, sd.center.z() + sd.half_size.z());
    EXPECT_EQ(sup.center, sd.center.head<2>());
    EXPECT_EQ(sup.half, sd.half_size.head<2>());
    EXPECT_EQ(sup.yaw, sd.yaw);
  }
  EXPECT_TRUE(names.count("room/floor"));
  EXPECT_TRUE(names.count("table/top"));
  EXPECT_TRUE(names.count("box"));
  EXPECT_FALSE(names.count("room/ceiling"));
  EXPECT_FALSE(names.count("room/wall_xmin"));
  // Height range: the table top (0.75), its legs' tops (0.71, under it) and the box (0.95).
  std::set<std::string> high;
  for (const Support& sup : supports(s, 0.5, 1.0)) high.insert(s.solids()[sup.solid].name);
  EXPECT_EQ(high, (std::set<std::string>{"table/top", "table/leg1", "table/leg2", "table/leg3", "table/leg4",
                                         "box"}));
  std::set<std::string> top_only;
  for (const Support& sup : supports(s, 0.72, 0.8)) top_only.insert(s.solids()[sup.solid].name);
  EXPECT_EQ(top_only, (std::set<std::string>{"table/top"}));
  // The lab's top shelf board (1.8 m) is in the default range, the 2 m shelf's top board is not.
  const Scene lab = deploy("lab.json");
  std::set<std::string> lab_names;
  for (const Support& sup : supports(lab)) lab_names.insert(lab.solids()[sup.solid].name);
  EXPECT_TRUE(lab_names.count("shelf_north_1/board4"));
  EXPECT_FALSE(lab_names.count("shelf_north_2/board5"));
  EXPECT_TRUE(lab_names.count("cabinet_rotated"));
  EXPECT_FALSE(lab_names.count("pillar"));
}

TEST(Target, DeterministicAndVariedPerSeed) {
  const Scene s = deploy("lab.json");
  const auto a = place_target(s, kSize, 11);
  const auto b = place_target(s, kSize, 11);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->center, b->center);
  EXPECT_EQ(a->yaw, b->yaw);
  EXPECT_EQ(a->support, b->support);
  std::set<std::pair<double, double>> where;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const auto t = place_target(s, kSize, seed);
    ASSERT_TRUE(t);
    where.insert({t->center.x(), t->center.y()});
  }
  EXPECT_EQ(where.size(), 10u);
}

TEST(Target, EverySeedPlacesOnBothDeployScenes) {
  for (const char* name : {"lab.json", "small_room.json"}) {
    const Scene s = deploy(name);
    std::map<std::string, int> hist;
    for (std::uint64_t seed = 0; seed < 60; ++seed) {
      const auto t = place_target(s, kSize, seed);
      ASSERT_TRUE(t) << name << " seed " << seed;
      expect_valid(s, *t, kSize, 0.05);
      ++hist[t->support];
    }
    std::printf("[ supports ] %s:", name);
    for (const auto& [k, v] : hist) std::printf(" %s=%d", k.c_str(), v);
    std::printf("\n");
    EXPECT_GE(hist.size(), std::string(name) == "lab.json" ? 10u : 2u) << name;
  }
}

TEST(Target, TooSmallSupportsAreNeverChosen) {
  // A 0.239 m square box cannot hold a 0.2 m square footprint with 2 cm to spare at any yaw; a
  // 0.6 m one can. Both stand in the open on the floor.
  const json j = {
      {"room", {{"size", {4, 4, 3}}}},
      {"robot_start", {{"x", 0.5}, {"y", 0.5}}},
      {"objects",
       {{{"type", "box"}, {"name", "small"}, {"center", {1, 2, 0.25}}, {"size", {0.239, 0.239, 0.5}}},
        {{"type", "box"}, {"name", "big"}, {"center", {3, 2, 0.25}}, {"size", {0.6, 0.6, 0.5}}}}}};
  const Scene s = Scene::from_json(j);
  std::map<std::string, int> hist;
  for (std::uint64_t seed = 0; seed < 80; ++seed) {
    const auto t = place_target(s, kSize, seed);
    ASSERT_TRUE(t);
    expect_valid(s, *t, kSize, 0.05);
    ++hist[t->support];
  }
  EXPECT_EQ(hist.count("small"), 0u);
  EXPECT_GT(hist["big"], 20);
  EXPECT_GT(hist["room/floor"], 20);
  // A footprint larger than every support: no placement.
  EXPECT_FALSE(place_target(s, {6.0, 6.0, 0.1}, 0));
}

TEST(Target, ClearanceKeepsOffNeighbours) {
  // A table top 1.0 x 0.5 with a tall box in its middle: with 0.3 m clearance the target cannot
  // stand on the top (at most 0.25 m on either side of the box, less the footprint) but with no
  // clearance it can.
  const json j = {
      {"room", {{"size", {3, 3, 3}}}},
      {"robot_start", {{"x", 0.5}, {"y", 0.5}}},
      {"objects",
       {{{"type", "table"}, {"name", "t"}, {"center", {2, 2}}, {"size", {1.0, 0.5}}, {"height", 0.7}},
        {{"type", "box"}, {"name", "b"}, {"center", {2, 2, 1.0}}, {"size", {0.3, 0.5, 0.6}}}}}};
  const Scene s = Scene::from_json(j);
  int on_top = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto t = place_target(s, kSize, seed, 0.3);
    ASSERT_TRUE(t);
    expect_valid(s, *t, kSize, 0.3);
    on_top += t->support == "t/top";
  }
  EXPECT_EQ(on_top, 0);
  on_top = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto t = place_target(s, kSize, seed, 0.0);
    ASSERT_TRUE(t);
    expect_valid(s, *t, kSize, 0.0);
    on_top += t->support == "t/top";
  }
  EXPECT_GT(on_top, 0);
}

TEST(Target, BadArgumentsThrow) {
  const Scene s = deploy("small_room.json");
  const double nan = std::nan(""), inf = INFINITY;
  for (const Eigen::Vector3d& size : {Eigen::Vector3d(0, 0.2, 0.1), Eigen::Vector3d(0.2, -0.2, 0.1),
                                      Eigen::Vector3d(0.2, 0.2, nan), Eigen::Vector3d(inf, 0.2, 0.1)}) {
    EXPECT_THROW(place_target(s, size, 0), std::invalid_argument);
  }
  EXPECT_THROW(place_target(s, kSize, 0, -0.01), std::invalid_argument);
  EXPECT_THROW(place_target(s, kSize, 0, nan), std::invalid_argument);
  EXPECT_THROW(place_target(s, kSize, 0, inf), std::invalid_argument);
}

TEST(Target, OnATreeItStandsOnTheFloorTheGroundModelFinds) {
  // A 4 x 4 m scanned floor 0.4 m below z = 0 (free space above it up to 2 m) and a 0.8 m high
  // block: the target stands on the floor or on the block's top, clear of it, and a .bt scene
  // with the target added sees it in ray casts, occupied() and collisions.
  auto tree = std::make_shared<octomap::OcTree>(0.05);
  for (double x = 0.025; x < 4.0; x += 0.05)
    for (double y = 0.025; y < 4.0; y += 0.05) {
      tree->updateNode(octomap::point3d(x, y, -0.425), true);
      const bool block = x > 3.0 && y > 3.0;
      for (double z = -0.375; z < 1.6; z += 0.05) tree->updateNode(octomap::point3d(x, y, z), block && z < 0.4);
    }
  Scene s = Scene::from_octree(tree);
  EXPECT_TRUE(supports(s).empty());  // no solids
  int on_floor = 0, on_block = 0;
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    const auto t = place_target(s, kSize, seed);
    ASSERT_TRUE(t) << seed;
    const double bottom = t->center.z() - t->half_size.z();
    if (t->support == "floor") {
      EXPECT_NEAR(bottom, -0.4, 1e-6);
      ++on_floor;
    } else {
      EXPECT_NEAR(bottom, 0.4, 1e-6) << t->support;
      ++on_block;
    }
    EXPECT_FALSE(s.occupied(t->center));
  }
  EXPECT_GT(on_floor, 0);
  const auto t = place_target(s, kSize, 1);
  add_target(s, *t);
  EXPECT_TRUE(s.occupied(t->center));
  const Eigen::Vector3d from = t->center + Eigen::Vector3d(0.0, 0.0, 1.0);
  const auto d = s.raycast(from, -Eigen::Vector3d::UnitZ(), 3.0);
  ASSERT_TRUE(d);
  EXPECT_NEAR(*d, 1.0 - t->half_size.z(), 1e-6);  // the target's top, not the floor below it
  (void)on_block;
}

TEST(Target, AddTargetJoinsTheScene) {
  Scene s = deploy("lab.json");
  const std::size_t before = s.solids().size();
  const auto t = place_target(s, kSize, 3);
  ASSERT_TRUE(t);
  const std::uint32_t i = add_target(s, *t);
  EXPECT_EQ(i, before);
  ASSERT_EQ(s.solids().size(), before + 1);
  const Solid& sd = s.solids().back();
  EXPECT_EQ(sd.name, "target");
  EXPECT_EQ(sd.kind, Solid::Kind::kBox);
  EXPECT_EQ(sd.center, t->center);
  EXPECT_EQ(sd.half_size, t->half_size);
  EXPECT_EQ(sd.yaw, t->yaw);
  EXPECT_TRUE(s.occupied(t->center));
  // A ray towards the centre along the target's -x axis meets its +x face 4 cm out (inside the
  // clearance, so nothing else is in the way).
  const Eigen::Vector3d ex(std::cos(t->yaw), std::sin(t->yaw), 0.0);
  const Eigen::Vector3d o = t->center + (t->half_size.x() + 0.04) * ex;
  const auto hit = s.raycast_hit(o, -ex, 2.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->solid, i);
  EXPECT_EQ(hit->face, RayHit::kPosX);
  EXPECT_NEAR(hit->distance, 0.04, 1e-9);
  EXPECT_NEAR(*s.raycast(o, -ex, 2.0), 0.04, 1e-9);
  // From just above, the top is hit at its height.
  const auto down =
      s.raycast_hit(t->center + Eigen::Vector3d(0, 0, t->half_size.z() + 0.04), {0, 0, -1}, 2.0);
  ASSERT_TRUE(down);
  EXPECT_EQ(down->solid, i);
  EXPECT_EQ(down->face, RayHit::kPosZ);
  EXPECT_NEAR(down->distance, 0.04, 1e-9);
  // Placing again avoids the first target.
  const auto t2 = place_target(s, kSize, 3);
  ASSERT_TRUE(t2);
  EXPECT_NE(t2->center, t->center);
  expect_valid(s, *t2, kSize, 0.05);
}

}  // namespace
}  // namespace vsearch::sim
