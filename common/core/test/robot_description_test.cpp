// The robot description: the HRP-2 file loads with its values, and a description with a missing,
// unknown, mistyped or out-of-range key is refused naming the key.
#include "vsearch/core/config.hpp"
#include "vsearch/core/robot_description.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

namespace vsearch::core {
namespace {

TEST(RobotDescription, Hrp2FileLoads) {
  const auto r = RobotDescription::load(VSEARCH_DEPLOY_DIR "/robots/hrp2.json");
  EXPECT_EQ(r.name, "HRP-2");
  EXPECT_DOUBLE_EQ(r.visual_plane_height, 1.4);
  EXPECT_NEAR(r.pan_max, M_PI / 2, 1e-12);
  EXPECT_NEAR(r.tilt_min, -M_PI / 2, 1e-12);
  EXPECT_NEAR(r.hfov, 33.0 * M_PI / 180, 1e-12);
  EXPECT_NEAR(r.footprint_radius(), std::hypot(0.30, 0.25), 1e-12);
  EXPECT_TRUE(r.head_within_limits(M_PI / 2, -M_PI / 2));
  EXPECT_FALSE(r.head_within_limits(M_PI / 2 + 0.01, 0));
  EXPECT_FALSE(r.head_within_limits(0, std::nan("")));
  EXPECT_EQ(r.head_limits_text(), "pan [-90, 90], tilt [-90, 90] deg");
  // to_json round-trips
  const auto again = RobotDescription::from_json(r.to_json());
  EXPECT_EQ(again.to_json(), r.to_json());
}

void expect_refused(nlohmann::json j, const std::string& naming) {
  try {
    RobotDescription::from_json(j);
    ADD_FAILURE() << "accepted: " << j.dump();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(naming), std::string::npos) << e.what();
  }
}

TEST(RobotDescription, BadDescriptionsNameTheKey) {
  const nlohmann::json good = RobotDescription{}.to_json();
  auto j = good;
  j.erase("safety_margin");
  expect_refused(j, "safety_margin");
  j = good;
  j["head"].erase("speed_deg_s");
  expect_refused(j, "speed_deg_s");
  j = good;
  j["camera"]["fov"] = 33;
  expect_refused(j, "fov");
  j = good;
  j["walking"]["speed"] = "fast";
  expect_refused(j, "speed");
  j = good;
  j["head"]["tilt_max_deg"] = 120;
  expect_refused(j, "tilt_max_deg");
  j = good;
  j["footprint"]["half_width"] = -0.2;
  expect_refused(j, "half_width");
  j = good;
  j["visual_plane_height"] = nullptr;
  expect_refused(j, "visual_plane_height");
  EXPECT_THROW(RobotDescription::load("/no/such/robot.json"), ConfigError);
}

}  // namespace
}  // namespace vsearch::core
