// vsearch: the launcher. Starts every service as its own process on a private DDS domain,
// drives a run, and writes everything it produces under --out.
//
//   vsearch lookaround [--scene FILE] [--out DIR] [--domain N] ...
//   vsearch explore [--scene FILE] [--views N] [--out DIR] ...
//   vsearch search [--scene FILE] [--object MODEL] [--seed N] [--views N] [--out DIR] ...
//   vsearch record [--out FILE] [--domain N] ...
//   vsearch replay FILE [--speed F] [--sensor-only | --recompute | --pictures DIR] ...
//   vsearch live [--port P] [--domain N] ...
#include "live.hpp"
#include "mission.hpp"
#include "record.hpp"
#include "lookaround.hpp"

#include "vsearch/core/cli.hpp"
#include "vsearch/core/log.hpp"

#include <cstring>
#include <iostream>

namespace {
const char* kUsage =
    "usage: vsearch <subcommand> [options]\n"
    "\n"
    "Active visual search with the visibility map, as services over DDS.\n"
    "\n"
    "subcommands:\n"
    "  lookaround   start sim_plant, map_server and visibility_map, turn the robot's head\n"
    "               around from its start pose, build the map and write it (map.bt), the\n"
    "               visibility map's candidate views (pictures/) and a summary\n"
    "  explore      the exploration mission: every service as a process, the planner chooses each\n"
    "               next view, the HRP-2 gateway walks there, until the room is explored or the\n"
    "               view budget is spent; writes the report (metrics.json, final_map.bt, pictures/)\n"
    "  search       the search mission: the same loop looking for an object (a textured box the seed\n"
    "               places), with the recognizer and the target probability, until it is found with\n"
    "               confidence or the view budget is spent; writes the report (found, views_to_detection,\n"
    "               found_position, true_position in metrics.json); missions record their DDS\n"
    "               traffic to DIR/mission.mcap\n"
    "  record       record a running system's topics to an MCAP file (omgidl schemas, CDR payloads)\n"
    "  replay       check an MCAP recording and publish it again with its timing (a speed factor, only\n"
    "               the sensor side, or --recompute: fresh services decide again, compared with the record;\n"
    "               --pictures DIR: the mission's pictures again, from the recording alone)\n"
    "  live         serve a running system to Foxglove (its WebSocket protocol): every topic, and the\n"
    "               robot, path, views, maps, heat maps and progress in Foxglove's own schemas\n"
    "\n"
    "Run 'vsearch <subcommand> --help' for its options.\n";
}

int main(int argc, char** argv) {
  using namespace vsearch;
  core::set_log_name("vsearch");
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string sub = argv[1];
  try {
    if (sub == "lookaround") return launcher::lookaround_main(argc, argv);
    if (sub == "explore") return launcher::explore_main(argc, argv);
    if (sub == "search") return launcher::search_main(argc, argv);
    if (sub == "record") return launcher::record_main(argc, argv);
    if (sub == "replay") return launcher::replay_main(argc, argv);
    if (sub == "live") return launcher::live_main(argc, argv);
  } catch (const std::exception& e) {
    core::log_error(e.what());
    return 1;
  }
  std::cerr << "vsearch: unknown subcommand '" << sub << "'\n\n" << kUsage;
  return 2;
}
