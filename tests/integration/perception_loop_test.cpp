// Integration: sim_plant and map_server as separate processes on a private DDS domain (42).
// After a scripted look-around, the map's occupied voxels match the ground-truth surfaces the
// views saw (precision and recall >= 0.95, one voxel of tolerance for the stereo noise), and a
// map server killed with SIGKILL restarts at the same map version with the same map, log-odds
// included.
#include "harness.hpp"
#include "surface_match.hpp"

#include "vsearch/bus/convert_map.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <nlohmann/json.hpp>

#include <vsearch/msg/world_mapPubSubTypes.h>

#include <algorithm>
#include <unordered_set>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;
constexpr int kDomain = 42;
constexpr double kHeadHeight = 1.4;

std::uint64_t map_version(ServiceHarness& h) {
  auto r = h.requester.call("map_server", "stats", "", 10s);
  EXPECT_TRUE(r && r->error_code == 0);
  return r ? nlohmann::json::parse(r->body_json).at("version").get<std::uint64_t>() : 0;
}

// Asks the map server to save its map (.ot: exact log-odds) and reads it back.
world::OccupancyMap save_and_load(ServiceHarness& h, const std::filesystem::path& path) {
  auto r = h.requester.call("map_server", "save", nlohmann::json{{"path", path.string()}}.dump(), 10s);
  EXPECT_TRUE(r && r->error_code == 0) << (r ? r->message : "no reply");
  return world::OccupancyMap::load(path.string());
}

TEST(PerceptionLoop, LookAroundMapsTheSeenSurfacesAndSurvivesKill) {
  TempDir tmp("perception");
  const std::string scene_path = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json";
  ServiceHarness h(kDomain, tmp.path / "logs");
  h.start("map_server", {"--state-dir", (tmp.path / "state").string(), "--export-dir", tmp.path.string()});
  h.start("sim_plant", {"--scene", scene_path});  // the HRP-2 description: visual plane at kHeadHeight
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "sim_plant", bus::kSensorCloud.name);

  const std::vector<ViewPose> views = look_around(h, 8, {-30, 0});
  ASSERT_EQ(views.size(), 16u);
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("map_server", "processed") >= 16; }, 30s))
      << h.supervisor.read_log("map_server");
  const std::uint64_t version = map_version(h);
  EXPECT_EQ(version, 16u);
  const world::OccupancyMap map = save_and_load(h, tmp.path / "map.ot");

  // Ground truth: the surfaces each view saw, rendered without noise.
  const SurfaceMatch sm = surface_match(map, scene_path, views, kHeadHeight);
  ASSERT_GT(sm.truth, 1000u);
  ASSERT_GT(sm.occupied, 1000u);
  const double precision = sm.precision, recall = sm.recall;
  std::cout << "precision " << precision << " recall " << recall << " (" << sm.occupied << " occupied, "
            << sm.truth << " ground-truth surface voxels)" << std::endl;
  EXPECT_GE(precision, 0.95);
  EXPECT_GE(recall, 0.95);

  // The 2D projection of obstacles (floor to head) of this version: walls and furniture are
  // occupied, seen floor space free, and the robot's own cell (never in view: the head looks
  // over it) not an obstacle.
  {
    std::mutex m;
    std::optional<msg::Grid2D> grid;
    auto grid_in = h.participant.reader<msg::Grid2DPubSubType>(bus::kMapGrid2D, [&](const msg::Grid2D& g) {
      std::lock_guard<std::mutex> lock(m);
      grid = g;
    });
    ASSERT_TRUE(process::Supervisor::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(m);
          return grid && grid->header().map_version() == version;
        },
        10s));
    std::lock_guard<std::mutex> lock(m);
    EXPECT_EQ(grid->kind(), msg::GRID_OBSTACLES);
    ASSERT_EQ(grid->cells().size(), static_cast<std::size_t>(grid->width()) * grid->height());
    const int cx = static_cast<int>((views[0].x - grid->origin_x()) / grid->resolution());
    const int cy = static_cast<int>((views[0].y - grid->origin_y()) / grid->resolution());
    ASSERT_TRUE(cx >= 0 && cy >= 0 && cx < static_cast<int>(grid->width()) && cy < static_cast<int>(grid->height()));
    EXPECT_NE(grid->cells()[cy * grid->width() + cx], 1) << "the robot's cell is an obstacle";
    EXPECT_GT(std::count(grid->cells().begin(), grid->cells().end(), 1), 200);
    EXPECT_GT(std::count(grid->cells().begin(), grid->cells().end(), 0), 200);
  }

  // A late joiner rebuilds the current map from the latest snapshot and the deltas after it.
  {
    std::mutex m;
    std::optional<msg::MapSnapshot> snapshot;
    std::map<std::uint64_t, world::MapDelta> deltas;
    bus::Participant late(bus::BusOptions::from(kDomain, "late_joiner"));
    auto snap_in = late.reader<msg::MapSnapshotPubSubType>(bus::kMapSnapshot, [&](const msg::MapSnapshot& s) {
      std::lock_guard<std::mutex> lock(m);
      snapshot = s;
    });
    auto delta_in = late.reader<msg::MapDeltaPubSubType>(bus::kMapDelta, [&](const msg::MapDelta& d) {
      std::lock_guard<std::mutex> lock(m);
      deltas[d.header().map_version()] = bus::from_msg(d);
    });
    ASSERT_TRUE(process::Supervisor::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(m);
          return snapshot && deltas.count(version);
        },
        10s));
    std::lock_guard<std::mutex> lock(m);
    world::OccupancyMap replica = bus::from_snapshot(*snapshot);
    EXPECT_LE(replica.version(), version);
    for (auto& [v, d] : deltas)
      if (v > replica.version()) replica.apply_delta(d);
    EXPECT_EQ(replica.version(), version);
    const world::DenseView a = world::DenseView::of_known(map), b = world::DenseView::of_known(replica);
    EXPECT_EQ(a.dims(), b.dims());
    EXPECT_TRUE(a.cells() == b.cells()) << "late joiner's map differs";
  }

  // SIGKILL the map server; the restarted one restores the same version and map.
  const auto killed = h.supervisor.kill("map_server");
  EXPECT_EQ(killed.kind, process::ExitKind::kSignaled);
  h.supervisor.restart("map_server");
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("map_server", "restored") == 1; }, 60s))
      << h.supervisor.read_log("map_server");
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "sim_plant", bus::kSensorCloud.name);
  EXPECT_EQ(map_version(h), version);
  const world::OccupancyMap restored = save_and_load(h, tmp.path / "restored.ot");
  EXPECT_TRUE(restored.same_voxels(map)) << "restored map differs (voxels or log-odds)";

  // It keeps integrating from there: the next view is version + 1.
  EXPECT_EQ(look_around(h, 1, {0}).size(), 1u);
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return map_version(h) == version + 1; }, 20s));
}

}  // namespace
}  // namespace vsearch::testing
