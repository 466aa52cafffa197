// detector_range: measures the recognizer's range on the simulator's images, to set the
// detector model (rmin, rmax) that the visibility map, DP and the target probability's misses use
// (paper §II-B: the range comes from the recognition algorithm). A textured target stands in an
// empty room; the camera looks at one of its faces from distances 0.3..3.5 m, at angles 0..60
// degrees off the face's normal and a few heights; each view is rendered (sim::render_image) and
// given to recognition::estimate_pose. Prints, per distance and angle, the detection rate and the
// median position error of the target's centre. With --elevations, one table per elevation of the
// camera above the target (the detector model's steep-view factor, DetectorModel::elevation_*).
//
//   build/bin/detector_range [--image FILE] [--width M] [--depth M] [--height M] [--elevations 0,30,60]
#include "vsearch/core/cli.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/recognition/object_model.hpp"
#include "vsearch/recognition/pose.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/sim/target.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <vector>

using namespace vsearch;

int main(int argc, char** argv) {
  core::Cli cli("detector_range", "Measures the recognizer's detection rate against distance and angle on rendered views.");
  cli.option("image", VSEARCH_DATA_DIR "/images/box.png", "the object's face texture (and model image)")
      .option("width", "0.2", "the face's width (m)")
      .option("depth", "0.2", "the object's depth behind the face (m)")
      .option("height", "0.138", "the object's height (m)")
      .option("distances", "0.3,0.4,0.5,0.6,0.8,1.0,1.2,1.5,1.8,2.0,2.5,3.0,3.5", "camera distances (m)")
      .option("angles", "0,30,45,60", "angles off the face normal (degrees)")
      .option("heights", "0,0.25,0.5", "camera heights above the target's centre (m), pooled in each cell")
      .option("elevations", "", "instead of --heights: one table per angle down from the horizontal (degrees)")
      .option("json", "", "also write the table as JSON here");
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    const double w = cli.get_double("width"), dd = cli.get_double("depth"), h = cli.get_double("height");
    const recognition::Image face = recognition::load_image(cli.get("image"));
    sim::ImageCameraParams cam;  // 640 x 480, 33 degrees
    const double focal = 0.5 * cam.width / std::tan(0.5 * cam.h_fov_deg * M_PI / 180);
    recognition::ObjectModel model = recognition::build_planar_model(face, w, "object", focal, cam.height);
    model.size.z() = static_cast<float>(dd);
    sim::GreyTexture tex{face.width, face.height, face.data};
    sim::Scene scene = sim::Scene::from_json(nlohmann::json::parse(
        R"({"name": "range", "room": {"size": [12, 12, 3]}, "robot_start": {"x": 1, "y": 1},
            "objects": [{"type": "table", "name": "stand", "center": [6, 6], "size": [0.6, 0.6], "height": 0.9}]})"));
    sim::TargetPlacement t;
    t.center = {6, 6, 0.9 + h / 2};
    t.half_size = {w / 2, dd / 2, h / 2};
    t.yaw = 0;
    t.support = "stand/top";
    const std::uint32_t solid = sim::add_target(scene, t);
    std::printf("model: %zu features, rule range [%.3f, %.3f] m (focal %.0f px, %d px image side)\n",
                model.features.size(), model.rmin, model.rmax, focal, cam.height);
    const auto distances = core::parse_doubles(cli.get("distances"), "--distances");
    const auto angles = core::parse_doubles(cli.get("angles"), "--angles");
    // Cells pool views from several camera heights (--heights), or each elevation has its own
    // table (--elevations: the camera d away, that many degrees above the target, looking down).
    const std::vector<double> elevations =
        cli.has("elevations") ? core::parse_doubles(cli.get("elevations"), "--elevations") : std::vector<double>{NAN};
    const std::vector<double> fixed_heights = core::parse_doubles(cli.get("heights"), "--heights");
    nlohmann::json table = nlohmann::json::array();
    std::uint64_t view = 0;
    for (const double elevation : elevations) {
      if (!std::isnan(elevation)) std::printf("elevation %.0f deg (camera above the target, looking down)\n", elevation);
      std::printf("%8s", "d (m)");
      for (double a : angles) std::printf("  %3.0f deg: rate  err(cm)", a);
      std::printf("\n");
      for (double d : distances) {
        const std::vector<double> heights =
            std::isnan(elevation) ? fixed_heights : std::vector<double>{d * std::sin(elevation * M_PI / 180)};
        std::printf("%8.2f", d);
        for (double a : angles) {
          int found = 0, n = 0;
          std::vector<double> err;
          for (double dz : heights)
            for (double jitter : {-4.0, 0.0, 4.0}) {  // degrees of yaw about the nominal angle
              const double ang = (a + jitter) * M_PI / 180;
              // The face at local -y (yaw 0): its outward normal is -y; the camera stands along it.
              const Eigen::Vector3d n_out(std::sin(ang), -std::cos(ang), 0);
              const double horizontal = std::sqrt(std::max(0.0, d * d - dz * dz));
              const Eigen::Vector3d face_centre = t.center + Eigen::Vector3d(0, -dd / 2, 0);
              const Eigen::Vector3d eye = face_centre + horizontal * n_out + Eigen::Vector3d(0, 0, dz);
              const Eigen::Vector3d dir = (t.center - eye).normalized();
              const core::SensorConfiguration c{eye.x(), eye.y(), std::atan2(dir.y(), dir.x()), std::asin(dir.z())};
              const Eigen::Isometry3d pose = core::sensor_pose(c, eye.z());
              const sim::ImageFrame f = sim::render_image(scene, pose, cam, solid, &tex, ++view);
              recognition::Image img{f.camera.width, f.camera.height, "mono8", f.grey};
              const recognition::CameraIntrinsics k{f.camera.fx, f.camera.fy, f.camera.cx, f.camera.cy};
              const recognition::ObjectPose p = recognition::estimate_pose(model, img, f.depth, k);
              ++n;
              if (p.found) {
                ++found;
                const Eigen::Vector3d centre = pose * p.object_in_camera * (model.size / 2).cast<double>();
                err.push_back((centre - t.center).norm());
              }
            }
          std::sort(err.begin(), err.end());
          const double med = err.empty() ? NAN : err[err.size() / 2];
          std::printf("     %5.2f  %7.1f      ", static_cast<double>(found) / n, med * 100);
          table.push_back({{"distance_m", d}, {"angle_deg", a}, {"rate", static_cast<double>(found) / n},
                           {"elevation_deg", std::isnan(elevation) ? nlohmann::json(nullptr) : nlohmann::json(elevation)},
                           {"median_error_m", err.empty() ? nlohmann::json(nullptr) : nlohmann::json(med)}, {"views", n}});
        }
        std::printf("\n");
        std::fflush(stdout);
      }
    }
    if (cli.has("json")) {
      std::FILE* out = std::fopen(cli.get("json").c_str(), "w");
      if (!out) throw std::runtime_error("cannot write " + cli.get("json"));
      std::fputs(table.dump(2).c_str(), out);
      std::fclose(out);
    }
  } catch (const std::exception& e) {
    std::cerr << "detector_range: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
