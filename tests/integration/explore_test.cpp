// The exploration mission across all processes: `vsearch explore` on the small room, 10 views,
// every service its own process on a private domain (50). Asserts what the mission promises:
// unknown space falls, the robot never touches the world, every view stands where the robot fits
// (checked against the ground truth) with the head within its limits, and the report's files
// exist and parse.
#include "harness.hpp"

#include "vsearch/core/robot_description.hpp"
#include "vsearch/sim/collision.hpp"
#include "vsearch/sim/scene.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;

TEST(Explore, ShortMissionInTheSmallRoom) {
  TempDir tmp("explore");
  const std::string scene = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json";
  const auto run = process::run_command({std::string(VSEARCH_BIN_DIR) + "/vsearch", "explore", "--scene", scene, "--views",
                                          "10", "--out", (tmp.path / "out").string(), "--domain", "50"},
                                         150s);
  ASSERT_FALSE(run.timed_out) << run.output;
  ASSERT_EQ(run.status.kind, process::ExitKind::kExited) << run.output;
  ASSERT_EQ(run.status.code, 0) << run.output;
  // One progress line per view on the terminal, and the end.
  EXPECT_NE(run.output.find("view   1/10: unknown"), std::string::npos) << run.output;

  const auto out = tmp.path / "out";
  for (const char* f : {"metrics.json", "final_map.bt", "progress.csv", "pictures/top_view.png", "pictures/progress.png",
                        "logs/planner.log", "logs/hrp2_gateway.log", "logs/sim_plant.log", "logs/map_server.log"})
    EXPECT_TRUE(std::filesystem::exists(out / f) && std::filesystem::file_size(out / f) > 0) << f;
  const auto metrics = nlohmann::json::parse(std::ifstream(out / "metrics.json"));
  const auto views = metrics.at("views").get<int>();
  EXPECT_GE(views, 5) << metrics.at("end_reason");
  EXPECT_LE(views, 10);
  const auto& unknown = metrics.at("unknown_percent");
  ASSERT_EQ(static_cast<int>(unknown.size()), views);
  EXPECT_LT(unknown.back().get<double>(), unknown.front().get<double>() - 5.0);
  for (std::size_t k = 1; k < unknown.size(); ++k) EXPECT_LE(unknown[k].get<double>(), unknown[k - 1].get<double>());
  EXPECT_GT(metrics.at("observable_unknown_percent").back().get<double>(), 0.0);
  EXPECT_EQ(metrics.at("collisions").get<int>(), 0);
  EXPECT_GT(metrics.at("distance_m").get<double>(), 0.5);
  EXPECT_GT(metrics.at("wall_s").get<double>(), 0.0);
  EXPECT_GT(metrics.at("sim_s").get<double>(), metrics.at("motion_s").get<double>() - 1e-9);
  // The final map opens as an OctoMap .bt.
  octomap::OcTree tree(0.05);
  EXPECT_TRUE(tree.readBinary((out / "final_map.bt").string()));
  EXPECT_GT(tree.getNumLeafNodes(), 1000u);

  // Every view: where the robot's body fits in the ground truth (it got there), head within limits.
  const auto scene_truth = sim::Scene::load(scene);
  const auto robot = core::RobotDescription::load(std::string(VSEARCH_DEPLOY_DIR) + "/robots/hrp2.json");
  for (const auto& v : metrics.at("view_configurations")) {
    const double x = v.at("x"), y = v.at("y");
    EXPECT_GT(x, scene_truth.bounds_min().x());
    EXPECT_LT(x, scene_truth.bounds_max().x());
    EXPECT_GT(y, scene_truth.bounds_min().y());
    EXPECT_LT(y, scene_truth.bounds_max().y());
    ASSERT_TRUE(v.contains("head_pan_deg")) << v.dump();
    const double yaw = v.at("body_yaw_deg").get<double>() * M_PI / 180;
    EXPECT_FALSE(sim::body_collision(scene_truth, x, y, yaw, robot.half_length, robot.half_width, 0.05,
                                     robot.body_height))
        << "view at " << v.dump();
    EXPECT_LE(std::abs(v.at("head_pan_deg").get<double>()), 90.0 + 1e-6) << v.dump();
    EXPECT_LE(std::abs(v.at("head_tilt_deg").get<double>()), 90.0 + 1e-6) << v.dump();
    // The sensor configuration is the body's yaw plus the head's pan.
    const double pan = v.at("pan_deg").get<double>(), sum = v.at("body_yaw_deg").get<double>() + v.at("head_pan_deg").get<double>();
    EXPECT_NEAR(std::remainder(pan - sum, 360.0), 0.0, 1e-6) << v.dump();
  }
}

}  // namespace
}  // namespace vsearch::testing
