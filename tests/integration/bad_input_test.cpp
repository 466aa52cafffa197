// Component: map_server (domain 43) and sim_plant (domain 44) refuse bad input with a log line
// naming what was wrong, count it by reason, and keep serving; a save request writes only
// inside the map server's export directory.
#include "harness.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <vsearch/msg/sensingPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;

msg::DepthCloud good_cloud(std::uint64_t view) {
  msg::DepthCloud c;
  c.view_id(view);
  c.sensor_pose(bus::to_msg(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.4))));
  c.max_range(5.0f);
  std::vector<float> xyz;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) xyz.insert(xyz.end(), {2.0f, 0.02f * i, 1.4f + 0.02f * j});
  c.xyz(xyz);
  return c;
}

std::uint64_t counter(ServiceHarness& h, const std::string& name) { return h.monitor.counter("map_server", name); }

TEST(BadInput, MapServerRejectsBadCloudsAndKeepsServing) {
  TempDir tmp("badinput");
  {
    std::ofstream cfg(tmp.path / "map_server.json");
    cfg << nlohmann::json{{"max_points", 5000}}.dump();
  }
  ServiceHarness h(43, tmp.path / "logs");
  h.start("map_server", {"--config", (tmp.path / "map_server.json").string(), "--state-dir", (tmp.path / "state").string()});
  auto out = h.participant.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  wait_matched(h, "map_server", bus::kSensorCloud.name);

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  auto c = good_cloud(1);
  c.xyz()[7] = nan;
  out->write(c);
  c = good_cloud(2);
  c.xyz()[30] = inf;
  out->write(c);
  c = good_cloud(3);
  msg::Pose3D bad_pose = c.sensor_pose();
  bad_pose.x(std::numeric_limits<double>::quiet_NaN());
  c.sensor_pose(bad_pose);
  out->write(c);
  c = good_cloud(4);
  c.xyz().clear();
  out->write(c);
  c = good_cloud(5);
  c.xyz(std::vector<float>(3 * 6000, 1.0f));  // over max_points
  out->write(c);
  c = good_cloud(6);
  c.xyz().push_back(1.0f);  // not a multiple of 3
  out->write(c);
  c = good_cloud(8);  // finite, a unit quaternion, and 5 km away: once, this ended the service
  bad_pose = c.sensor_pose();
  bad_pose.x(5000);
  c.sensor_pose(bad_pose);
  out->write(c);
  c = good_cloud(9);
  c.xyz()[3] = 1e30f;  // finite, and beyond anything the octree holds
  out->write(c);
  out->write(good_cloud(7));

  ASSERT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "processed") == 1; }, 10s));
  EXPECT_EQ(counter(h, "rejected.nonfinite_point"), 2u);
  EXPECT_EQ(counter(h, "rejected.bad_sensor_pose"), 1u);
  EXPECT_EQ(counter(h, "rejected.empty_cloud"), 1u);
  EXPECT_EQ(counter(h, "rejected.oversized_cloud"), 1u);
  EXPECT_EQ(counter(h, "rejected.truncated_cloud"), 1u);
  EXPECT_EQ(counter(h, "rejected.sensor_outside_map"), 1u);
  EXPECT_EQ(counter(h, "rejected.point_outside_map"), 1u);
  const std::string log = h.supervisor.read_log("map_server");
  EXPECT_NE(log.find("view 1 rejected: xyz point 2 is not finite"), std::string::npos) << log;
  EXPECT_NE(log.find("view 5 rejected: 6000 points, over the limit of 5000"), std::string::npos) << log;
  EXPECT_TRUE(h.supervisor.running("map_server"));

  // A truncated .bt is refused with the reason; a corrupt one too; the map stays as it was.
  world::OccupancyMap m;
  m.insert_cloud({0, 0, 1}, {{1, 0, 1}, {1, 0.5f, 1}, {2, 0, 1}}, 5.0);
  const std::string bytes = m.to_bt_bytes();
  std::ofstream(tmp.path / "truncated.bt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  std::ofstream(tmp.path / "garbage.bt", std::ios::binary) << "this is not an octree\n";
  for (const char* f : {"truncated.bt", "garbage.bt"}) {
    auto r = h.requester.call("map_server", "load", nlohmann::json{{"path", (tmp.path / f).string()}}.dump(), 10s);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->error_code, 2) << r->message;
    EXPECT_NE(r->message.find(f), std::string::npos) << r->message;
  }
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "rejected.bad_map_file") == 2; }, 5s));
  auto stats = h.requester.call("map_server", "stats", "", 10s);
  ASSERT_TRUE(stats.has_value());
  EXPECT_EQ(nlohmann::json::parse(stats->body_json).at("version").get<int>(), 1);
  out->write(good_cloud(10));
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "processed") == 2; }, 10s));

  // Any participant can ask for a save: the file may only go inside the export directory (here
  // none was given: the state directory). Outside it, or with no directory, it is refused.
  for (const char* bad : {"/tmp/vsearch-elsewhere.bt", "../escape.bt"}) {
    auto r = h.requester.call("map_server", "save", nlohmann::json{{"path", bad}}.dump(), 10s);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->error_code, 2) << r->message;
    EXPECT_NE(r->message.find("outside the export directory"), std::string::npos) << r->message;
  }
  EXPECT_FALSE(std::filesystem::exists("/tmp/vsearch-elsewhere.bt"));
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "escape.bt"));
  auto saved = h.requester.call("map_server", "save", nlohmann::json{{"path", "inside.bt"}}.dump(), 10s);
  ASSERT_TRUE(saved.has_value());
  EXPECT_EQ(saved->error_code, 0) << saved->message;
  EXPECT_TRUE(std::filesystem::exists(tmp.path / "state" / "inside.bt"));
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "rejected.bad_save_path") == 2; }, 5s));
  EXPECT_TRUE(h.supervisor.running("map_server"));
}

