// build/bin/vsearch_pose_bench: the measurements behind pose.hpp's kDefaultPoseMethod and
// pose.cpp's pose_likelihood constants, on synthetic views of the box model (box.png, 0.20 m wide)
// rendered as common/recognition/test/synthetic_view.hpp does (640 x 480, 33 deg fov).
//   sweep    frontal distance sweep and yaw sweeps: where detection stops working, both methods
//   compare  random poses per distance and depth noise level: success rate and median errors
//   false    images without the box: the most RANSAC inliers a false detection reaches
// Prints tables; asserts nothing. Success: found, translation error < 2 cm, rotation error < 3 deg.
#include "vsearch/recognition/detect.hpp"
#include "vsearch/recognition/object_model.hpp"
#include "vsearch/recognition/pose.hpp"

#include "synthetic_view.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace vr = vsearch::recognition;
namespace sy = vsearch::recognition::synth;

namespace {

constexpr double kBoxWidthM = 0.20;
constexpr double kDeg = M_PI / 180.0;
constexpr double kMaxTransErrM = 0.02;
constexpr double kMaxRotErrDeg = 3.0;
constexpr double kGrossTransErrM = 0.05;
constexpr double kGrossRotErrDeg = 15.0;

const char* name(vr::PoseMethod m) { return m == vr::PoseMethod::kRigid3D ? "rigid3d" : "pnp"; }

struct Ctx {
  std::string data;
  vr::Image face;
  vr::ObjectModel model;
  sy::Camera cam;
};

struct Outcome {
  vr::ObjectPose pose;
  double terr = 0, rerr = 0;
  bool ok = false;
  double ms = 0;
};

Outcome run(const Ctx& c, const sy::View& v, vr::PoseMethod m, int min_inliers = 12) {
  vr::PoseParams p;
  p.method = m;
  p.match.min_inliers = min_inliers;
  const auto t0 = std::chrono::steady_clock::now();
  Outcome o;
  o.pose = vr::estimate_pose(c.model, v.image, v.depth, c.cam.intrinsics(), p);
  o.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  o.terr = sy::translation_error_m(o.pose.object_in_camera, v.truth);
  o.rerr = sy::rotation_error_deg(o.pose.object_in_camera, v.truth);
  o.ok = o.pose.found && o.terr < kMaxTransErrM && o.rerr < kMaxRotErrDeg;
  return o;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void print_row(const char* label, double x, const Outcome& o) {
  std::printf("%-8s %6.2f  found %d ok %d  matches %4d positioned %4d inliers %4d  terr %8.4f m  rerr %7.2f deg  rms %.4f  L %.4f  %.0f ms\n",
              label, x, o.pose.found, o.ok, o.pose.matches, o.pose.positioned, o.pose.inliers, o.terr, o.rerr,
              o.pose.rms_m, o.pose.likelihood, o.ms);
}

void sweep(const Ctx& c) {
  const double w = c.model.size.x(), h = c.model.size.y();
  sy::Noise noise;  // k = 0.001, no outliers
  std::printf("== frontal distance sweep (k = 0.001) ==\n");
  for (double d = 0.40; d <= 6.01; d += 0.25) {
    const sy::View v = sy::render(c.face, kBoxWidthM, sy::face_pose(w, h, d, 0), noise, 11u + static_cast<unsigned>(d * 100), c.cam);
    for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) print_row(name(m), d, run(c, v, m));
  }
  for (double d : {1.0, 2.0}) {
    std::printf("== yaw sweep at %.1f m (k = 0.001) ==\n", d);
    for (double yaw = 0; yaw <= 80.1; yaw += 5) {
      const sy::View v = sy::render(c.face, kBoxWidthM, sy::face_pose(w, h, d, yaw * kDeg), noise,
                                    23u + static_cast<unsigned>(yaw), c.cam);
      for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) print_row(name(m), yaw, run(c, v, m));
    }
  }
}

