// sim_plant: the simulated HRP-2 and its stereo head (see sim_plant_node.hpp).
#include "sim_plant_node.hpp"

#include "vsearch/core/cli.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <iostream>

int main(int argc, char** argv) {
  using namespace vsearch;
  core::set_log_name("sim_plant");
  core::Cli cli("sim_plant",
                "Simulated robot and stereo head: plays robot commands back against a ground-truth scene\n"
                "(collisions stop the robot and are counted) and renders depth clouds and, for a search, camera\n"
                "images of a textured target (--target, --images), over DDS.");
  cli.option("scene", VSEARCH_DEPLOY_DIR "/scenes/lab.json", "scene file (JSON) or OctoMap .bt used as truth")
      .option("robot", VSEARCH_DEPLOY_DIR "/robots/hrp2.json",
              "robot description (JSON): camera, head, footprint, speeds")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID or 0)")
      .flag("realtime", "pace motions in real time (default: as fast as the computation allows)")
      .option("noise-k", "0.001", "depth noise sigma = k d^2")
      .option("seed", "1", "noise seed")
      .option("target", "", "the search's target x,y,z,yaw: its centre and yaw (with --target-size)")
      .option("target-size", "0.2,0.2,0.138", "the target box's size sx,sy,sz (metres)")
      .option("target-texture", "", "image file shown on the target's four vertical faces")
      .option("state-dir", "",
              "persist the robot here (sim_plant.json); a restarted sim_plant goes on from it")
      .option("bounds", "",
              "a region of a large map xmin,ymin,zmin,xmax,ymax,zmax (the launcher's --bounds): the scene's "
              "box, where its floor is found")
      .option("start", "",
              "the robot's start x,y,yaw (metres, radians; default: a JSON scene's robot_start, or for a .bt "
              "where the whole body fits on the largest connected floor)")
      .flag("images", "publish the left camera image with each view (sensor/image), for the recognizer")
      .option("depth", "rendered",
              "rendered (each view's depth cloud on sensor/cloud) or stereo (its rectified pair on "
              "sensor/stereo, for the stereo service)");
  core::add_secure_option(cli);
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    sim_plant::SimPlantConfig cfg;
    cfg.scene_path = cli.get("scene");
    cfg.robot = core::RobotDescription::load(cli.get("robot"));
    cfg.domain = cli.get_int("domain");
    core::apply_secure_option(cli);
    cfg.realtime = cli.has("realtime");
    cfg.camera.noise_k = cli.get_double("noise-k");
    cfg.camera.seed = static_cast<std::uint64_t>(cli.get_int("seed"));
    cfg.images = cli.has("images");
    if (cli.get("depth") != "rendered" && cli.get("depth") != "stereo")
      throw core::CliError("--depth must be rendered or stereo, not '" + cli.get("depth") + "'");
    cfg.stereo = cli.get("depth") == "stereo";
    cfg.state_dir = cli.get("state-dir");
    if (cli.has("bounds")) {
      const std::vector<double> b = core::parse_doubles(cli.get("bounds"), "--bounds");
      if (b.size() != 6) throw core::CliError("--bounds needs 6 numbers: xmin,ymin,zmin,xmax,ymax,zmax");
      cfg.bounds = std::make_pair(Eigen::Vector3d(b[0], b[1], b[2]), Eigen::Vector3d(b[3], b[4], b[5]));
    }
    if (cli.has("start")) {
      const std::vector<double> st = core::parse_doubles(cli.get("start"), "--start");
      if (st.size() != 3) throw core::CliError("--start needs 3 numbers: x,y,yaw");
      cfg.start = sim::RobotStart{st[0], st[1], st[2]};
    }
    if (cli.has("target")) {
      const std::vector<double> t = core::parse_doubles(cli.get("target"), "--target");
      const std::vector<double> sz = core::parse_doubles(cli.get("target-size"), "--target-size");
      if (t.size() != 4) throw core::CliError("--target needs 4 numbers: x,y,z,yaw");
      if (sz.size() != 3 || !(sz[0] > 0 && sz[1] > 0 && sz[2] > 0))
        throw core::CliError("--target-size needs 3 positive numbers: sx,sy,sz");
      sim::TargetPlacement p;
      p.center = {t[0], t[1], t[2]};
      p.half_size = {sz[0] / 2, sz[1] / 2, sz[2] / 2};
      p.yaw = t[3];
      p.support = "given";
      cfg.target = p;
      cfg.target_texture = cli.get("target-texture");
    }
    core::install_stop_handler();
    sim_plant::SimPlantNode node(cfg);
    node.run();
  } catch (const std::exception& e) {
    core::log_error(e.what());
    return 1;
  }
  return 0;
}
