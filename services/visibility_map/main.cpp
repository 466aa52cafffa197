// visibility_map: the visibility map and its candidate views (see visibility_map_node.hpp).
#include "visibility_map_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<visibility_map::VisibilityMapConfig, visibility_map::VisibilityMapNode>(
      argc, argv, "visibility_map",
      "The visibility map over the head's configurations: publishes its local maxima over the\n"
      "reachable area as candidate views, for each map version and each robot move.",
      [](core::Cli& cli) { cli.option("export-dir", "", "the request \"pictures\" writes only inside this directory (default: refused)"); },
      [](const core::Cli& cli, visibility_map::VisibilityMapConfig& cfg) { cfg.export_dir = cli.get("export-dir"); });
}