void compare(const Ctx& c, int poses, bool verbose) {
  const double w = c.model.size.x(), h = c.model.size.y();
  struct Level {
    const char* label;
    double k, outliers;
  };
  const Level levels[] = {{"k=0.001", 0.001, 0.0}, {"k=0.005", 0.005, 0.0}, {"k=0.001+10%out", 0.001, 0.1},
                          {"k=0.005+10%out", 0.005, 0.1}};
  const double dists[] = {0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  std::printf("== random poses: %d per distance, yaw U(-50, 50) deg, pitch U(-10, 10) deg, centre offset within view ==\n", poses);
  std::printf("success: found, t error < 2 cm, r error < 3 deg; medians over the found; wrong: found, not success;\n"
              "gross: found with t error > 5 cm or r error > 15 deg\n");
  std::printf("%-16s %5s | %-8s %7s %7s %8s %8s %5s %5s | %-8s %7s %7s %8s %8s %5s %5s\n", "noise", "dist", "method",
              "success", "found", "med_t_cm", "med_r_dg", "wrong", "gross", "method", "success", "found", "med_t_cm",
              "med_r_dg", "wrong", "gross");
  std::map<int, std::pair<int, int>> total;  // method -> (ok, n)
  std::map<int, double> total_ms;
  for (const Level& lv : levels) {
    for (double d : dists) {
      std::mt19937 rng(static_cast<unsigned>(d * 1000) + static_cast<unsigned>(lv.k * 1e6) + (lv.outliers > 0 ? 7u : 0u));
      std::uniform_real_distribution<double> yaw(-50, 50), pitch(-10, 10), u01(-1, 1);
      // Keep the face's centre such that the face (its half diagonal) stays in view.
      const double half_view_x = d * c.cam.cx / c.cam.f, half_view_y = d * c.cam.cy / c.cam.f;
      const double r = 0.5 * std::hypot(w, h);
      const double mx = std::max(0.0, half_view_x - r), my = std::max(0.0, half_view_y - r);
      std::vector<sy::View> views;
      std::vector<std::array<double, 4>> truth;  // yaw, pitch (deg), x, y offset (m)
      for (int i = 0; i < poses; ++i) {
        sy::Noise n;
        n.depth_k = lv.k;
        n.outlier_fraction = lv.outliers;
        const double ya = yaw(rng) * kDeg, pa = pitch(rng) * kDeg, xo = u01(rng) * mx, yo = u01(rng) * my;
        truth.push_back({ya / kDeg, pa / kDeg, xo, yo});
        views.push_back(sy::render(c.face, kBoxWidthM, sy::face_pose(w, h, d, ya, pa, xo, yo), n,
                                   static_cast<unsigned>(rng()), c.cam));
      }
      std::printf("%-16s %5.2f", lv.label, d);
      std::string all_notes;
      for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
        int ok = 0, found = 0, wrong = 0, gross = 0;
        std::vector<double> te, re;
        std::string notes;
        for (std::size_t vi = 0; vi < views.size(); ++vi) {
          const sy::View& v = views[vi];
          const Outcome o = run(c, v, m);
          if (verbose && o.pose.found && !o.ok) {
            char buf[256];
            std::snprintf(buf, sizeof buf, "    %s %.2f m yaw %6.1f pitch %5.1f: terr %.3f m rerr %.2f deg inliers %d L %.4f\n",
                          name(m), d, truth[vi][0], truth[vi][1], o.terr, o.rerr, o.pose.inliers, o.pose.likelihood);
            notes += buf;
          }
          total_ms[static_cast<int>(m)] += o.ms;
          ok += o.ok;
          found += o.pose.found;
          if (o.pose.found) {
            te.push_back(o.terr * 100);
            re.push_back(o.rerr);
            wrong += !o.ok;
            gross += o.terr > kGrossTransErrM || o.rerr > kGrossRotErrDeg;
          }
        }
        all_notes += notes;
        total[static_cast<int>(m)].first += ok;
        total[static_cast<int>(m)].second += poses;
        std::printf(" | %-8s %6.0f%% %6.0f%% %8.2f %8.2f %5d %5d", name(m), 100.0 * ok / poses, 100.0 * found / poses,
                    median(te), median(re), wrong, gross);
      }
      std::printf("\n%s", all_notes.c_str());
      std::fflush(stdout);
    }
  }
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    const auto& t = total[static_cast<int>(m)];
    std::printf("overall %-8s success %d / %d = %.1f%%, mean %.0f ms per call\n", name(m), t.first, t.second,
                100.0 * t.first / t.second, total_ms[static_cast<int>(m)] / t.second);
  }
}

