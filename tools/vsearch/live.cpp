// vsearch live: the live view of a running system for Foxglove (common/live): a Foxglove
// WebSocket server (foxglove.websocket.v1) on --port serving every topic of --domain as CDR with
// its IDL, and derived channels Foxglove's panels draw without configuration. Runs alone (e.g.
// beside a compose deployment) or started by `vsearch explore/search --live PORT`.
#include "live.hpp"

#include "record.hpp"

#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/cli.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/live/live_view.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <iostream>
#include <thread>

namespace vsearch::launcher {

using namespace std::chrono_literals;

int live_main(int argc, char** argv) {
  core::Cli cli("vsearch live",
                "vsearch live: serves a running vsearch system to Foxglove (Open connection -> Foxglove\n"
                "WebSocket -> ws://HOST:PORT). Channels: every topic on the domain (cdr, omgidl schemas, as in\n"
                "mission.mcap) and derived ones in Foxglove's schemas: /vsearch/robot and /vsearch/camera\n"
                "(PoseInFrame), /vsearch/path (PosesInFrame), /vsearch/scene (SceneUpdate: the body, the views'\n"
                "frusta, the next view, the object where it was found), /vsearch/map (Grid) and /vsearch/map_image,\n"
                "/vsearch/visibility and /vsearch/target_probability (Grid, max over height) with their _image\n"
                "(RawImage), /vsearch/progress (numbers to plot). Stops on SIGINT / SIGTERM or after --duration.");
  cli.option("port", "8765", "TCP port to listen on (all interfaces; 0: a free one, printed)")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID, else 0)")
      .option("robot", std::string(VSEARCH_DEPLOY_DIR) + "/robots/hrp2.json", "robot description (body and camera drawn)")
      .option("name", "live", "the name it reports its status under")
      .option("duration", "0", "seconds to serve (0: until SIGINT / SIGTERM)")
      .option("stats", "", "write what was served (JSON: clients, messages per channel, rejected) to this file at the end");
  if (!parse_subcommand(cli, argc, argv)) return 0;
  core::install_stop_handler();
  const int port = cli.get_int("port");
  if (port < 0 || port > 65535) throw core::CliError("--port must be in 0..65535");
  const double duration = cli.get_double("duration");
  if (duration < 0) throw core::CliError("--duration must be >= 0");
  const core::RobotDescription robot = core::RobotDescription::load(cli.get("robot"));
  const std::string name = cli.get("name");

  live::FoxgloveServer server(static_cast<std::uint16_t>(port), "vsearch");
  live::LiveView view(bus::BusOptions::from(cli.get_int("domain"), name), server, robot);
  bus::Participant participant(bus::BusOptions::from(cli.get_int("domain"), name + "-status"));
  bus::StatusReporter status(participant, name, server.counters());
  core::log_info("live view of DDS domain ", participant.options().domain_id, " on ws://0.0.0.0:", server.port());
  std::cout << "live view on ws://0.0.0.0:" << server.port() << std::endl;
  status.publish("running");
  const auto t0 = std::chrono::steady_clock::now();
  while (!core::stop_requested()) {
    view.poll();
    status.tick("running");
    if (duration > 0 && std::chrono::steady_clock::now() - t0 >= std::chrono::duration<double>(duration)) break;
    std::this_thread::sleep_for(50ms);
  }
  status.publish("stopping");
  server.stop();
  const nlohmann::json stats = {{"port", server.port()},
                                {"counters", server.counters().snapshot()},
                                {"sent", view.sent()},
                                {"derived_rejected", view.counters().snapshot()}};
  if (cli.has("stats")) std::ofstream(cli.get("stats")) << stats.dump(2) << "\n";
  core::log_info("live view stopped: ", stats["counters"].dump());
  return 0;
}

}  // namespace vsearch::launcher
