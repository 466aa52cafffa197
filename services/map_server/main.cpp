// map_server: the versioned map of record (see map_server_node.hpp).
#include "map_server_node.hpp"

#include "vsearch/core/cli.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <iostream>

int main(int argc, char** argv) {
  using namespace vsearch;
  core::set_log_name("map_server");
  core::Cli cli("map_server", "The map of record: integrates depth clouds, publishes versions, deltas, snapshots.");
  cli.option("config", "", "JSON config file (keys as printed by --print-config)")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID or 0)")
      .option("state-dir", "", "directory to persist the map in and restore it from")
      .flag("print-config", "print the effective config and exit");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    auto cfg = cli.has("config") ? map_server::MapServerConfig::from_json(core::read_json_file(cli.get("config")))
                                 : map_server::MapServerConfig{};
    if (cli.has("state-dir")) cfg.state_dir = cli.get("state-dir");
    cfg.domain = cli.get_int("domain");
    cfg.validate();
    if (cli.has("print-config")) {
      std::cout << cfg.to_json().dump(2) << "\n";
      return 0;
    }
    core::install_stop_handler();
    map_server::MapServerNode node(cfg);
    node.run();
  } catch (const std::exception& e) {
    core::log_error(e.what());
    return 1;
  }
  return 0;
}