// Depth maps for an image without the object: a frontal plane, a tilted plane, random boxes.
std::vector<std::pair<const char*, std::vector<float>>> fake_depths(int w, int h, unsigned seed) {
  std::vector<std::pair<const char*, std::vector<float>>> out;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  std::vector<float> plane(n), tilted(n);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
      plane[i] = static_cast<float>(1.0 + 0.001 * noise(rng));
      const double d = 1.2 + 0.002 * (x - w / 2.0) + 0.001 * (y - h / 2.0);
      tilted[i] = static_cast<float>(d + 0.001 * d * d * noise(rng));
    }
  }
  cv::Mat boxes(h, w, CV_32F, cv::Scalar(2.5));
  std::uniform_real_distribution<double> dd(0.5, 3.0);
  std::uniform_int_distribution<int> px(-40, w), py(-40, h), len(10, 160);
  for (int k = 0; k < 60; ++k) cv::rectangle(boxes, cv::Rect(px(rng), py(rng), len(rng), len(rng)), cv::Scalar(dd(rng)), cv::FILLED);
  std::vector<float> bx(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = boxes.at<float>(static_cast<int>(i / static_cast<std::size_t>(w)), static_cast<int>(i % static_cast<std::size_t>(w)));
    bx[i] = static_cast<float>(d + 0.001 * d * d * noise(rng));
  }
  out.emplace_back("plane1m", std::move(plane));
  out.emplace_back("tilted", std::move(tilted));
  out.emplace_back("boxes", std::move(bx));
  return out;
}

void false_positives(const Ctx& c, int clutter_images) {
  std::vector<std::pair<std::string, vr::Image>> images;
  // The real scene: the box found by detect_planar, then the strips beside it and the scene with
  // the box's outline (grown by 8 px) filled with the scene's mean grey.
  const vr::Image scene = vr::load_image(c.data + "/images/box_in_scene.png");
  const vr::PlanarDetection det = vr::detect_planar(c.model, scene);
  if (det.found) {
    double minx = 1e9, maxx = -1e9, miny = 1e9, maxy = -1e9;
    std::vector<cv::Point> poly;
    const Eigen::Vector2d centre = (det.corners[0] + det.corners[1] + det.corners[2] + det.corners[3]) / 4;
    for (const auto& q : det.corners) {
      minx = std::min(minx, q.x());
      maxx = std::max(maxx, q.x());
      miny = std::min(miny, q.y());
      maxy = std::max(maxy, q.y());
      const Eigen::Vector2d g = q + 8.0 * (q - centre).normalized();
      poly.emplace_back(static_cast<int>(std::lround(g.x())), static_cast<int>(std::lround(g.y())));
    }
    const cv::Mat sm = sy::as_mat(scene);
    const int lx = std::max(0, static_cast<int>(minx) - 5), rx = std::min(scene.width, static_cast<int>(maxx) + 5);
    const int ty = std::max(0, static_cast<int>(miny) - 5), by = std::min(scene.height, static_cast<int>(maxy) + 5);
    const cv::Rect strips[] = {{0, 0, lx, scene.height}, {rx, 0, scene.width - rx, scene.height},
                               {0, 0, scene.width, ty}, {0, by, scene.width, scene.height - by}};
    for (const cv::Rect& r : strips) {
      if (r.width >= 64 && r.height >= 64) {
        images.emplace_back("scene_strip_" + std::to_string(r.x) + "_" + std::to_string(r.y) + "_" +
                                std::to_string(r.width) + "x" + std::to_string(r.height),
                            sy::to_image(sm(r).clone()));
      }
    }
    cv::Mat blank = sm.clone();
    cv::fillConvexPoly(blank, poly, cv::mean(sm));
    images.emplace_back("scene_blanked", sy::to_image(blank));
    // More real-image negatives: the blanked scene scaled, rotated by multiples of 90 degrees and
    // mirrored.
    for (double scale : {0.8, 1.25, 1.6}) {
      cv::Mat sc;
      cv::resize(blank, sc, cv::Size(), scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
      for (int rot = 0; rot < 4; ++rot) {
        for (int mirror = 0; mirror < 2; ++mirror) {
          cv::Mat r = sc.clone();
          if (rot > 0) cv::rotate(sc, r, rot == 1 ? cv::ROTATE_90_CLOCKWISE : rot == 2 ? cv::ROTATE_180 : cv::ROTATE_90_COUNTERCLOCKWISE);
          if (mirror) cv::flip(r, r, 1);
          char label[64];
          std::snprintf(label, sizeof label, "scene_blanked_x%.2f_rot%d%s", scale, rot * 90, mirror ? "_mirror" : "");
          images.emplace_back(label, sy::to_image(r));
        }
      }
    }
  } else {
    std::printf("warning: box not detected in box_in_scene.png; scene crops skipped\n");
  }
  for (int i = 0; i < clutter_images; ++i) {
    images.emplace_back("clutter_" + std::to_string(i), sy::to_image(sy::clutter(640, 480, 5000u + static_cast<unsigned>(i))));
  }
  std::printf("== false positives: %zu images without the box x 3 depth maps x 2 methods (min_inliers = 4) ==\n",
              images.size());
  std::map<int, std::map<int, int>> hist;  // method -> inliers -> count
  std::map<int, int> max_in, max_in_plausible;
  std::map<int, std::string> max_where;
  int calls = 0;
  for (std::size_t k = 0; k < images.size(); ++k) {
    const vr::Image& img = images[k].second;
    vr::CameraIntrinsics K{c.cam.f, c.cam.f, (img.width - 1) / 2.0, (img.height - 1) / 2.0};
    for (auto& [dname, depth] : fake_depths(img.width, img.height, 900u + static_cast<unsigned>(k))) {
      for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
        vr::PoseParams p;
        p.method = m;
        p.match.min_inliers = 4;
        const vr::ObjectPose o = vr::estimate_pose(c.model, img, depth, K, p);
        ++calls;
        const int mi = static_cast<int>(m);
        ++hist[mi][o.inliers];
        if (o.inliers > max_in[mi]) {
          max_in[mi] = o.inliers;
          max_where[mi] = images[k].first + "/" + dname + " (matches " + std::to_string(o.matches) + ", positioned " +
                          std::to_string(o.positioned) + ")";
        }
        if (o.found) max_in_plausible[mi] = std::max(max_in_plausible[mi], o.inliers);
      }
    }
  }
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    const int mi = static_cast<int>(m);
    std::printf("%-8s max inliers %d at %s; max among those passing every other check %d; histogram:", name(m),
                max_in[mi], max_where[mi].c_str(), max_in_plausible[mi]);
    for (const auto& [n, cnt] : hist[mi]) std::printf(" %d:%d", n, cnt);
    std::printf("\n");
  }
  std::printf("(%d calls)\n", calls);
  // The true detection, for comparison: box_in_scene itself with a plane depth.
  const auto depths = fake_depths(scene.width, scene.height, 1u);
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    vr::PoseParams p;
    p.method = m;
    const vr::ObjectPose o = vr::estimate_pose(c.model, scene, depths[0].second,
                                               {c.cam.f, c.cam.f, (scene.width - 1) / 2.0, (scene.height - 1) / 2.0}, p);
    std::printf("box_in_scene (plane depth, not the box's real geometry) %-8s matches %d inliers %d found %d\n", name(m),
                o.matches, o.inliers, o.found);
  }
}

