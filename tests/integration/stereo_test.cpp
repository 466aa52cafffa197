// Integration (issue 18): the stereo head's path with real processes on private DDS domains.
// - Domain 80: sim_plant --depth stereo, the stereo service and map_server; after a scripted
//   look-around the map's occupied voxels match the ground-truth surfaces the views saw
//   (the perception loop's method: one voxel of tolerance), the figures printed beside the
//   rendered path's bar (0.95).
// - Domain 81: the stereo service alone, sent bad pairs (two sizes, no right image, truncated,
//   unrectified, a bad encoding, bad intrinsics): each refused and counted by reason, and the
//   next, good pair becomes a cloud on sensor/cloud.
// - Domain 82: a whole `vsearch explore --depth stereo` whose stereo config keeps only depths of
//   2.4-2.6 m: views that see nothing there have no cloud, and the mission goes on past each of
//   them (the planner's view_data_timeout_s) to its budget instead of failing.
#include "harness.hpp"
#include "surface_match.hpp"

#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include "vsearch/bus/convert.hpp"

#include <nlohmann/json.hpp>

#include <vsearch/msg/sensingPubSubTypes.h>

#include <atomic>
#include <fstream>
#include <unordered_set>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;
constexpr double kHeadHeight = 1.4;

TEST(Stereo, LookAroundFromThePairsMapsTheSeenSurfaces) {
  TempDir tmp("stereo-perception");
  const std::string scene_path = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json";
  ServiceHarness h(80, tmp.path / "logs");
  h.start("map_server", {"--state-dir", (tmp.path / "state").string(), "--export-dir", tmp.path.string()});
  h.start("stereo", {});
  h.start("sim_plant", {"--scene", scene_path, "--depth", "stereo"});
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "stereo", bus::kSensorCloud.name);
  wait_matched(h, "stereo", bus::kSensorStereo.name);
  wait_matched(h, "sim_plant", bus::kSensorStereo.name);
  const std::vector<ViewPose> views = look_around(h, 8, {-30, 0});
  ASSERT_EQ(views.size(), 16u);
  ASSERT_TRUE(process::Supervisor::wait_until(
      [&] { return h.monitor.counter("map_server", "processed") >= 16; }, 60s))
      << h.supervisor.read_log("stereo") << h.supervisor.read_log("map_server");
  EXPECT_TRUE(
      process::Supervisor::wait_until([&] { return h.monitor.counter("stereo", "clouds") >= 16; }, 10s));
  auto r = h.requester.call("map_server", "save",
                            nlohmann::json{{"path", (tmp.path / "map.ot").string()}}.dump(), 10s);
  ASSERT_TRUE(r && r->error_code == 0);
  const world::OccupancyMap map = world::OccupancyMap::load((tmp.path / "map.ot").string());

  const SurfaceMatch sm = surface_match(map, scene_path, views, kHeadHeight);
  ASSERT_GT(sm.occupied, 1000u);
  const double precision = sm.precision, recall = sm.recall;
  std::cout << "from stereo: precision " << precision << " recall " << recall << " (" << sm.occupied
            << " occupied, " << sm.truth << " ground-truth surface voxels; the rendered path's bar is 0.95)"
            << std::endl;
  EXPECT_GE(precision, 0.85);  // 0.886 measured (0.962 with stricter matching, which leaves the floor unseen)
  EXPECT_GE(recall, 0.8);      // 0.861: textureless and far surfaces are not matched
}

msg::StereoPair pair_of(const sim::ImageFrame& l, const sim::ImageFrame& r, std::uint64_t view) {
  msg::StereoPair m;
  m.header().stamp(bus::now_stamp());
  m.view_id(view);
  m.sensor_pose(bus::to_msg(l.sensor_pose));
  msg::CameraIntrinsics k;
  k.fx(l.camera.fx);
  k.fy(l.camera.fy);
  k.cx(l.camera.cx);
  k.cy(l.camera.cy);
  k.baseline(0.14);
  m.intrinsics(k);
  m.width(static_cast<std::uint32_t>(l.camera.width));
  m.height(static_cast<std::uint32_t>(l.camera.height));
  m.encoding("mono8");
  m.left(l.grey);
  m.right(r.grey);
  m.max_range(6.0f);
  m.recognize(false);
  return m;
}

