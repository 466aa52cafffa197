// Integration: the visibility map service with the map server (and sim_plant) as processes.
//   Loop (domain 45): after a look-around in the lab, visibility_map publishes the candidate views
//   of the map server's current version (local maxima of the visibility map over the reachable
//   area, sorted by visibility) and writes its pictures as PNG; killed and restarted, it joins
//   late and publishes the same candidates again.
//   Bad input (domain 46): a robot outside the map gets no candidates (one on an occupied cell
//   does: it stands there, the cell is an artefact), only
//   a counter and a status detail; a forged delta that skips versions is counted, and the service
//   resynchronises from a snapshot and keeps publishing for the next real version.
#include "harness.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <mutex>
#include <thread>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;

// The latest candidate set on vismap/candidates, and how many arrived.
class CandidateWatch {
 public:
  explicit CandidateWatch(bus::Participant& p)
      : in_(p.reader<msg::CandidateSetPubSubType>(bus::kCandidates, [this](const msg::CandidateSet& c) {
          std::lock_guard<std::mutex> lock(m_);
          latest_ = c;
          ++count_;
        })) {}
  std::optional<msg::CandidateSet> latest() const {
    std::lock_guard<std::mutex> lock(m_);
    return latest_;
  }
  std::size_t count() const {
    std::lock_guard<std::mutex> lock(m_);
    return count_;
  }
  // Waits for a set computed on that map version.
  std::optional<msg::CandidateSet> wait_for_version(std::uint64_t version, std::chrono::milliseconds timeout) const {
    std::optional<msg::CandidateSet> out;
    process::Supervisor::wait_until(
        [&] {
          out = latest();
          return out && out->header().map_version() == version;
        },
        timeout);
    if (out && out->header().map_version() != version) out.reset();
    return out;
  }

 private:
  mutable std::mutex m_;
  std::optional<msg::CandidateSet> latest_;
  std::size_t count_ = 0;
  std::unique_ptr<bus::Reader<msg::CandidateSetPubSubType>> in_;
};

nlohmann::json stats(ServiceHarness& h, const std::string& service) {
  auto r = h.requester.call(service, "stats", "", 20s);
  EXPECT_TRUE(r && r->error_code == 0) << service << " stats: " << (r ? r->message : "no reply");
  return r && r->error_code == 0 ? nlohmann::json::parse(r->body_json) : nlohmann::json::object();
}

std::uint64_t counter(ServiceHarness& h, const std::string& name) { return h.monitor.counter("visibility_map", name); }

bool starts_with_png_signature(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig, 8) == std::string("\x89PNG\r\n\x1a\n", 8);
}

