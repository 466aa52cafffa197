// map_server: the versioned map of record (see map_server_node.hpp).
#include "map_server_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<map_server::MapServerConfig, map_server::MapServerNode>(
      argc, argv, "map_server", "The map of record: integrates depth clouds, publishes versions, deltas, snapshots.",
      [](core::Cli& cli) { cli.option("state-dir", "", "directory to persist the map in and restore it from"); },
      [](const core::Cli& cli, map_server::MapServerConfig& cfg) {
        if (cli.has("state-dir")) cfg.state_dir = cli.get("state-dir");
      });
}
