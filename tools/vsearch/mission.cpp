// vsearch explore: the exploration mission (paper §IV-A, the loop of Fig. 3) across all services
// as processes: sim_plant, map_server, visibility_map, rating_worker x N, planner, hrp2_gateway.
// vsearch search: the same loop looking for an object (paper §III-B, §III-H): the target, a box
// showing the object's texture, stands where the seed places it (sim::place_target), sim_plant
// renders camera images, the recognizer looks for the object model in them, the map server keeps
// the target probability, the planner's search strategy rates DP; the mission ends when the
// object is found with the planner's confidence, or the budget is spent. metrics.json adds found,
// views_to_detection, found_position, true_position (and more, see the README).
// Before the mission it computes, from the ground truth, the voxels observable from the robot's
// reachable area (sim::observable_voxels) and gives them to the map server with the scene's
// bounding box, so every map version reports both unknown percentages. The planner drives the
// views (request "start"); the launcher prints one progress line per view and, at the end, writes
// the report in DIR:
//   metrics.json         views, unknown_percent per view, distance_m, collisions, wall_s, sim_s, ...
//   final_map.bt         the final map (OctoMap binary, opens in octovis)
//   pictures/            top_view.png (map, path, frustums), progress.png (unknown %, distance
//                        against views), the visibility map's clusters.png and candidates.png;
//                        a search's target_probability.png and _first_detection.png
//   progress.csv         one line per view
//   logs/<service>.log   each service's log
#include "mission.hpp"

#include "mission_files.hpp"
#include "services.hpp"
#include "supervision.hpp"
#include "target_pictures.hpp"

#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/core/cli.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/recognition/object_model.hpp"
#include "vsearch/report/pictures.hpp"
#include "vsearch/sim/observable.hpp"
#include "vsearch/sim/start.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/sim/target.hpp"

#include <vsearch/msg/missionPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