TEST(VisibilityMap, LookAroundGivesCandidatesOfTheCurrentMapAndPictures) {
  TempDir tmp("vismap-loop");
  const std::string scene_path = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json";
  ServiceHarness h(45, tmp.path / "logs");
  CandidateWatch watch(h.participant);
  h.start("map_server", {});
  h.start("sim_plant", {"--scene", scene_path});
  h.start("visibility_map", {"--export-dir", tmp.path.string()});
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "sim_plant", bus::kSensorCloud.name);
  for (const char* t : {bus::kMapSnapshot.name, bus::kMapDelta.name, bus::kRobotState.name})
    wait_matched(h, "visibility_map", t);

  const auto views = look_around(h, 6, {-15, 10});
  ASSERT_EQ(views.size(), 12u);
  const std::uint64_t version = stats(h, "map_server").value("version", std::uint64_t{0});
  ASSERT_EQ(version, 12u);
  const auto set = watch.wait_for_version(version, 90s);
  ASSERT_TRUE(set.has_value()) << "no candidate set of map version " << version << "; log:\n"
                               << h.supervisor.read_log("visibility_map");

  const auto& cs = set->candidates();
  ASSERT_FALSE(cs.empty());
  const nlohmann::json st = stats(h, "visibility_map");
  ASSERT_TRUE(st.contains("grid")) << st.dump();
  const std::uint64_t nx = st["grid"]["nx"], ny = st["grid"]["ny"], np = st["grid"]["pan_bins"],
                      nt = st["grid"]["tilt_bins"];
  EXPECT_EQ(set->configurations(), nx * ny * np * nt);
  EXPECT_GT(set->configurations(), 1000000u);
  EXPECT_EQ(st.value("candidates_version", std::uint64_t{0}), version);
  EXPECT_EQ(st.value("candidates", std::size_t{0}), cs.size());
  EXPECT_GT(st.value("boundary_voxels", std::size_t{0}), 1000u);
  EXPECT_EQ(set->header().frame_id(), "world");
  EXPECT_NEAR(set->robot().x(), views[0].x, 1e-9);
  EXPECT_NEAR(set->robot().y(), views[0].y, 1e-9);

  const sim::Scene scene = sim::Scene::load(scene_path);
  const auto lo = scene.bounds_min(), hi = scene.bounds_max();
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const auto& c = cs[i].config();
    ASSERT_GT(cs[i].visibility(), 0u) << "candidate " << i;
    if (i > 0) {
      ASSERT_GE(cs[i - 1].visibility(), cs[i].visibility()) << "not sorted at " << i;
    }
    ASSERT_TRUE(c.x() >= lo.x() && c.x() <= hi.x() && c.y() >= lo.y() && c.y() <= hi.y())
        << "candidate " << i << " at (" << c.x() << ", " << c.y() << ") outside the scene";
    ASSERT_TRUE(c.tilt() >= -M_PI / 2 && c.tilt() <= M_PI / 2) << "tilt " << c.tilt();
    ASSERT_TRUE(c.pan() >= -M_PI && c.pan() <= M_PI) << "pan " << c.pan();
  }
  std::cout << cs.size() << " candidates of " << set->configurations() << " configurations (" << nx << " x " << ny
            << " cells x " << np << " pan x " << nt << " tilt), best visibility " << cs.front().visibility()
            << "; " << st["boundary_voxels"] << " boundary voxels, " << st["reachable_cells"]
            << " reachable cells; timings " << st["timings_ms"].dump() << std::endl;
  EXPECT_GE(counter(h, "full_recomputes"), 1u);
  EXPECT_GE(counter(h, "published"), 1u);

  // Pictures of the latest candidates.
  const auto dir = tmp.path / "pictures";
  auto r = h.requester.call("visibility_map", "pictures", nlohmann::json{{"dir", dir.string()}}.dump(), 30s);
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->error_code, 0) << r->message;
  const auto files = nlohmann::json::parse(r->body_json).at("files");
  EXPECT_EQ(files.size(), 2u);
  for (const char* f : {"clusters.png", "candidates.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
    EXPECT_TRUE(starts_with_png_signature((dir / f).string())) << f << " is not a PNG";
  }
  // A request without a directory is refused with a reason.
  r = h.requester.call("visibility_map", "pictures", "{}", 10s);
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(r->error_code, 0);
  EXPECT_NE(r->message.find("dir"), std::string::npos) << r->message;
  // Nor anywhere outside its export directory (any participant can ask).
  const auto outside = tmp.path.parent_path() / ("not-" + tmp.path.filename().string());
  for (const std::string& asked : {outside.string(), (tmp.path / ".." / "elsewhere").string()}) {
    r = h.requester.call("visibility_map", "pictures", nlohmann::json{{"dir", asked}}.dump(), 10s);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->error_code, 4) << asked << ": " << r->message;
    EXPECT_NE(r->message.find("outside the export directory"), std::string::npos) << r->message;
  }
  EXPECT_FALSE(std::filesystem::exists(outside));
  EXPECT_EQ(stats(h, "visibility_map")["counters"].value("rejected.bad_pictures_path", 0), 2);
  EXPECT_TRUE(h.supervisor.running("visibility_map"));
  std::cout << "counters: " << stats(h, "visibility_map")["counters"].dump() << std::endl;

  // Killed and restarted, it joins late (the latest snapshot and the deltas kept since) and
  // publishes the candidates of the same map version again.
  const std::size_t before = watch.count();
  h.supervisor.kill("visibility_map");
  h.supervisor.restart("visibility_map");
  h.wait_running("visibility_map");
  ASSERT_TRUE(process::Supervisor::wait_until(
      [&] {
        const auto s = watch.latest();
        return watch.count() > before && s && s->header().map_version() == version;
      },
      60s))
      << h.supervisor.read_log("visibility_map");
  const auto again = watch.latest();
  EXPECT_EQ(again->candidates().size(), cs.size());
  EXPECT_EQ(again->configurations(), set->configurations());
}

// A wall patch 2 m in front of the sensor at (0, 0, 1.4), along azimuth yaw: 1 m wide, 1.6 m tall.
msg::DepthCloud wall_cloud(std::uint64_t view, double yaw) {
  msg::DepthCloud c;
  c.view_id(view);
  c.sensor_pose(bus::to_msg(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.4))));
  c.max_range(5.0f);
  std::vector<float> xyz;
  const double d = 2.02, cy = std::cos(yaw), sy = std::sin(yaw);
  for (int i = -12; i <= 12; ++i)
    for (int j = 0; j <= 40; ++j) {
      const double u = 0.04 * i;  // along the wall
      xyz.insert(xyz.end(), {static_cast<float>(d * cy - u * sy), static_cast<float>(d * sy + u * cy),
                             static_cast<float>(0.1 + 0.04 * j)});
    }
  c.xyz(xyz);
  return c;
}

msg::RobotState robot_at(double x, double y, std::uint64_t seq) {
  msg::RobotState s;
  s.header().stamp(bus::now_stamp());
  s.header().seq(seq);
  s.header().frame_id("world");
  msg::Pose2D p;
  p.x(x);
  p.y(y);
  p.yaw(0.0);
  s.body(p);
  s.head_height(1.4);
  return s;
}

