// vsearch lookaround: starts sim_plant, map_server and visibility_map, turns the robot around on
// the spot (body yaw in steps, head tilts at each), one view each, then saves the map the map
// server built to DIR/map.bt, waits for the visibility map's candidate views of that final map
// version, has their pictures written to DIR/pictures/, and writes a summary to
// DIR/lookaround.json. Logs go to DIR/logs/.
#include "lookaround.hpp"

#include "services.hpp"

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/robot_client.hpp"
#include "vsearch/core/cli.hpp"
#include "vsearch/core/log.hpp"

#include <vsearch/msg/planningPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>

namespace vsearch::launcher {

using namespace std::chrono_literals;

int lookaround_main(int argc, char** argv) {
  core::Cli cli("vsearch lookaround",
                "Start sim_plant, map_server and visibility_map as processes, look around from the robot's\n"
                "start pose, and write the map the map server built and the visibility map's candidate views\n"
                "of it (DIR/map.bt, DIR/pictures/, DIR/lookaround.json, DIR/logs/).");
  cli.option("scene", VSEARCH_DEPLOY_DIR "/scenes/lab.json", "scene file (JSON) or OctoMap .bt used as truth")
      .option("out", "out/lookaround", "directory for everything the run writes")
      .option("domain", "-1", "DDS domain id (-1: a private one for this run)")
      .option("azimuths", "12", "body orientations, evenly spread over 360 degrees")
      .option("tilts", "-35,-10,15", "head tilts at each orientation, degrees")
      .option("timeout", "60", "seconds allowed for each step")
      .option(
          "depth", "rendered",
          "rendered (the simulator's depth camera) or stereo (the head's pair through the stereo service)");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  const auto t_start = std::chrono::steady_clock::now();
  const std::filesystem::path out = std::filesystem::absolute(cli.get("out"));
  std::filesystem::create_directories(out / "logs");
  const int domain = cli.get_int("domain") >= 0 ? cli.get_int("domain") : private_domain();
  const std::chrono::milliseconds timeout(static_cast<long>(cli.get_double("timeout") * 1000));
  const int azimuths = cli.get_int("azimuths");
  const std::vector<double> tilts = core::parse_doubles(cli.get("tilts"), "--tilts");
  if (azimuths < 1 || tilts.empty()) throw core::CliError("need at least one azimuth and one tilt");
  const std::string depth = cli.get("depth");
  if (depth != "rendered" && depth != "stereo")
    throw core::CliError("--depth must be rendered or stereo, not '" + depth + "'");
  const bool stereo = depth == "stereo";
  std::filesystem::remove_all(out / "state");

  // The services stop when sup goes, after the launcher's DDS entities (declared after it): a
  // participant that watches the others leave can trip Fast DDS 2.9's liveliness assertion
  // (PDP::check_remote_participant_liveliness) and abort the launcher after its report.
  process::Supervisor sup((out / "logs").string());
  bus::Participant participant(bus::BusOptions::from(domain, "vsearch"));
  bus::StatusMonitor monitor(participant);
  core::log_info("DDS domain ", domain, ", output in ", out.string());
  std::vector<ServiceLaunch> services = {
      {"sim_plant", {"--scene", cli.get("scene"), "--depth", depth}},
      {"map_server", {"--state-dir", (out / "state").string(), "--export-dir", out.string()}},
      {"visibility_map", {"--export-dir", out.string()}}};
  if (stereo) services.push_back({"stereo", {}});
  start_services(sup, monitor, domain, services, timeout);
  // The latest candidate set (vismap/candidates keeps the latest for late joiners too).
  std::mutex candidates_mutex;
  std::optional<msg::CandidateSet> candidates;
  auto candidates_in = participant.reader<msg::CandidateSetPubSubType>(bus::kCandidates, [&](const msg::CandidateSet& c) {
    std::lock_guard<std::mutex> lock(candidates_mutex);
    candidates = c;
  });

  bus::RobotClient robot(participant);
  // Volatile readers miss what was written before both ends matched: drive only when sim_plant
  // reads our commands and sim_plant's cloud writer and the map server's reader see each other.
  if (!robot.wait_ready(timeout) ||
      !monitor.wait_for_matched("sim_plant", bus::kRobotCommand.name, 1, timeout) ||
      !monitor.wait_for_matched("map_server", bus::kSensorCloud.name, 1, timeout) ||
      !monitor.wait_for_matched(stereo ? "stereo" : "sim_plant", bus::kSensorCloud.name, 1, timeout) ||
      (stereo && !monitor.wait_for_matched("sim_plant", bus::kSensorStereo.name, 1, timeout)))
    throw std::runtime_error("sim_plant and map_server did not match each other and us, or no robot/state");
  std::vector<double> tilts_rad;
  for (double t : tilts) tilts_rad.push_back(t * M_PI / 180.0);
  std::uint64_t views = 0;
  for (const auto& c : bus::look_around_commands(robot.state()->body(), azimuths, tilts_rad)) {
    const auto r = robot.execute(c, timeout);
    if (!r) throw std::runtime_error("no answer from sim_plant to command " + std::to_string(c.command_id()));
    if (!r->reached()) {
      core::log_warn("view refused: ", r->reason());
      continue;
    }
    ++views;
    // One view at a time, as the search loop will run: the next once this one is in the map.
    if (!process::Supervisor::wait_until([&] { return monitor.counter("map_server", "processed") >= views; }, timeout))
      throw std::runtime_error("map_server did not integrate view " + std::to_string(views));
    std::cout << "view " << views << ": yaw " << std::lround(c.body_path().back().yaw() * 180 / M_PI)
              << " deg, tilt " << std::lround(c.head_tilt() * 180 / M_PI) << " deg" << std::endl;
  }
  bus::Requester requester(participant, "vsearch");
  call_json(requester, "map_server", "save", timeout, nlohmann::json{{"path", (out / "map.bt").string()}}.dump());
  const nlohmann::json map_stats = call_json(requester, "map_server", "stats", timeout);
  const std::uint64_t version = map_stats.value("version", std::uint64_t{0});

  // The visibility map of the final map version: its candidates, their pictures, its stats.
  std::size_t n_candidates = 0;
  const bool have_candidates = process::Supervisor::wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(candidates_mutex);
        if (!candidates || candidates->header().map_version() != version) return false;
        n_candidates = candidates->candidates().size();
        return true;
      },
      timeout);
  if (!have_candidates) {
    const auto st = monitor.latest("visibility_map");
    throw std::runtime_error("visibility_map published no candidates for map version " + std::to_string(version) +
                             (st && !st->last_error().empty() ? ": " + st->last_error() : std::string()));
  }
  const nlohmann::json pictures = call_json(requester, "visibility_map", "pictures", timeout,
                                            nlohmann::json{{"dir", (out / "pictures").string()}}.dump());
  const nlohmann::json vis = call_json(requester, "visibility_map", "stats", timeout);

  nlohmann::json summary = {
      {"views", views},
      {"depth", depth},
      {"domain", domain},
      {"scene", cli.get("scene")},
      {"map", (out / "map.bt").string()},
      {"map_server", map_stats},
      {"candidates", n_candidates},
      {"configurations", vis.value("configurations", std::uint64_t{0})},
      {"boundary_voxels", vis.value("boundary_voxels", std::uint64_t{0})},
      {"pictures", pictures.value("files", nlohmann::json::array())},
      {"visibility_map", vis},
      {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count()}};
  std::ofstream(out / "lookaround.json") << summary.dump(2) << "\n";
  std::cout << "map version " << summary["map_server"].value("version", 0) << ": "
            << summary["map_server"].value("occupied", 0) << " occupied, " << summary["map_server"].value("free", 0)
            << " free voxels -> " << (out / "map.bt").string() << std::endl;
  std::cout << n_candidates << " candidate views of " << summary["configurations"] << " configurations ("
            << summary["boundary_voxels"] << " boundary voxels) -> " << (out / "pictures").string() << std::endl;
  return 0;
}

}  // namespace vsearch::launcher
