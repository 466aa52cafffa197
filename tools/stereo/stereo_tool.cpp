// build/bin/vsearch_stereo LEFT RIGHT --out DISPARITY.png [--config FILE] [--cloud FILE.pcd]:
// the stereo library (common/stereo) on two rectified image files, as a user tuning a real rig
// runs it: the disparity as a 16-bit PNG in 1/16 pixel (invalid: 0), and with --cloud the points
// (metres, the left camera's optical frame) as a binary PCD file. Bad input (a missing image, a
// pair of two sizes, an unrectified pair, a bad config) is named on one line, exit 1.
#include "vsearch/core/cli.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/stereo/stereo.hpp"

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <iostream>

namespace vs = vsearch::stereo;
namespace vc = vsearch::core;

int main(int argc, char** argv) {
  vc::Cli cli("vsearch_stereo",
              "LEFT RIGHT: the disparity of a rectified stereo pair (StereoSGBM), and its points");
  cli.option("out", "", "the disparity, a 16-bit PNG in 1/16 pixel (invalid: 0)")
      .option("config", "",
              "stereo parameters (JSON: baseline, num_disparities, block_size, ...; see common/stereo; "
              "without num_disparities the range comes from the pair's matched features)")
      .option("cloud", "", "the points as a binary PCD file (needs the camera)")
      .option("camera", "", "fx,fy,cx,cy in pixels (default: a 33-degree horizontal field of view, centred)")
      .option("matcher", "sgbm", "sgbm (StereoSGBM) or bm (plain StereoBM)");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    if (cli.positional().size() != 2)
      throw vc::CliError("vsearch_stereo: two images are needed, LEFT and RIGHT");
    if (!cli.has("out")) throw vc::CliError("vsearch_stereo: --out DISPARITY.png is needed");
    const std::string matcher = cli.get("matcher");
    if (matcher != "sgbm" && matcher != "bm")
      throw vc::CliError("vsearch_stereo: --matcher must be sgbm or bm, not '" + matcher + "'");
    // A rig's pair of any size: the disparity range from the pair unless the config gives one.
    const nlohmann::json config =
        cli.has("config") ? vc::read_json_file(cli.get("config")) : nlohmann::json::object();
    vs::StereoParams p = vs::StereoParams::from_json(config);
    if (!config.contains("num_disparities")) p.num_disparities = 0;
    vs::Image left, right;
    std::string why;
    if (!vs::read_grey_png(cli.positional()[0], left, why) ||
        !vs::read_grey_png(cli.positional()[1], right, why)) {
      std::cerr << "vsearch_stereo: " << why << "\n";
      return 1;
    }
    const vs::Result r =
        vs::disparity(left, right, p, matcher == "bm" ? vs::Matcher::kBm : vs::Matcher::kSgbm);
    if (!r.ok) {
      std::cerr << "vsearch_stereo: refused (" << r.counter << "): " << r.error << "\n";
      return 1;
    }
    if (!vs::write_disparity_png(cli.get("out"), r.disparity, why)) {
      std::cerr << "vsearch_stereo: " << why << "\n";
      return 1;
    }
    std::cout << "disparity " << r.disparity.width << " x " << r.disparity.height << ", "
              << static_cast<int>(std::lround(100 * r.disparity.valid_fraction)) << " % valid, rows within "
              << r.row_error << " px, disparities " << p.min_disparity << ".."
              << p.min_disparity + r.num_disparities - 1 << ": " << cli.get("out") << "\n";
    if (cli.has("cloud")) {
      vs::Intrinsics k;
      if (cli.has("camera")) {
        const auto v = vc::parse_doubles(cli.get("camera"), "--camera");
        if (v.size() != 4 || !(v[0] > 0) || !(v[1] > 0))
          throw vc::CliError("vsearch_stereo: --camera is fx,fy,cx,cy with fx, fy > 0");
        k = {v[0], v[1], v[2], v[3]};
      } else {
        const double f = left.width / 2.0 / std::tan(33.0 * M_PI / 360.0);
        k = {f, f, (left.width - 1) / 2.0, (left.height - 1) / 2.0};
      }
      const auto pts = vs::to_cloud(r.disparity, k, p);
      pcl::PointCloud<pcl::PointXYZ> c;
      c.reserve(pts.size());
      for (const auto& q : pts) c.push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
      if (c.empty() || pcl::io::savePCDFileBinary(cli.get("cloud"), c) != 0) {
        std::cerr << "vsearch_stereo: cannot write " << cli.get("cloud")
                  << (c.empty() ? " (no point in range)" : "") << "\n";
        return 1;
      }
      std::cout << c.size() << " points: " << cli.get("cloud") << "\n";
    }
    return 0;
  } catch (const vc::CliError& e) {
    std::cerr << e.what() << "\n" << cli.help();
    return 2;
  } catch (const vc::ConfigError& e) {
    std::cerr << "vsearch_stereo: " << e.what() << "\n";
    return 1;
  }
}
