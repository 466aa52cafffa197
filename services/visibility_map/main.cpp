// visibility_map: the visibility map and its candidate views (see visibility_map_node.hpp).
#include "visibility_map_node.hpp"

#include "vsearch/core/cli.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <iostream>

int main(int argc, char** argv) {
  using namespace vsearch;
  core::set_log_name("visibility_map");
  core::Cli cli("visibility_map",
                "The visibility map over the head's configurations: publishes its local maxima over the\n"
                "reachable area as candidate views, for each map version and each robot move.");
  cli.option("config", "", "JSON config file (keys as printed by --print-config)")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID or 0)")
      .flag("print-config", "print the effective config and exit");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    auto cfg = cli.has("config")
                   ? visibility_map::VisibilityMapConfig::from_json(core::read_json_file(cli.get("config")))
                   : visibility_map::VisibilityMapConfig{};
    cfg.domain = cli.get_int("domain");
    cfg.validate();
    if (cli.has("print-config")) {
      std::cout << cfg.to_json().dump(2) << "\n";
      return 0;
    }
    core::install_stop_handler();
    visibility_map::VisibilityMapNode node(cfg);
    node.run();
  } catch (const std::exception& e) {
    core::log_error(e.what());
    return 1;
  }
  return 0;
}