TEST(Stereo, BadPairsAreRefusedAndCountedTheNextIsMapped) {
  TempDir tmp("stereo-bad");
  ServiceHarness h(81, tmp.path / "logs");
  h.start("stereo", {});
  auto out = h.participant.writer<msg::StereoPairPubSubType>(bus::kSensorStereo);
  std::atomic<int> clouds{0};
  std::atomic<std::uint64_t> last_view{0};
  auto in = h.participant.reader<msg::DepthCloudPubSubType>(bus::kSensorCloud, [&](const msg::DepthCloud& c) {
    ++clouds;
    last_view = c.view_id();
  });
  wait_matched(h, "stereo", bus::kSensorStereo.name);
  wait_matched(h, "stereo", bus::kSensorCloud.name);
  const sim::Scene scene = sim::Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  sim::ImageCameraParams ip;
  const Eigen::Isometry3d pose = core::sensor_pose({1.2, 3.0, 0.0, -0.35}, kHeadHeight);
  const auto l = sim::render_image(scene, pose, ip, std::nullopt, nullptr, 1);
  const auto r =
      sim::render_image(scene, pose * Eigen::Translation3d(0.14, 0, 0), ip, std::nullopt, nullptr, 2);
  ip.width = 320;
  ip.height = 240;
  const auto small =
      sim::render_image(scene, pose * Eigen::Translation3d(0.14, 0, 0), ip, std::nullopt, nullptr, 2);
  std::vector<std::pair<std::string, msg::StereoPair>> bad;
  {
    auto m = pair_of(l, small, 1);  // the right image 320 x 240: as many bytes as it has, not 640 x 480's
    bad.emplace_back("rejected.truncated", m);
  }
  {
    auto m = pair_of(l, r, 2);
    m.right({});
    bad.emplace_back("rejected.empty", m);
  }
  {
    auto m = pair_of(l, r, 3);
    std::vector<std::uint8_t> low(r.grey.size(), 40);  // 8 rows lower: not rectified
    std::copy(r.grey.begin(), r.grey.end() - 8 * 640, low.begin() + 8 * 640);
    m.right(low);
    bad.emplace_back("rejected.unrectified", m);
  }
  {
    auto m = pair_of(l, r, 4);
    m.encoding("bgr8");
    bad.emplace_back("rejected.bad_encoding", m);
  }
  {
    auto m = pair_of(l, r, 5);
    auto k = m.intrinsics();
    k.baseline(std::nan(""));
    m.intrinsics(k);
    bad.emplace_back("rejected.bad_intrinsics", m);
  }
  for (const auto& [counter, m] : bad) {
    out->write(m);
    EXPECT_TRUE(process::Supervisor::wait_until(
        [&, c = counter] { return h.monitor.counter("stereo", c) >= 1; }, 20s))
        << counter << "\n"
        << h.supervisor.read_log("stereo");
  }
  EXPECT_EQ(clouds.load(), 0);
  EXPECT_TRUE(h.supervisor.running("stereo"));
  out->write(pair_of(l, r, 6));
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return clouds.load() >= 1; }, 20s))
      << h.supervisor.read_log("stereo");
  EXPECT_EQ(last_view.load(), 6u);
  EXPECT_TRUE(
      process::Supervisor::wait_until([&] { return h.monitor.counter("stereo", "pairs") == 6; }, 10s));
}

TEST(Stereo, AViewWithoutACloudDoesNotEndTheMission) {
  TempDir tmp("stereo-mission");
  namespace fs = std::filesystem;
  const fs::path stereo_config = tmp.path / "stereo.json", planner_config = tmp.path / "planner.json";
  std::ofstream(stereo_config) << nlohmann::json{{"min_range", 2.4}, {"max_range", 2.6}}.dump();
  std::ofstream(planner_config) << nlohmann::json{{"view_data_timeout_s", 2.0}}.dump();
  const fs::path out = tmp.path / "out";
  const auto run = process::run_command({std::string(VSEARCH_BIN_DIR) + "/vsearch",
                                         "explore",
                                         "--scene",
                                         std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json",
                                         "--views",
                                         "6",
                                         "--depth",
                                         "stereo",
                                         "--stereo-config",
                                         stereo_config.string(),
                                         "--planner-config",
                                         planner_config.string(),
                                         "--no-observable",
                                         "--no-record",
                                         "--workers",
                                         "1",
                                         "--domain",
                                         "82",
                                         "--out",
                                         out.string()},
                                        180s);
  ASSERT_FALSE(run.timed_out) << run.output;
  ASSERT_EQ(run.status.kind, process::ExitKind::kExited) << run.output;
  EXPECT_EQ(run.status.code, 0) << run.output;
  std::ifstream in(out / "metrics.json");
  ASSERT_TRUE(in) << run.output;
  const auto m = nlohmann::json::parse(in);
  EXPECT_EQ(m.value("end_reason", ""), "view budget spent (6 views)") << run.output;
  const auto counters = m["planner"]["counters"];
  const std::uint64_t missing = counters.value("mission.view_without_map", 0);
  std::cout << missing << " of 6 views without a cloud; the mission ended: " << m.value("end_reason", "")
            << "\n";
  EXPECT_GE(missing, 1u) << "no view lost its cloud: the case is not exercised\n" << run.output;
}

}  // namespace
}  // namespace vsearch::testing