// A flood of clouds faster than the map server integrates them: each is integrated or dropped
// and counted, and the server keeps answering (its receive thread never blocks).
TEST(BadInput, MapServerFloodIsCountedAndItKeepsServing) {
  TempDir tmp("flood");
  ServiceHarness h(43, tmp.path / "logs");
  h.start("map_server", {});
  auto out = h.participant.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  constexpr int kClouds = 120;
  for (int i = 0; i < kClouds; ++i) {
    auto c = good_cloud(static_cast<std::uint64_t>(i + 1));
    // Points all around at 4 m: many long rays, so each cloud takes a while to integrate.
    std::vector<float> xyz;
    std::mt19937 rng(static_cast<unsigned>(i));
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (int k = 0; k < 40000; ++k) {
      Eigen::Vector3f d(n(rng), n(rng), n(rng));
      d = d.normalized() * 4.0f + Eigen::Vector3f(0, 0, 1.4f);
      xyz.insert(xyz.end(), {d.x(), d.y(), d.z()});
    }
    c.xyz(std::move(xyz));
    out->write(c);
  }
  ASSERT_TRUE(process::Supervisor::wait_until(
      [&] { return counter(h, "processed") + counter(h, "rejected.queue_full") == kClouds; }, 60s))
      << "processed " << counter(h, "processed") << ", dropped " << counter(h, "rejected.queue_full");
  std::cout << "flood of " << kClouds << ": " << counter(h, "processed") << " integrated, "
            << counter(h, "rejected.queue_full") << " dropped" << std::endl;
  auto stats = h.requester.call("map_server", "stats", "", 10s);
  ASSERT_TRUE(stats.has_value());
  EXPECT_EQ(nlohmann::json::parse(stats->body_json).at("version").get<std::uint64_t>(), counter(h, "processed"));
}

TEST(BadInput, MapServerStartsFromACorruptStateAndCountsIt) {
  TempDir tmp("corruptstate");
  std::filesystem::create_directories(tmp.path / "state");
  std::ofstream(tmp.path / "state" / "state.json") << R"({"version": 9, "map": "map-9.bt"})";
  std::ofstream(tmp.path / "state" / "map-9.bt", std::ios::binary) << "# Octomap OcTree binary file\nid OcTree\n";
  ServiceHarness h(43, tmp.path / "logs");
  h.start("map_server", {"--state-dir", (tmp.path / "state").string()});
  EXPECT_EQ(h.monitor.counter("map_server", "rejected.corrupt_state"), 1u);
  EXPECT_NE(h.supervisor.read_log("map_server").find("cannot restore"), std::string::npos);
  auto out = h.participant.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  out->write(good_cloud(1));
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("map_server", "processed") == 1; }, 10s));
}

TEST(BadInput, SimPlantRefusesBadCommands) {
  TempDir tmp("simbad");
  ServiceHarness h(44, tmp.path / "logs");
  h.start("sim_plant", {"--scene", std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json"});
  auto out = h.participant.writer<msg::RobotCommandPubSubType>(bus::kRobotCommand);
  std::mutex m;
  std::map<std::uint64_t, msg::CommandResult> results;
  auto in = h.participant.reader<msg::CommandResultPubSubType>(bus::kCommandResult, [&](const msg::CommandResult& r) {
    std::lock_guard<std::mutex> lock(m);
    results[r.command_id()] = r;
  });
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  ASSERT_TRUE(in->wait_for_matched(1, 10s));
  wait_matched(h, "sim_plant", bus::kRobotCommand.name);
  msg::RobotCommand c;
  c.command_id(1);
  msg::Pose2D p;
  p.x(std::nan(""));
  c.body_path({p});
  out->write(c);
  c.command_id(2);
  c.body_path({});
  c.head_tilt(2.0);  // beyond +-90 deg
  out->write(c);
  c.command_id(4);
  c.head_tilt(0.0);
  p.x(1e9);  // finite: once, the robot was moved there
  p.y(1e9);
  p.yaw(0);
  c.body_path({p});
  out->write(c);
  c.command_id(3);
  c.body_path({});
  out->write(c);
  ASSERT_TRUE(process::Supervisor::wait_until([&] { std::lock_guard<std::mutex> l(m); return results.size() == 4; }, 10s));
  EXPECT_FALSE(results[4].reached());
  EXPECT_NE(results[4].reason().find("outside the scene"), std::string::npos) << results[4].reason();
  EXPECT_FALSE(results[1].reached());
  EXPECT_NE(results[1].reason().find("non-finite"), std::string::npos);
  EXPECT_FALSE(results[2].reached());
  EXPECT_NE(results[2].reason().find("90"), std::string::npos);
  EXPECT_TRUE(results[3].reached());
  EXPECT_TRUE(h.supervisor.running("sim_plant"));
}

}  // namespace
}  // namespace vsearch::testing
