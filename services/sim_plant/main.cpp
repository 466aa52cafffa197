// sim_plant: the simulated HRP-2 and its stereo head (see sim_plant_node.hpp).
#include "sim_plant_node.hpp"

#include "vsearch/core/cli.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <iostream>

int main(int argc, char** argv) {
  using namespace vsearch;
  core::set_log_name("sim_plant");
  core::Cli cli("sim_plant", "Simulated robot and stereo head: renders depth clouds of a scene over DDS.");
  cli.option("scene", VSEARCH_DEPLOY_DIR "/scenes/lab.json", "scene file (JSON) or OctoMap .bt used as truth")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID or 0)")
      .option("head-height", "1.4", "height of the visual plane, metres")
      .option("width", "320", "depth image width").option("height", "240", "depth image height")
      .option("fov", "33", "horizontal field of view, degrees")
      .option("max-range", "6", "sensor range, metres")
      .option("noise-k", "0.001", "depth noise sigma = k d^2")
      .option("seed", "1", "noise seed");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    sim_plant::SimPlantConfig cfg;
    cfg.scene_path = cli.get("scene");
    cfg.domain = cli.get_int("domain");
    cfg.head_height = cli.get_double("head-height");
    cfg.camera.width = cli.get_int("width");
    cfg.camera.height = cli.get_int("height");
    cfg.camera.h_fov_deg = cli.get_double("fov");
    cfg.camera.max_range = cli.get_double("max-range");
    cfg.camera.noise_k = cli.get_double("noise-k");
    cfg.camera.seed = static_cast<std::uint64_t>(cli.get_int("seed"));
    core::install_stop_handler();
    sim_plant::SimPlantNode node(cfg);
    node.run();
  } catch (const std::exception& e) {
    core::log_error(e.what());
    return 1;
  }
  return 0;
}