namespace vsearch::launcher {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The observable mask of a scene: computed once and kept beside the run (or given).
std::string observable_mask(const sim::Scene& scene, const core::RobotDescription& robot, const fs::path& path,
                            double resolution, double limit_s, nlohmann::json& info) {
  const auto t0 = std::chrono::steady_clock::now();
  sim::ObservableParams params;
  params.resolution = resolution;
  params.max_seconds = limit_s;
  params.progress = [](std::size_t done, std::size_t total, double s) {
    core::log_info("observable voxels: ", done, " of ", total, " positions in ", static_cast<long>(s), " s");
  };
  core::log_info("computing the voxels observable from the reachable area (", std::thread::hardware_concurrency(),
                 " threads, at most ", limit_s, " s; --no-observable skips it)");
  const sim::Observable obs = sim::observable_voxels(scene, robot, params);
  obs.voxels->writeBinary(path.string());
  info = {{"voxels", obs.voxel_count}, {"positions", obs.positions}, {"reachable_cells", obs.reachable_cells},
          {"seconds", seconds_since(t0)}, {"file", path.string()}};
  core::log_info("observable from the reachable area: ", obs.voxel_count, " voxels from ", obs.positions,
                 " positions in ", seconds_since(t0), " s -> ", path.string());
  return path.string();
}

// The region of a large map (--bounds: xmin,ymin,xmax,ymax or xmin,ymin,zmin,xmax,ymax,zmax).
void restrict_scene(sim::Scene& scene, const std::string& text) {
  const std::vector<double> b = core::parse_doubles(text, "--bounds");
  Eigen::Vector3d lo, hi;
  if (b.size() == 4) {
    lo = {b[0], b[1], -1e9};
    hi = {b[2], b[3], 1e9};
  } else if (b.size() == 6) {
    lo = {b[0], b[1], b[2]};
    hi = {b[3], b[4], b[5]};
  } else {
    throw core::CliError("--bounds needs xmin,ymin,xmax,ymax or xmin,ymin,zmin,xmax,ymax,zmax");
  }
  try {
    scene.restrict_to(lo, hi);
  } catch (const std::invalid_argument& e) {
    throw core::CliError(std::string("--bounds: ") + e.what());
  }
}

// The robot's start: --start, else the scene's (sim::choose_start); refused when the body
// would touch anything there. Returns "x,y,yaw" for sim_plant.
std::string settle_start(sim::Scene& scene, const core::RobotDescription& robot, const core::Cli& cli, nlohmann::json& info) {
  if (cli.has("start")) {
    const std::vector<double> st = core::parse_doubles(cli.get("start"), "--start");
    if (st.size() != 3) throw core::CliError("--start needs 3 numbers: x,y,yaw (metres, radians)");
    scene.set_robot_start({st[0], st[1], st[2]});
    info = {{"chosen", false}};
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const sim::StartChoice c = sim::choose_start(scene, robot);
    scene.set_robot_start(c.start);
    info = {{"chosen", scene.octree() != nullptr}, {"floor_cells", c.floor_cells}, {"clearance_m", c.clearance},
            {"seconds", seconds_since(t0)}};
  }
  const sim::RobotStart& s = scene.robot_start();
  const double floor = scene.floor_at(s.x, s.y);
  info["x"] = s.x;
  info["y"] = s.y;
  info["yaw"] = s.yaw;
  info["floor_z"] = floor;
  if (s.x < scene.bounds_min().x() || s.x > scene.bounds_max().x() || s.y < scene.bounds_min().y() ||
      s.y > scene.bounds_max().y())
    throw core::CliError("the start (" + std::to_string(s.x) + ", " + std::to_string(s.y) + ") is outside the scene's box");
  if (const auto c = sim::body_contact(scene, robot, s.x, s.y, s.yaw))
    throw core::CliError("the start (" + std::to_string(s.x) + ", " + std::to_string(s.y) + ", yaw " + std::to_string(s.yaw) +
                         ") puts the robot's body in contact with " + (c->solid.empty() ? std::string("the map") : "'" + c->solid + "'") +
                         " at (" + std::to_string(c->point.x()) + ", " + std::to_string(c->point.y()) + ", " +
                         std::to_string(c->point.z()) + "); give another --start");
  // The gateway walks only where the body has been or the map has seen free; where it starts, the
  // body must be able to turn on the spot (it cannot see behind itself to know).
  for (int k = 0; k < 72; ++k)
    if (const auto c = sim::body_contact(scene, robot, s.x, s.y, s.yaw + k * M_PI / 36))
      throw core::CliError("at the start (" + std::to_string(s.x) + ", " + std::to_string(s.y) +
                           ") the robot cannot turn on the spot: at yaw " + std::to_string(s.yaw + k * M_PI / 36) +
                           " its body touches " + (c->solid.empty() ? std::string("the map") : "'" + c->solid + "'") +
                           " at (" + std::to_string(c->point.x()) + ", " + std::to_string(c->point.y()) +
                           "); give another --start");
  core::log_info("start (", s.x, ", ", s.y, ", yaw ", s.yaw, ") on the floor at z = ", floor,
                 info.value("chosen", false) ? " (chosen: where the whole body fits on the largest connected floor)" : "");
  char text[128];
  std::snprintf(text, sizeof text, "%.9g,%.9g,%.9g", s.x, s.y, s.yaw);
  return text;
}

// The search's object: the model the recognizer loads (given, or built from the image the
// target shows) and the target's placement from the seed.
struct SearchSetup {
  std::string model_path, texture;
  recognition::ObjectModel model;
  sim::TargetPlacement target;
  double rmin = 0, rmax = 0, r0 = 0;
  double elevation_full = M_PI / 2, elevation_zero = M_PI / 2;  // radians (--elevation)
};

int mission_main(int argc, char** argv, bool search) {
  core::Cli cli(search ? "vsearch search" : "vsearch explore",
                search ? "Search a scene for an object with every service as its own process: the target (a box showing\n"
                         "the object's texture) stands where --seed places it; each view's camera image goes to the\n"
                         "recognizer, the map server updates the target probability, the planner rates DP and NI and\n"
                         "switches between wide and deep search, until the object is found with confidence or the\n"
                         "view budget is spent. Writes the report in DIR: metrics.json (found, views_to_detection,\n"
                         "found_position, true_position, ...), final_map.bt, pictures/, progress.csv, logs/."
                       : "Explore a scene with every service as its own process: the planner chooses each next view\n"
                         "with the visibility map and the rating workers, the HRP-2 gateway walks the simulated robot\n"
                         "there, until the view budget is spent or nothing reachable is left to see. Writes the report\n"
                         "in DIR: metrics.json, final_map.bt, pictures/, progress.csv, logs/.");
  cli.option("scene", VSEARCH_DEPLOY_DIR "/scenes/lab.json", "scene file (JSON) or OctoMap .bt used as truth")
      .option("views", search ? "50" : "100", "view budget (the initial view included)")
      .option("out", search ? "out/search" : "out/explore", "directory for the report")
      .option("robot", VSEARCH_DEPLOY_DIR "/robots/hrp2.json", "robot description (JSON)")
      .option("workers", "2", "rating workers")
      .option("lambda-mc", "", "motion cost weight (default: the planner's, 0.1 as the paper's exploration)")
      .option("lambda-ni", "", "new information weight (default: the planner's, 1000)")
      .option("planner-config", "", "planner config file (JSON; --lambda-* override its weights)")
      .flag("walk-unseen",
            "walk floor not seen free (the gateway neither checks the body's way nor glances at it, the "
            "planner looks first with views): the behaviour before the way was checked, for comparison")
      .option("depth", "rendered",
              "where the map's depth comes from: rendered (the simulator's depth camera) or stereo (the "
              "head's rectified pair, the stereo service: StereoSGBM)")
      .option("stereo-config", "",
              "the stereo service's config file (JSON, keys as `stereo --print-config` prints; with --depth "
              "stereo)")
      .option("observable", "", "a .bt of the voxels observable from the reachable area (default: computed)")
      .option("observable-limit", "600",
              "seconds the observable voxels may take before the run stops with a message (0: no limit)")
      .option("start", "",
              "the robot's start x,y,yaw (metres, radians; default: a JSON scene's robot_start, for a .bt "
              "where the whole body fits on the largest connected floor); a start in contact is refused")
      .option("bounds", "",
              "a region of interest of a large map: xmin,ymin,xmax,ymax or xmin,ymin,zmin,xmax,ymax,zmax "
              "(metres); every service with a box gets it")
      .option("resolution", "",
              "the robot's map resolution (metres; default: a .bt truth's own, within [0.05, 0.5], else "
              "0.05); the planning grids follow it")
      .flag("no-observable", "do not compute the observable voxels (observable unknown % is then -1)")
      .flag("realtime", "pace the robot's motions in real time (demonstrations)")
      .option("domain", "-1", "DDS domain id (-1: a private one for this run)")
      .option("timeout", "60", "seconds allowed for each start-up step and each view")
      .option("remote-workers", "0",
              "rating workers started elsewhere on --domain (other hosts): wait for them too")
      .flag("attach",
            "the services run already on --domain (containers, other hosts): start none, wait for them")
      .flag("print-services",
            "print the services this run would start (JSON: name, executable, args) and exit")
      .option("drop-percent", "0",
              "a lossy network: every participant (the services' too) sends over Fast DDS's test UDP "
              "transport, which drops this percentage of DATA messages (0..90)")
      .option("max-restarts", "5",
              "a service that dies is restarted with backoff, at most this many times a minute; past that "
              "the mission fails (0: any death fails it)")
      .option("record", "", "record the mission's DDS traffic to this MCAP file (default: DIR/mission.mcap)")
      .flag("no-record", "do not record the mission")
      .option("live", "",
              "PORT: serve the mission live to Foxglove on ws://HOST:PORT (vsearch live; its counts in "
              "DIR/live.json)");
  core::add_secure_option(cli);
  if (search)
    cli.option("object", "", "object model file (vsearch_model build; default: built from --object-image)")
        .option("object-image", VSEARCH_DATA_DIR "/images/box.png",
                "the image on the target's faces (and the default model's)")
        .option("object-size", "0.2,0.2,0.138",
                "the target box sx,sy,sz (metres); sx: the model image's width")
        .option("seed", "0", "the target's placement (sim::place_target)")
        .option("support-depth", "0.25",
                "the support prior: a voxel can hold the target only where its centre is not known free and "
                "a voxel this far below it (metres) is not known free (0: off, uniform)")
        .option("thing-evidence", "50",
                "the thing evidence: where the map shows a thing of the object's size (its model's "
                "footprint), p is this many times higher (1: off)")
        .option("strategy", "visibility",
                "next-view strategy: visibility (ours), random, nearest_frontier, imax; references: oracle "
                "(knows the true position), explore (ours without DP)")
        .option("range", "0.6,3.5,3.0",
                "the detector's rmin,rmax,r0 (metres; r0: full resolution up to there), as "
                "build/bin/detector_range measures it")
        .option("elevation", "35,62",
                "the detector's full,zero elevations (degrees): steeper views detect less, from zero on "
                "nothing, as detector_range --elevations measures it (90,90: off)");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  core::apply_secure_option(cli);  // before any participant: the services inherit it
  const int drop_percent = cli.get_int("drop-percent");
  if (drop_percent < 0 || drop_percent > 90) throw core::CliError("--drop-percent must be in 0..90");
  if (drop_percent > 0) ::setenv("VSEARCH_DROP_PERCENT", std::to_string(drop_percent).c_str(), 1);
  // Ctrl-C / SIGTERM end the mission, not the launcher: the planner stops, the report is written
  // with end_state "interrupted", the services stop in order and the recording is finished.
  // (The services are process group leaders: a terminal's SIGINT reaches only the launcher.)
  core::install_stop_handler();
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out = fs::absolute(cli.get("out"));
  const int views = cli.get_int("views");
  const int workers = cli.get_int("workers");
  if (views < 1) throw core::CliError("--views must be >= 1");
  if (workers < 0 || workers > 64) throw core::CliError("--workers must be in 0..64");
  const int max_restarts = cli.get_int("max-restarts");
  if (max_restarts < 0 || max_restarts > 100) throw core::CliError("--max-restarts must be in 0..100");
  const int remote_workers = cli.get_int("remote-workers");
  if (remote_workers < 0 || remote_workers > 64) throw core::CliError("--remote-workers must be in 0..64");
  const std::string depth = cli.get("depth");
  if (depth != "rendered" && depth != "stereo")
    throw core::CliError("--depth must be rendered or stereo, not '" + depth + "'");
  if (cli.has("stereo-config") && depth != "stereo")
    throw core::CliError("--stereo-config needs --depth stereo");
  const bool attach = cli.has("attach");
  if ((attach || remote_workers > 0) && cli.get_int("domain") < 0)
    throw core::CliError("--attach and --remote-workers need the deployment's --domain");
  if (attach && (search || cli.has("planner-config") || cli.has("lambda-mc") || cli.has("lambda-ni")))
    throw core::CliError("--attach runs the exploration with the services as deployed: their options are the deployment's");
  const std::chrono::milliseconds timeout(static_cast<long>(cli.get_double("timeout") * 1000));
  // --print-services only prints: it leaves DIR as it is (the files it names are not written).
  const bool dry = cli.has("print-services");
  if (!dry) {
    fs::create_directories(out / "logs");
    fs::create_directories(out / "pictures");
    fs::remove_all(out / "state");
    fs::create_directories(out / "state");
  }
  const int domain = cli.get_int("domain") >= 0 ? cli.get_int("domain") : private_domain();

  const core::RobotDescription robot = core::RobotDescription::load(cli.get("robot"));
  sim::Scene scene = sim::Scene::load(cli.get("scene"));
  scene.set_walking(robot.step_max, robot.footprint_area());
  if (cli.has("bounds")) restrict_scene(scene, cli.get("bounds"));
  const double resolution = cli.has("resolution") ? cli.get_double("resolution")
                            : scene.octree() ? std::clamp(scene.octree()->getResolution(), 0.05, 0.5)
                                             : 0.05;
  if (!(resolution >= 0.01 && resolution <= 1.0)) throw core::CliError("--resolution must be in [0.01, 1] metres");
  const double observable_limit = cli.get_double("observable-limit");
  if (!(observable_limit >= 0)) throw core::CliError("--observable-limit must be >= 0 seconds");
  nlohmann::json start_info;
  const std::string start_arg = attach ? std::string() : settle_start(scene, robot, cli, start_info);
  SearchSetup ss;
  if (search) {
    const std::vector<double> size = core::parse_doubles(cli.get("object-size"), "--object-size");
    if (size.size() != 3 || !(size[0] > 0 && size[1] > 0 && size[2] > 0))
      throw core::CliError("--object-size needs 3 positive numbers: sx,sy,sz");
    const std::vector<double> range = core::parse_doubles(cli.get("range"), "--range");
    if ((range.size() != 2 && range.size() != 3) || !(range[0] > 0 && range[1] > range[0]))
      throw core::CliError("--range needs rmin,rmax[,r0] with 0 < rmin < rmax");
    ss.rmin = range[0];
    ss.rmax = range[1];
    ss.r0 = range.size() == 3 ? range[2] : range[0];
    const std::vector<double> elevation = core::parse_doubles(cli.get("elevation"), "--elevation");
    if (elevation.size() != 2 || !(elevation[0] >= 0 && elevation[1] >= elevation[0] && elevation[1] <= 90))
      throw core::CliError("--elevation needs full,zero with 0 <= full <= zero <= 90 (degrees)");
    ss.elevation_full = elevation[0] * M_PI / 180;
    ss.elevation_zero = elevation[1] * M_PI / 180;
    const double support_depth = cli.get_double("support-depth");
    if (!(support_depth >= 0 && support_depth <= 3))
      throw core::CliError("--support-depth must be in [0, 3] metres (0: off, uniform)");
    const double evidence = cli.get_double("thing-evidence");
    if (!(evidence >= 1 && evidence <= 1e6))
      throw core::CliError("--thing-evidence must be in [1, 1e6] (1: off)");
    ss.texture = cli.get("object-image");
    if (cli.has("object")) {
      ss.model_path = cli.get("object");
      ss.model = recognition::load_model(ss.model_path);
    } else {
      const double focal = robot.image_width / std::tan(robot.hfov / 2);  // the 2x camera image's: (2 w / 2) / tan
      ss.model = recognition::build_planar_model(recognition::load_image(ss.texture), size[0], "object", focal,
                                                 2 * robot.image_height);
      ss.model.size.z() = static_cast<float>(size[1]);
      ss.model_path = (out / "state" / "object.vsmodel").string();
      if (!dry) recognition::save_model(ss.model, ss.model_path);
    }
    const auto seed = static_cast<std::uint64_t>(cli.get_int("seed"));
    // A placement the robot stands on is drawn again (from seed + 1000 k): the body must be free at its start.
    for (std::uint64_t k = 0;; ++k) {
      const auto placed = sim::place_target(scene, Eigen::Vector3d(size[0], size[1], size[2]), seed + 1000 * k);
      if (!placed) throw std::runtime_error("no place for the target in " + cli.get("scene") + " (seed " + std::to_string(seed) + ")");
      sim::Scene with = scene;
      sim::add_target(with, *placed);
      const sim::RobotStart& st = scene.robot_start();
      if (sim::body_contact(with, robot, st.x, st.y, st.yaw) && k < 10) continue;
      ss.target = *placed;
      scene = with;  // the ground truth the observable voxels come from
      break;
    }
    core::log_info("target (seed ", seed, ") at (", ss.target.center.x(), ", ", ss.target.center.y(), ", ",
                   ss.target.center.z(), ") on '", ss.target.support, "'");
  }
  nlohmann::json observable = nullptr;
  std::string mask;
  if (cli.has("observable")) {
    mask = cli.get("observable");
    observable = {{"file", mask}};
  } else if (!cli.has("no-observable") && !attach && !dry) {
    mask = observable_mask(scene, robot, out / "state" / "observable.bt", resolution, observable_limit, observable);
  }
  // The cells where the body truly fits, joined to the start: the reachable area's reference.
  sim::ObservableParams reach_params;
  reach_params.resolution = resolution;
  const std::size_t truth_reachable = attach || dry ? 0 : sim::reachable_cells(scene, robot, reach_params);
  const auto& lo = scene.bounds_min();
  const auto& hi = scene.bounds_max();
  char bounds[256];
  std::snprintf(bounds, sizeof bounds, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());

  // The planner's config: its file, then the weights given here.
  nlohmann::json planner_cfg =
      cli.has("planner-config") ? core::read_json_file(cli.get("planner-config")) : nlohmann::json::object();
  if (cli.has("lambda-mc")) planner_cfg["lambda_mc"] = cli.get_double("lambda-mc");
  if (cli.has("lambda-ni")) planner_cfg["lambda_ni"] = cli.get_double("lambda-ni");
  if (search) {
    planner_cfg["strategy"] = cli.get("strategy");
    planner_cfg["seed"] = cli.get_int("seed");
    if (cli.get("strategy") == "oracle")
      planner_cfg["oracle_target"] = {ss.target.center.x(), ss.target.center.y(), ss.target.center.z()};
    // The views aimed at the most probable places: from where the detector is sure.
    planner_cfg["detector_rmin"] = ss.rmin;
    planner_cfg["detector_r0"] = ss.r0;
    planner_cfg["detector_elevation_full"] = ss.elevation_full;
  }
  if (cli.has("walk-unseen")) planner_cfg["gateway_looks"] = false;
  const fs::path planner_file = out / "state" / "planner.json";
  if (!dry) std::ofstream(planner_file) << planner_cfg.dump(2) << "\n";

  // The map server's resolution (the planning grids follow the map's).
  const fs::path map_file = out / "state" / "map_server.json";
  if (!dry) std::ofstream(map_file) << nlohmann::json{{"resolution", resolution}}.dump() << "\n";
  std::vector<ServiceLaunch> services = {
      {"sim_plant", {"--scene", cli.get("scene"), "--robot", cli.get("robot"), "--state-dir", (out / "state" / "sim_plant").string(),
                     "--start", start_arg, "--bounds", bounds}},
      {"map_server", {"--config", map_file.string(), "--state-dir", (out / "state" / "map").string(), "--export-dir", out.string(),
                      "--robot", cli.get("robot"), "--bounds", bounds}},
      {"visibility_map", {"--robot", cli.get("robot"), "--export-dir", out.string()}},
      {"planner", {"--config", planner_file.string(), "--robot", cli.get("robot"), "--state-dir", (out / "state" / "planner").string()}},
      {"hrp2_gateway", {"--robot", cli.get("robot")}}};
  if (cli.has("walk-unseen")) {
    const fs::path gateway_file = out / "state" / "hrp2_gateway.json";
    if (!dry) std::ofstream(gateway_file) << nlohmann::json{{"check_way", false}}.dump() << "\n";
    services.back().args.insert(services.back().args.end(), {"--config", gateway_file.string()});
  }
  if (cli.has("realtime")) services[0].args.push_back("--realtime");
  // Stereo: the simulator sends each view's pair, the stereo service makes its cloud (and, for the
  // recognizer, its image with the pair's depth).
  if (depth == "stereo") {
    services[0].args.insert(services[0].args.end(), {"--depth", "stereo"});
    services.push_back(
        {"stereo", search ? std::vector<std::string>{"--images"} : std::vector<std::string>{}});
    if (cli.has("stereo-config"))
      services.back().args.insert(services.back().args.end(),
                                  {"--config", fs::absolute(cli.get("stereo-config")).string()});
  }
  if (search) {
    char target[256], size[128], range[64], detector[96];
    std::snprintf(target, sizeof target, "%.9g,%.9g,%.9g,%.9g", ss.target.center.x(), ss.target.center.y(),
                  ss.target.center.z(), ss.target.yaw);
    std::snprintf(size, sizeof size, "%.9g,%.9g,%.9g", 2 * ss.target.half_size.x(), 2 * ss.target.half_size.y(),
                  2 * ss.target.half_size.z());
    std::snprintf(range, sizeof range, "%.9g,%.9g", ss.rmin, ss.rmax);
    std::snprintf(detector, sizeof detector, "%.9g,%.9g,%.9g", ss.rmin, ss.rmax, ss.r0);
    services[0].args.insert(services[0].args.end(), {"--images", "--target", target, "--target-size", size,
                                                     "--target-texture", ss.texture});
    // The thing evidence is sized by the model the robot knows, not by the placed box.
    char object_size[32];
    std::snprintf(object_size, sizeof object_size, "%.9g", std::hypot(ss.model.size.x(), ss.model.size.z()));
    services[1].args.insert(services[1].args.end(),
                            {"--target-search", "--detector-range", detector, "--support-depth",
                             cli.get("support-depth"), "--detector-elevation", cli.get("elevation"),
                             "--object-size", object_size, "--thing-evidence", cli.get("thing-evidence")});
    // The recognizer's range is the visibility sphere's and DP's (paper §II-B, §II-C).
    const fs::path range_file = out / "state" / "range.json";
    if (!dry) std::ofstream(range_file) << nlohmann::json{{"rmin", ss.rmin}, {"rmax", ss.rmax}}.dump() << "\n";
    services[2].args.insert(services[2].args.end(), {"--config", range_file.string()});
    // DP's resolution factor is the detector's: full up to r0.
    if (!dry)
      std::ofstream(out / "state" / "worker_range.json")
          << nlohmann::json{{"rmin", ss.rmin}, {"rmax", ss.rmax}, {"rho_range", ss.r0},
                            {"elevation_full", ss.elevation_full}, {"elevation_zero", ss.elevation_zero}}
                 .dump()
          << "\n";
    services.push_back({"recognizer", {"--object", ss.model_path, "--range", range, "--robot", cli.get("robot")}});
  }
  if (!mask.empty()) {
    services[1].args.push_back("--coverage-mask");
    services[1].args.push_back(mask);
  }
  for (int w = 1; w <= workers; ++w) {
    ServiceLaunch l{"rating_worker-w" + std::to_string(w), {"--id", "w" + std::to_string(w), "--robot", cli.get("robot")},
                    "rating_worker"};
    if (search) l.args.insert(l.args.end(), {"--config", (out / "state" / "worker_range.json").string()});
    services.push_back(l);
  }
  if (cli.has("print-services")) {
    std::cout << services_json(services, domain).dump(2) << std::endl;
    return 0;
  }
  // The services stop when sup goes, after the launcher's DDS entities (declared after it): a
  // participant that watches the others leave can trip Fast DDS 2.9's liveliness assertion
  // (PDP::check_remote_participant_liveliness) and abort the launcher after its report.
  process::Supervisor sup((out / "logs").string());
  bus::Participant participant(bus::BusOptions::from(domain, "vsearch"));
  bus::StatusMonitor monitor(participant);
  core::log_info("DDS domain ", domain, ", report in ", out.string());

  // What the launcher watches: the mission's progress, the robot's path, the latest 2D map.
  std::mutex mutex;
  std::vector<msg::MissionProgress> progress;
  std::vector<std::optional<msg::RobotState>> state_at_view;  // the robot when each view's progress came
  std::optional<msg::MissionProgress> final_progress;
  std::vector<Eigen::Vector2d> path;
  std::optional<msg::RobotState> robot_state;
  std::optional<msg::Grid2D> grid;
  auto progress_in = participant.reader<msg::MissionProgressPubSubType>(bus::kMissionProgress, [&](const msg::MissionProgress& p) {
    std::lock_guard<std::mutex> lock(mutex);
    if (p.state() == "running") {
      progress.push_back(p);
      state_at_view.push_back(robot_state);
      std::printf("view %3u/%d: unknown %5.1f %% (observable %5.1f %%), walked %6.1f m, decision %4.0f ms, revealed %6llu\n",
                  p.view(), views, p.unknown_percent(), p.observable_unknown_percent(), p.distance_m(), p.decision_ms(),
                  static_cast<unsigned long long>(p.revealed()));
      std::fflush(stdout);
    } else {
      final_progress = p;
    }
  });
  auto state_in = participant.reader<msg::RobotStatePubSubType>(bus::kRobotState, [&](const msg::RobotState& s) {
    std::lock_guard<std::mutex> lock(mutex);
    const Eigen::Vector2d p(s.body().x(), s.body().y());
    if (path.empty() || (path.back() - p).norm() > 1e-3) path.push_back(p);
    robot_state = s;
  });
  std::vector<msg::TargetBelief> beliefs;
  TargetProbabilityKeeper target_keeper;  // the report's target probability pictures
  std::unique_ptr<bus::Reader<msg::TargetBeliefPubSubType>> belief_in;
  if (search)
    belief_in = participant.reader<msg::TargetBeliefPubSubType>(bus::kTargetBelief, [&](const msg::TargetBelief& b) {
      std::lock_guard<std::mutex> lock(mutex);
      beliefs.push_back(b);
      target_keeper.on_belief(b);
      if (b.detected())
        std::printf("view %3llu: detected (likelihood %.4f, %u inliers), confidence %.3f at (%.2f, %.2f, %.2f)\n",
                    static_cast<unsigned long long>(b.view_id()), b.likelihood(), b.inliers(), b.confidence(), b.best_x(),
                    b.best_y(), b.best_z());
    });
  std::unique_ptr<bus::Reader<msg::TargetProbabilityPubSubType>> probability_in;
  if (search)
    probability_in = participant.reader<msg::TargetProbabilityPubSubType>(
        bus::kTargetProbability, [&](const msg::TargetProbability& p) { target_keeper.on_probability(p); });
  auto grid_in = participant.reader<msg::Grid2DPubSubType>(bus::kMapGrid2D, [&](const msg::Grid2D& g) {
    std::lock_guard<std::mutex> lock(mutex);
    if (g.kind() == msg::GRID_OBSTACLES) grid = g;
  });

  const nlohmann::json start = {{"views", views}, {"search", search}};
  // The recorder first (and so stopped last): it sees every topic from the start.
  std::vector<ServiceLaunch> started;
  if (!cli.has("no-record")) {
    const std::string file = cli.has("record") ? cli.get("record") : (out / "mission.mcap").string();
    // What vsearch replay --recompute needs to run the deciding services again (and --pictures,
    // the truth's reachable cells for the progress plot).
    const nlohmann::json list = services_json(services, -1);
    const fs::path meta = out / "state" / "mission.json";
    // The files the services read travel with it (mission_files.hpp): replay runs anywhere.
    std::ofstream(meta) << nlohmann::json{{"services", list}, {"start", start},           {"search", search},
                                          {"domain", domain},  {"files", embed_files(list)},
                                          {"truth_reachable_cells", truth_reachable}}
                               .dump(2)
                        << "\n";
    started.push_back({"recorder", {"record", "--out", file, "--name", "recorder", "--metadata", "vsearch.mission=" + meta.string()},
                       "vsearch"});
  }
  // The live view next: Foxglove sees the mission from its first message.
  if (cli.has("live")) {
    const int port = cli.get_int("live");
    if (port <= 0 || port > 65535) throw core::CliError("--live must be a TCP port in 1..65535");
    started.push_back({"live",
                       {"live", "--port", std::to_string(port), "--robot", cli.get("robot"), "--name", "live", "--stats",
                        (out / "live.json").string()},
                       "vsearch"});
  }
  if (attach) {
    std::vector<std::string> names;
    for (const auto& s : services)
      if (s.executable != "rating_worker") names.push_back(s.name);
    start_services(sup, monitor, domain, started, timeout);
    wait_for_services(monitor, names, timeout);
  } else {
    started.insert(started.end(), services.begin(), services.end());
    start_services(sup, monitor, domain, started, timeout, 2);
  }

  // Volatile topics lose what is written before both ends match: start once everyone sees everyone.
  const char* cloud_writer = depth == "stereo" ? "stereo" : "sim_plant";
  std::vector<Match> matches = {{"map_server", bus::kSensorCloud.name, 1},
                                {cloud_writer, bus::kSensorCloud.name, 1},
                                {"sim_plant", bus::kRobotCommand.name, 1},
                                {"hrp2_gateway", bus::kNextView.name, 1},
                                {"hrp2_gateway", bus::kViewReached.name, 1},
                                {"planner", bus::kViewReached.name, 1},
                                {"planner", bus::kMapInfo.name, 1},
                                {"planner", bus::kCandidates.name, 1},
                                {"planner", bus::kNextView.name, 1},
                                // state topics too: a late sample comes, but a match that
                                // never comes (DDS security, Fast DDS 2.9.1) must be seen
                                {"planner", bus::kRobotState.name, 1},
                                {"planner", bus::kMapGrid2D.name, 1},
                                {"visibility_map", bus::kRobotState.name, 1},
                                {"visibility_map", bus::kMapSnapshot.name, 1},
                                {"visibility_map", bus::kCandidates.name, 1}};
  if (depth == "stereo")
    matches.insert(matches.end(),
                   {{"sim_plant", bus::kSensorStereo.name, 1}, {"stereo", bus::kSensorStereo.name, 1}});
  if (search)
    matches.insert(matches.end(), {{"recognizer", bus::kSensorImage.name, 1},
                                   {"map_server", bus::kDetections.name, 1},
                                   {"planner", bus::kTargetBelief.name, 1}});
  wait_for_matches(monitor, matches, timeout, attach ? nullptr : &sup, attach ? 0 : 3);
  if (!progress_in->wait_for_matched(1, timeout)) throw std::runtime_error("the planner's mission/progress did not match");
  wait_for_workers(monitor, workers + remote_workers, timeout);

  bus::Requester requester(participant, "vsearch");
  const auto t_mission = std::chrono::steady_clock::now();
  call_json(requester, "planner", "start", timeout, start.dump());
  std::cout << (search ? "searching " : "exploring ") << scene.name() << " (" << cli.get("scene") << ") with " << workers
            << " rating workers, " << views << " views at most" << std::endl;
  // Until the planner ends the mission. A service that dies is restarted and rejoins; one that
  // dies too often, or no view for twice the timeout, ends the mission as failed.
  std::vector<std::string> supervised;
  for (const auto& s : started) supervised.push_back(s.name);
  process::RestartLimits limits;
  limits.max_restarts = max_restarts;
  // The recorder and the live view are not restarted: the mission goes on without them.
  Supervision supervision(sup, supervised, limits, {"recorder", "live"});
  std::optional<std::pair<std::string, std::string>> ended;  // the launcher's end: state, reason
  std::size_t seen = 0;
  auto last_change = std::chrono::steady_clock::now();
  while (!core::stop_requested()) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (final_progress) break;
      if (progress.size() != seen) {
        seen = progress.size();
        last_change = std::chrono::steady_clock::now();
      }
    }
    if (const std::string why = supervision.tick(seen, monitor); !why.empty()) {
      ended = {"failed", why};
      break;
    }
    if (std::chrono::steady_clock::now() - last_change > timeout * 2) {
      std::string planner_says = "(no answer)";
      try {
        planner_says = call_json(requester, "planner", "mission", timeout).dump();
      } catch (const std::exception&) {
      }
      ended = {"failed", "no view for " + std::to_string(2 * timeout.count() / 1000) + " s; the planner says: " + planner_says};
      break;
    }
    std::this_thread::sleep_for(20ms);
  }
  const bool interrupted = core::stop_requested() && !ended;
  if (interrupted) {
    std::cout << "interrupted: stopping the mission and writing the report (the view in flight is not waited for)"
              << std::endl;
    ended = {"interrupted", "SIGINT or SIGTERM to the launcher"};
  }
  if (ended) {
    core::log_warn("mission ", ended->first, ": ", ended->second);
    try {  // the planner ends its mission too (it may be the one that is gone)
      call_json(requester, "planner", "stop", 3s, nlohmann::json{{"state", ended->first}, {"reason", ended->second}}.dump());
      process::Supervisor::wait_until(
          [&] {
            std::lock_guard<std::mutex> lock(mutex);
            return final_progress.has_value();
          },
          5s);
    } catch (const std::exception& e) {
      core::log_warn("stopping the planner: ", e.what());
    }
  }
  const double mission_s = seconds_since(t_mission);
  // The report takes what the services can still give: a service that is gone gives null.
  auto ask = [&](const std::string& service, const std::string& op, const std::string& body = "") -> nlohmann::json {
    try {
      return call_json(requester, service, op, ended ? std::min(timeout, std::chrono::milliseconds(5000)) : timeout, body);
    } catch (const std::exception& e) {
      core::log_warn("report: ", e.what());
      return nullptr;
    }
  };

  // The report.
  ask("map_server", "save", nlohmann::json{{"path", (out / "final_map.bt").string()}}.dump());
  const auto map_stats = ask("map_server", "stats");
  const auto gateway = ask("hrp2_gateway", "stats");
  nlohmann::json mission = ask("planner", "mission");
  if (!mission.is_object()) mission = nlohmann::json::object();
  const auto planner = ask("planner", "stats");
  const auto recognizer = search ? ask("recognizer", "stats") : nlohmann::json(nullptr);
  nlohmann::json vis_pictures = ask("visibility_map", "pictures", nlohmann::json{{"dir", (out / "pictures").string()}}.dump());
  vis_pictures = vis_pictures.is_object() ? vis_pictures.value("files", nlohmann::json::array()) : nlohmann::json(nullptr);
  std::lock_guard<std::mutex> lock(mutex);
  std::vector<report::ViewRecord> records;
  nlohmann::json unknown = nlohmann::json::array(), observable_unknown = nlohmann::json::array(),
                 distance = nlohmann::json::array(), decision_ms = nlohmann::json::array(),
                 revealed = nlohmann::json::array(), configs = nlohmann::json::array(),
                 reachable = nlohmann::json::array(), reachable_fraction = nlohmann::json::array();
  for (std::size_t k = 0; k < progress.size(); ++k) {
    const auto& p = progress[k];
    const auto& c = p.config();
    records.push_back({static_cast<int>(p.view()), c.x(), c.y(), c.pan(), c.tilt(), p.unknown_percent(),
                       p.observable_unknown_percent(), p.distance_m(),
                       truth_reachable > 0 ? 100.0 * static_cast<double>(p.reachable_cells()) / truth_reachable : -1.0});
    unknown.push_back(p.unknown_percent());
    observable_unknown.push_back(p.observable_unknown_percent());
    distance.push_back(p.distance_m());
    decision_ms.push_back(p.decision_ms());
    revealed.push_back(p.revealed());
    reachable.push_back(p.reachable_cells());
    reachable_fraction.push_back(truth_reachable > 0 ? static_cast<double>(p.reachable_cells()) / truth_reachable : -1.0);
    nlohmann::json v{{"x", c.x()}, {"y", c.y()}, {"pan_deg", c.pan() * 180 / M_PI}, {"tilt_deg", c.tilt() * 180 / M_PI}};
    if (const auto& st = state_at_view[k]) {  // the body and the head (relative to it) when the view was taken
      v["body_yaw_deg"] = st->body().yaw() * 180 / M_PI;
      v["head_pan_deg"] = st->head_pan() * 180 / M_PI;
      v["head_tilt_deg"] = st->head_tilt() * 180 / M_PI;
    }
    configs.push_back(v);
  }
  const double wall_s = seconds_since(t_start);
  nlohmann::json metrics = {
      {"depth", depth},
      {"views", progress.size()},
      {"view_budget", views},
      {"unknown_percent", unknown},
      {"observable_unknown_percent", observable_unknown},
      {"distance_per_view_m", distance},
      {"decision_ms", decision_ms},
      {"revealed_voxels", revealed},
      {"reachable_cells", reachable},
      {"reachable_fraction", reachable_fraction},
      {"truth_reachable_cells", truth_reachable},
      {"view_configurations", configs},
      {"final_unknown_percent", records.empty() ? 100.0 : records.back().unknown_percent},
      {"final_observable_unknown_percent",
       records.empty() ? -1.0 : records.back().observable_unknown_percent},
      {"distance_m", robot_state ? robot_state->distance_walked() : 0.0},
      {"head_rotation_rad", robot_state ? robot_state->head_rotation() : 0.0},
      {"collisions", robot_state ? robot_state->collisions() : 0u},
      {"sim_s", robot_state ? robot_state->sim_time() : 0.0},
      {"motion_s", robot_state ? robot_state->motion_time() : 0.0},
      {"wall_s", wall_s},
      {"mission_wall_s", mission_s},
      {"end_state", ended            ? ended->first
                    : final_progress ? final_progress->state()
                                     : "interrupted"},
      {"end_reason", ended            ? ended->second
                     : final_progress ? final_progress->reason()
                                      : "interrupted"},
      {"restarts", supervision.report()},
      {"drop_percent", drop_percent},
      {"refused", mission.value("refused", 0)},
      // Looks at the way the gateway took before walking it (the depth cloud alone, for the map:
      // not views, no image to the recognizer).
      {"glances", gateway.is_object() ? gateway.value("glances", 0) : 0},
      {"stalls", mission.value("stalls", 0)},
      {"stall_reasons", mission.value("stall_reasons", nlohmann::json::object())},
      {"weights",
       {{"lambda_ni", planner_cfg.value("lambda_ni", 1000.0)},
        {"lambda_mc", planner_cfg.value("lambda_mc", 0.1)}}},
      {"workers", workers},
      {"remote_workers", remote_workers},
      {"attached", attach},
      {"live", cli.has("live") ? nlohmann::json{{"port", cli.get_int("live")}, {"stats", "live.json"}}
                               : nlohmann::json(nullptr)},
      {"recording", started.empty() || started[0].name != "recorder" ? nlohmann::json(nullptr)
                                                                     : nlohmann::json(started[0].args[2])},
      {"scene", cli.get("scene")},
      {"robot", robot.to_json()},
      {"domain", domain},
      {"observable", observable},
      {"start", start_info},
      {"bounds", {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}}},
      {"map_resolution", resolution},
      {"map", map_stats},
      {"gateway", gateway},
      {"planner", planner},
      {"files",
       {{"final_map", "final_map.bt"},
        {"top_view", "pictures/top_view.png"},
        {"progress", "pictures/progress.png"},
        {"progress_csv", "progress.csv"},
        {"visibility_map", vis_pictures}}}};
  if (search) {
    const nlohmann::json sj = mission.value("search", nlohmann::json::object());
    const bool found = sj.value("found", false);
    const auto& t = ss.target;
    metrics["found"] = found;
    metrics["views_to_detection"] = found ? nlohmann::json(progress.size()) : nlohmann::json(nullptr);
    metrics["first_detection_view"] = sj.value("first_detection_view", -1) >= 0 ? sj["first_detection_view"] : nlohmann::json(nullptr);
    metrics["distance_to_detection_m"] = found ? metrics["distance_m"] : nlohmann::json(nullptr);
    metrics["true_position"] = {t.center.x(), t.center.y(), t.center.z()};
    metrics["true_yaw"] = t.yaw;
    metrics["true_support"] = t.support;
    metrics["found_position"] = found ? sj["best_position"] : nlohmann::json(nullptr);
    if (found) {
      const auto& f = sj["best_position"];
      metrics["position_error_m"] = std::hypot(f[0].get<double>() - t.center.x(), f[1].get<double>() - t.center.y(),
                                               f[2].get<double>() - t.center.z());
    }
    metrics["confidence"] = sj.value("confidence", 0.0);
    metrics["detections"] = sj.value("detections", 0);
    metrics["strategy"] = cli.get("strategy");
    metrics["support_depth_m"] = cli.get_double("support-depth");
    metrics["thing_evidence"] = cli.get_double("thing-evidence");
    metrics["seed"] = cli.get_int("seed");
    metrics["detector_range_m"] = {ss.rmin, ss.rmax, ss.r0};
    metrics["detector_elevation_deg"] = core::parse_doubles(cli.get("elevation"), "--elevation");
    metrics["object"] = {{"model", ss.model_path}, {"image", ss.texture}, {"features", ss.model.features.size()},
                         {"size", {ss.model.size.x(), ss.model.size.y(), ss.model.size.z()}},
                         {"rmin_rule", ss.model.rmin}, {"rmax_rule", ss.model.rmax}};
    metrics["beliefs"] = sj.value("beliefs", nlohmann::json::array());
    metrics["recognizer"] = recognizer;
    // The target probability at the end and at the first detection (metrics.json names them).
    TargetPictureInputs pictures;
    pictures.top = grid ? bus::from_msg(*grid) : world::Grid2D{};
    pictures.truth = Eigen::Vector2d(t.center.x(), t.center.y());
    if (found)
      pictures.found = Eigen::Vector2d(sj["best_position"][0].get<double>(), sj["best_position"][1].get<double>());
    for (const auto& r : records)
      if (r.view == sj.value("first_detection_view", -1)) pictures.detecting_view = r;
    pictures.hfov = robot.hfov;
    metrics["files"].update(write_target_pictures(out / "pictures", target_keeper, pictures));
  }
  std::ofstream(out / "metrics.json") << metrics.dump(2) << "\n";
  report::TopViewStyle style;
  style.hfov = robot.hfov;
  if (search) {  // the target's true position, and where it was found
    style.target = Eigen::Vector2d(ss.target.center.x(), ss.target.center.y());
    if (metrics["found"].get<bool>())
      style.found =
          Eigen::Vector2d(metrics["found_position"][0].get<double>(), metrics["found_position"][1].get<double>());
  }
  world::Grid2D top = grid ? bus::from_msg(*grid) : world::Grid2D{};
  if (top.cells.empty() && !attach) {  // the map is empty: what there is, the ground truth's outline
    top = sim::truth_outline(scene, robot, resolution);
    style.caption = "no map: the ground truth's outline";
  }
  report::write_top_view((out / "pictures" / "top_view.png").string(), top, records, path, style);
  report::write_progress_plot((out / "pictures" / "progress.png").string(), records);
  report::write_progress_csv((out / "progress.csv").string(), records);
  if (search)
    std::cout << (metrics["found"].get<bool>() ? "FOUND" : "NOT FOUND") << " (" << metrics["strategy"].get<std::string>()
              << ", seed " << metrics["seed"] << "): true position " << metrics["true_position"].dump()
              << (metrics["found"].get<bool>() ? ", found at " + metrics["found_position"].dump() + " (error " +
                                                     std::to_string(metrics["position_error_m"].get<double>()) + " m)"
                                               : std::string())
              << std::endl;
  std::cout << metrics["end_state"].get<std::string>() << " after " << progress.size()
            << " views: " << metrics["end_reason"].get<std::string>() << "\n"
            << "unknown " << (records.empty() ? 100.0 : records.back().unknown_percent) << " % of the environment ("
            << (records.empty() ? -1.0 : records.back().observable_unknown_percent) << " % of the observable), walked "
            << metrics["distance_m"].get<double>() << " m, " << metrics["collisions"] << " collisions, "
            << metrics["sim_s"].get<double>() << " s robot time, " << wall_s << " s wall -> " << out.string() << std::endl;
  if (interrupted) return 130;  // 128 + SIGINT, as a shell reports an interrupted command
  return metrics["end_state"] == "failed" ? 1 : 0;
}

}  // namespace

int explore_main(int argc, char** argv) { return mission_main(argc, argv, false); }
int search_main(int argc, char** argv) { return mission_main(argc, argv, true); }

}  // namespace vsearch::launcher