int usage(int rc) {
  std::printf(
      "usage: vsearch_pose_bench [sweep|compare|false|all] [--poses N] [--clutter N] [--data DIR] [--verbose]\n"
      "  sweep    where detection stops working (distance, yaw), both methods\n"
      "  compare  N random poses (default 20) per distance 0.5..3 m and depth noise level, both methods\n"
      "  false    most RANSAC inliers of false detections in N clutter images (default 40) and the real scene\n"
      "  --data   the shared data folder with images/box.png (default %s)\n"
      "  --verbose  compare: also list every found pose that misses 2 cm / 3 deg\n",
      VSEARCH_DATA_DIR);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  std::string what = "all";
  int poses = 20, clutter = 40;
  bool verbose = false;
  Ctx c;
  c.data = VSEARCH_DATA_DIR;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return usage(0);
    if (a == "--verbose") {
      verbose = true;
      continue;
    }
    if ((a == "--poses" || a == "--clutter" || a == "--data") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (a == "--data") {
        c.data = v;
      } else {
        (a == "--poses" ? poses : clutter) = std::max(1, std::atoi(v.c_str()));
      }
    } else if (a == "sweep" || a == "compare" || a == "false" || a == "all") {
      what = a;
    } else {
      std::fprintf(stderr, "vsearch_pose_bench: unknown argument '%s'\n", a.c_str());
      return usage(2);
    }
  }
  try {
    c.face = vr::load_image(c.data + "/images/box.png");
    c.model = vr::build_planar_model(c.face, kBoxWidthM, "box", c.cam.f, c.cam.height);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vsearch_pose_bench: %s\n", e.what());
    return 2;
  }
  std::printf("box model: %zu features, size %.3f x %.3f m, rmin %.2f m, rmax %.2f m, camera f %.1f px\n",
              c.model.features.size(), c.model.size.x(), c.model.size.y(), c.model.rmin, c.model.rmax, c.cam.f);
  if (what == "sweep" || what == "all") sweep(c);
  if (what == "compare" || what == "all") compare(c, poses, verbose);
  if (what == "false" || what == "all") false_positives(c, clutter);
  return 0;
}
