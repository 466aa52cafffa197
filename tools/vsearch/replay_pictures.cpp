// vsearch replay FILE --pictures DIR: a recorded mission's pictures drawn again from its recording
// alone, no service started, nothing published: the top view from the last map/grid2d obstacle
// grid with the path of robot/state and the views of mission/progress, the progress plot, and for
// a search the target probability pictures (map/target_probability, map/target_belief) with the
// target's true position (sim_plant's --target in the recording's "vsearch.mission" metadata).
// The visibility map's pictures need its service: they are not drawn here.
#include "record.hpp"
#include "target_pictures.hpp"

#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/topics.hpp"
#include "vsearch/core/base64.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/report/heat_map.hpp"
#include "vsearch/report/pictures.hpp"

#include <vsearch/msg/missionPubSubTypes.h>
#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <numeric>
#include <optional>

namespace vsearch::launcher {

namespace fs = std::filesystem;

namespace {

// What the recording's metadata says of the mission: the target's truth and the camera's opening.
struct RecordedMission {
  bool search = false;
  std::optional<Eigen::Vector2d> truth;
  double hfov = 33.0 * M_PI / 180;
  std::size_t truth_reachable = 0;
};

RecordedMission recorded_mission(const record::McapFile& file) {
  RecordedMission r;
  nlohmann::json mission;
  for (const auto& m : file.metadata)
    if (m.name == "vsearch.mission" && m.entries.count("json"))
      mission = nlohmann::json::parse(m.entries.at("json"));
  if (!mission.is_object()) {
    core::log_warn(
        "the recording has no vsearch.mission metadata: no target position, the default camera opening");
    return r;
  }
  r.search = mission.value("search", false);
  r.truth_reachable = mission.value("truth_reachable_cells", std::size_t{0});
  for (const auto& s : mission.value("services", nlohmann::json::array())) {
    const std::string exe = s.value("executable", std::string()).empty()
                                ? s.value("name", std::string())
                                : s.value("executable", std::string());
    if (exe != "sim_plant") continue;
    const auto args = s.value("args", std::vector<std::string>());
    for (std::size_t i = 0; i + 1 < args.size(); ++i) {
      if (args[i] == "--target") {
        const std::vector<double> t = core::parse_doubles(args[i + 1], "sim_plant's --target");
        if (t.size() >= 2) r.truth = Eigen::Vector2d(t[0], t[1]);
      } else if (args[i] == "--robot") {
        try {
          // The recording's own copy first (mission_files.hpp): the file may not be on this machine.
          const auto& files = mission.value("files", nlohmann::json::object());
          if (files.contains(args[i + 1]) && files[args[i + 1]].contains("base64"))
            r.hfov = core::RobotDescription::from_json(
                         nlohmann::json::parse(core::base64_decode(files[args[i + 1]]["base64"].get<std::string>())))
                         .hfov;
          else
            r.hfov = core::RobotDescription::load(args[i + 1]).hfov;
        } catch (const std::exception& e) {
          core::log_warn("the mission's robot description: ", e.what(),
                         " (the frustums take the default opening)");
        }
      }
    }
  }
  return r;
}

}  // namespace

int replay_pictures(const record::McapFile& file, const core::Cli& cli) {
  const fs::path dir = fs::absolute(cli.get("pictures"));
  fs::create_directories(dir);
  const RecordedMission mission = recorded_mission(file);

  std::map<std::uint16_t, std::string> topic_of;
  for (const auto& c : file.channels) topic_of[c.id] = c.topic;
  std::vector<std::size_t> order(file.messages.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return file.messages[a].log_time < file.messages[b].log_time;
  });

