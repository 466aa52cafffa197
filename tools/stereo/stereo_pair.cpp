// build/bin/vsearch_stereo_pair SCENE X,Y,PAN,TILT OUT: the simulator's stereo pair of one view
// (the image camera of common/sim, the right camera --baseline metres to the left one's right,
// rectified by construction) as OUT/left.png and OUT/right.png, with the left camera's true depth
// (OUT/depth_mm.png, 16-bit millimetres along the optical axis, 0 = none) and OUT/camera.json
// (fx, fy, cx, cy, baseline): pairs with ground truth for vsearch_stereo and its tests.
#include "vsearch/core/cli.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/stereo/stereo.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace vc = vsearch::core;

int main(int argc, char** argv) {
  vc::Cli cli("vsearch_stereo_pair",
              "SCENE X,Y,PAN_DEG,TILT_DEG OUT: a rendered stereo pair with its true depth");
  cli.option("baseline", "0.14", "metres between the cameras")
      .option("height", "1.4", "the cameras' height, metres")
      .option("size", "640,480", "the images' width,height");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    if (cli.positional().size() != 3)
      throw vc::CliError("vsearch_stereo_pair: SCENE, X,Y,PAN,TILT and OUT are needed");
    const auto pose = vc::parse_doubles(cli.positional()[1], "the pose");
    if (pose.size() != 4) throw vc::CliError("vsearch_stereo_pair: the pose is X,Y,PAN_DEG,TILT_DEG");
    const auto size = vc::parse_doubles(cli.get("size"), "--size");
    if (size.size() != 2 || !(size[0] >= 32 && size[1] >= 32))
      throw vc::CliError("vsearch_stereo_pair: --size is width,height (>= 32)");
    const double baseline = cli.get_double("baseline");
    const auto scene = vsearch::sim::Scene::load(cli.positional()[0]);
    vsearch::sim::ImageCameraParams ip;
    ip.width = static_cast<int>(size[0]);
    ip.height = static_cast<int>(size[1]);
    ip.depth_noise_k = 0.0;  // the truth
    const Eigen::Isometry3d left = vc::sensor_pose(
        {pose[0], pose[1], pose[2] * M_PI / 180, pose[3] * M_PI / 180}, cli.get_double("height"));
    const Eigen::Isometry3d right = left * Eigen::Translation3d(baseline, 0, 0);
    const auto fl = vsearch::sim::render_image(scene, left, ip, std::nullopt, nullptr, 1);
    const auto fr = vsearch::sim::render_image(scene, right, ip, std::nullopt, nullptr, 2);
    const std::filesystem::path out = cli.positional()[2];
    std::filesystem::create_directories(out);
    std::string why;
    std::vector<std::uint16_t> mm(fl.depth.size());
    for (std::size_t i = 0; i < mm.size(); ++i)
      mm[i] =
          static_cast<std::uint16_t>(std::lround(std::min(65.0, static_cast<double>(fl.depth[i])) * 1000));
    if (!vsearch::stereo::write_grey_png((out / "left.png").string(), {ip.width, ip.height, fl.grey}, why) ||
        !vsearch::stereo::write_grey_png((out / "right.png").string(), {ip.width, ip.height, fr.grey}, why) ||
        !vsearch::stereo::write_png16((out / "depth_mm.png").string(), ip.width, ip.height, mm, why)) {
      std::cerr << "vsearch_stereo_pair: " << why << "\n";
      return 1;
    }
    std::ofstream(out / "camera.json") << nlohmann::json{{"fx", fl.camera.fx},
                                                         {"fy", fl.camera.fy},
                                                         {"cx", fl.camera.cx},
                                                         {"cy", fl.camera.cy},
                                                         {"baseline", baseline}}
                                              .dump(2)
                                       << "\n";
    std::cout << "left.png, right.png, depth_mm.png, camera.json in " << out.string() << "\n";
    return 0;
  } catch (const vc::CliError& e) {
    std::cerr << e.what() << "\n" << cli.help();
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vsearch_stereo_pair: " << e.what() << "\n";
    return 1;
  }
}