TEST(VisibilityMap, BadRobotPositionsAndVersionGapsAreCountedAndItKeepsServing) {
  TempDir tmp("vismap-bad");
  ServiceHarness h(46, tmp.path / "logs");
  CandidateWatch watch(h.participant);
  h.start("map_server", {});
  h.start("visibility_map", {});
  auto clouds = h.participant.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  auto robot = h.participant.writer<msg::RobotStatePubSubType>(bus::kRobotState);
  ASSERT_TRUE(clouds->wait_for_matched(1, 10s));
  ASSERT_TRUE(robot->wait_for_matched(1, 10s));
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "visibility_map", bus::kRobotState.name);
  wait_matched(h, "visibility_map", bus::kMapDelta.name);

  // Version 1; no robot state yet: nothing is published.
  clouds->write(wall_cloud(1, 0.0));
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return stats(h, "visibility_map").value("version", 0) == 1; }, 20s))
      << h.supervisor.read_log("visibility_map");
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(watch.count(), 0u);

  // Outside the map.
  robot->write(robot_at(50.0, 50.0, 1));
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "rejected.robot_outside_map") >= 1; }, 20s))
      << h.supervisor.read_log("visibility_map");
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(watch.count(), 0u) << "candidates published for a robot outside the map";
  {
    auto st = h.monitor.latest("visibility_map");
    ASSERT_TRUE(st.has_value());
    EXPECT_NE(st->last_error().find("outside the map"), std::string::npos) << st->last_error();
  }
  const std::string log1 = h.supervisor.read_log("visibility_map");
  EXPECT_NE(log1.find("is outside the map"), std::string::npos) << log1;
  // On the wall's columns: the robot stands there, so the occupied cell under it is an artefact
  // (reachable_area): candidates from there, not a refusal (a mission must not hang on it).
  robot->write(robot_at(2.025, 0.0, 2));
  auto on_wall = watch.wait_for_version(1, 30s);
  ASSERT_TRUE(on_wall.has_value()) << h.supervisor.read_log("visibility_map");
  EXPECT_NEAR(on_wall->robot().x(), 2.025, 1e-12);

  // A valid position: candidates of version 1.
  robot->write(robot_at(0.0, 0.0, 3));
  std::optional<msg::CandidateSet> set;
  process::Supervisor::wait_until(
      [&] {
        set = watch.latest();
        return set && set->header().map_version() == 1 && std::abs(set->robot().x()) < 1e-9;
      },
      30s);
  ASSERT_TRUE(set.has_value()) << h.supervisor.read_log("visibility_map");
  EXPECT_FALSE(set->candidates().empty());
  EXPECT_NEAR(set->robot().x(), 0.0, 1e-12);

  // A forged delta that skips ahead: counted, logged with both versions, then a resync from the
  // map server's snapshot (which is still version 1: the forged delta must not be applied).
  {
    auto deltas = h.participant.writer<msg::MapDeltaPubSubType>(bus::kMapDelta);
    ASSERT_TRUE(deltas->wait_for_matched(1, 10s));
    msg::MapDelta d;
    d.header().stamp(bus::now_stamp());
    d.header().frame_id("world");
    d.header().map_version(5);
    d.base_version(4);
    d.resolution(0.05);
    msg::VoxelUpdate u;
    u.kx(32768 + 10);
    u.ky(32768);
    u.kz(32768 + 20);
    u.log_odds(2.0f);
    u.state(static_cast<std::uint8_t>(world::VoxelState::kOccupied));
    d.voxels({u});
    const std::uint64_t resyncs = counter(h, "resyncs");
    deltas->write(d);
    ASSERT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "rejected.version_gap") >= 1; }, 20s))
        << h.supervisor.read_log("visibility_map");
    ASSERT_TRUE(process::Supervisor::wait_until([&] { return counter(h, "resyncs") > resyncs; }, 20s))
        << h.supervisor.read_log("visibility_map");
    const std::string log = h.supervisor.read_log("visibility_map");
    EXPECT_NE(log.find("map/delta 4 -> 5 skips versions: the replica is at version 1"), std::string::npos) << log;
    EXPECT_EQ(stats(h, "visibility_map").value("version", 0), 1);
  }

  // The next real version still comes through.
  clouds->write(wall_cloud(2, M_PI / 2));
  set = watch.wait_for_version(2, 30s);
  ASSERT_TRUE(set.has_value()) << h.supervisor.read_log("visibility_map");
  EXPECT_FALSE(set->candidates().empty());
  EXPECT_EQ(stats(h, "visibility_map").value("version", 0), 2);
  EXPECT_TRUE(h.supervisor.running("visibility_map"));
  std::cout << "counters: " << stats(h, "visibility_map")["counters"].dump() << std::endl;
}

}  // namespace
}  // namespace vsearch::testing