  // The messages as the launcher would have seen them, in the order they were logged.
  std::optional<msg::Grid2D> grid;
  std::vector<Eigen::Vector2d> path;
  std::vector<report::ViewRecord> records;
  std::optional<msg::MissionProgress> final_progress;
  std::optional<msg::TargetBelief> last_belief;
  std::optional<msg::VisibilityHeat> heat;  // the visibility map's last, for visibility.png
  TargetProbabilityKeeper keeper;
  // Where each view id was taken: the first detection's view id names its view (the progress
  // does not carry view ids, and its order against the beliefs' is not the recording's order).
  std::map<std::uint64_t, msg::SensorConfiguration> reached;
  std::size_t bad = 0;
  for (const std::size_t i : order) {
    const auto& m = file.messages[i];
    const std::string& topic = topic_of[m.channel_id];
    try {
      if (topic == bus::kMapGrid2D.name) {
        auto g = record::decode<msg::Grid2DPubSubType>(m.data);
        if (g.kind() == msg::GRID_OBSTACLES) grid = std::move(g);
      } else if (topic == bus::kRobotState.name) {
        const auto s = record::decode<msg::RobotStatePubSubType>(m.data);
        const Eigen::Vector2d p(s.body().x(), s.body().y());
        if (path.empty() || (path.back() - p).norm() > 1e-3) path.push_back(p);
      } else if (topic == bus::kMissionProgress.name) {
        const auto p = record::decode<msg::MissionProgressPubSubType>(m.data);
        const auto& c = p.config();
        if (p.state() == "running")
          records.push_back({static_cast<int>(p.view()), c.x(), c.y(), c.pan(), c.tilt(), p.unknown_percent(),
                             p.observable_unknown_percent(), p.distance_m(),
                             mission.truth_reachable > 0 ? 100.0 * static_cast<double>(p.reachable_cells()) /
                                                               static_cast<double>(mission.truth_reachable)
                                                         : -1.0});
        else
          final_progress = p;
      } else if (topic == bus::kTargetProbability.name) {
        keeper.on_probability(record::decode<msg::TargetProbabilityPubSubType>(m.data));
      } else if (topic == bus::kTargetBelief.name) {
        const auto b = record::decode<msg::TargetBeliefPubSubType>(m.data);
        keeper.on_belief(b);
        last_belief = b;
      } else if (topic == bus::kVisibilityHeat.name) {
        heat = record::decode<msg::VisibilityHeatPubSubType>(m.data);
      } else if (topic == bus::kViewReached.name) {
        const auto v = record::decode<msg::ViewReachedPubSubType>(m.data);
        if (v.reached()) reached[v.view_id()] = v.config();
      }
    } catch (const std::exception& e) {
      if (bad++ == 0) core::log_warn("replay --pictures: a sample of ", topic, " left out: ", e.what());
    }
  }
  if (bad > 1) core::log_warn("replay --pictures: ", bad, " samples left out in all");

  report::TopViewStyle style;
  style.hfov = mission.hfov;
  const bool found = final_progress && final_progress->state() == "done" &&
                     final_progress->reason().rfind("found", 0) == 0 && last_belief &&
                     last_belief->has_position();
  if (mission.search) {
    style.target = mission.truth;
    if (found) style.found = Eigen::Vector2d(last_belief->best_x(), last_belief->best_y());
  }
  const world::Grid2D top = grid ? bus::from_msg(*grid) : world::Grid2D{};
  std::vector<std::string> written;
  const auto note = [&](const fs::path& p) { written.push_back(p.string()); };
  report::write_top_view((dir / "top_view.png").string(), top, records, path, style);
  note(dir / "top_view.png");
  report::write_progress_plot((dir / "progress.png").string(), records);
  note(dir / "progress.png");
  // The visibility map's last heat (vismap/heat: its largest value per reachable cell), on a linear
  // scale: the clusters picture of the visibility map service, from the recording.
  if (heat && heat->value().size() == static_cast<std::size_t>(heat->nx()) * heat->ny()) {
    report::HeatGrid g;
    g.origin_x = heat->origin_x();
    g.origin_y = heat->origin_y();
    g.resolution = heat->resolution();
    g.nx = static_cast<int>(heat->nx());
    g.ny = static_cast<int>(heat->ny());
    g.values = heat->value();
    report::HeatMapStyle hs;
    hs.title = "visibility map at map version " + std::to_string(heat->header().map_version()) +
               ": the largest visibility per reachable cell";
    hs.value_label = "boundary voxels seen\n(max over pan, tilt)";
    hs.log_scale = false;
    hs.zoom_m = 0;
    hs.target = style.target;
    hs.found = style.found;
    report::write_heat_map((dir / "visibility.png").string(), top, g, hs);
    note(dir / "visibility.png");
  }
  if (mission.search || keeper.latest()) {
    TargetPictureInputs in;
    in.top = top;
    in.truth = mission.truth;
    in.found = style.found;
    in.hfov = mission.hfov;
    // The detecting view: the view whose configuration is where its view id was reached.
    if (const auto b = keeper.first_detection_belief(); b && reached.count(b->view_id())) {
      const auto& c = reached.at(b->view_id());
      for (const auto& r : records)
        if (std::hypot(r.x - c.x(), r.y - c.y()) < 1e-3 &&
            std::abs(std::remainder(r.pan - c.pan(), 2 * M_PI)) < 1e-3)
          in.detecting_view = r;
    }
    const nlohmann::json files = write_target_pictures(dir, keeper, in);
    for (const auto& [key, f] : files.items())
      if (f.is_string()) note(dir / fs::path(f.get<std::string>()).filename());
  }
  std::cout << "pictures of " << cli.positional()[0] << " (" << records.size() << " views, " << path.size()
            << " path points, " << (grid ? "a map" : "no map")
            << (mission.search ? std::string(", a search, ") + (found ? "found" : "not found")
                               : std::string())
            << "):\n";
  for (const auto& w : written) std::cout << "  " << w << "\n";
  return 0;
}

}  // namespace vsearch::launcher
