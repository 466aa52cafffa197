// The simulated stereo head: one ray per pixel against the scene, culled per image tile, then
// stereo-like noise and outliers from a per-view generator (see depth_camera.hpp).
#include "vsearch/sim/depth_camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>

namespace vsearch::sim {
namespace {

constexpr int kTile = 16;
constexpr std::uint64_t kViewMix = 0x9E3779B97F4A7C15ULL;  // odd: distinct view ids, distinct seeds

void check(const DepthCameraParams& p) {
  auto bad = [](const char* what) { throw std::invalid_argument(std::string("DepthCameraParams: ") + what); };
  if (p.width <= 0 || p.height <= 0) bad("width and height must be positive");
  if (!(p.h_fov_deg > 0.0 && p.h_fov_deg < 180.0)) bad("h_fov_deg must be in (0, 180)");
  if (!(p.v_fov_deg == 0.0 || (p.v_fov_deg > 0.0 && p.v_fov_deg < 180.0))) bad("v_fov_deg must be 0 or in (0, 180)");
  if (!(p.min_range >= 0.0) || !(p.max_range > p.min_range) || !std::isfinite(p.max_range)) {
    bad("need 0 <= min_range < max_range < inf");
  }
  if (!(p.noise_k >= 0.0) || !std::isfinite(p.noise_k)) bad("noise_k must be >= 0");
  if (!(p.outlier_fraction >= 0.0 && p.outlier_fraction <= 1.0)) bad("outlier_fraction must be in [0, 1]");
  if (p.speckle_min_neighbors < 0 || p.speckle_min_neighbors > 8) bad("speckle_min_neighbors must be in [0, 8]");
  if (!(p.speckle_tolerance >= 0.0 && p.speckle_tolerance <= 1.0)) bad("speckle_tolerance must be in [0, 1]");
}

}  // namespace

Pinhole pinhole(const DepthCameraParams& p) {
  constexpr double kDeg = M_PI / 180.0;
  Pinhole c{};
  c.width = p.width;
  c.height = p.height;
  c.fx = 0.5 * p.width / std::tan(0.5 * p.h_fov_deg * kDeg);
  c.fy = p.v_fov_deg > 0.0 ? 0.5 * p.height / std::tan(0.5 * p.v_fov_deg * kDeg) : c.fx;
  c.cx = 0.5 * (p.width - 1);
  c.cy = 0.5 * (p.height - 1);
  return c;
}

void tile_solids(const Scene& scene, const Eigen::Isometry3d& sensor_pose, const Pinhole& cam, int u0, int v0, int u1,
                 int v1, double max_range, std::vector<std::uint32_t>& out) {
  if (scene.solids().empty()) return;
  const Eigen::Matrix3d rot = sensor_pose.linear();
  auto optical = [&](double u, double v) { return Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0); };
  // The cone about the tile's centre ray through its corner pixels holds all its rays.
  const Eigen::Vector3d axis = (rot * optical(0.5 * (u0 + u1), 0.5 * (v0 + v1))).normalized();
  double half = 0.0;
  for (const auto& uv : {std::pair<int, int>{u0, v0}, {u1, v0}, {u0, v1}, {u1, v1}}) {
    const Eigen::Vector3d d = (rot * optical(uv.first, uv.second)).normalized();
    half = std::max(half, std::acos(std::clamp(d.dot(axis), -1.0, 1.0)));
  }
  scene.solids_in_cone(sensor_pose.translation(), axis, half, max_range, out);
}

DepthFrame render_depth(const Scene& scene, const Eigen::Isometry3d& sensor_pose,
                        const DepthCameraParams& params, std::uint64_t view_id) {
  check(params);
  DepthFrame f;
  f.sensor_pose = sensor_pose;
  f.camera = pinhole(params);
  const Pinhole& cam = f.camera;
  const int w = cam.width, h = cam.height;
  f.depth.assign(static_cast<std::size_t>(w) * h, 0.0f);

  const Eigen::Matrix3d rot = sensor_pose.linear();
  const Eigen::Vector3d origin = sensor_pose.translation();
  auto optical = [&](double u, double v) { return Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0); };

  // Pass 1: exact distances along each pixel's unit ray (NaN: nothing within max_range,
  // negative: a hit closer than min_range).
  std::vector<double> dist(f.depth.size());
  std::vector<std::uint32_t> candidates;
  for (int v0 = 0; v0 < h; v0 += kTile) {
    for (int u0 = 0; u0 < w; u0 += kTile) {
      const int u1 = std::min(w, u0 + kTile) - 1, v1 = std::min(h, v0 + kTile) - 1;
      candidates.clear();
      tile_solids(scene, sensor_pose, cam, u0, v0, u1, v1, params.max_range, candidates);
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          const Eigen::Vector3d d = (rot * optical(u, v)).normalized();
          const std::optional<double> t = scene.raycast_among(origin, d, params.max_range, candidates);
          double& out = dist[static_cast<std::size_t>(v) * w + u];
          if (!t) {
            out = std::numeric_limits<double>::quiet_NaN();
          } else {
            out = *t < params.min_range ? -1.0 : *t;
          }
        }
      }
    }
  }

  // Pass 2, in pixel order: noise, outliers (the generator's draws in pixel order).
  std::mt19937_64 rng(params.seed ^ (view_id * kViewMix));
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const double t = dist[i];
      if (std::isnan(t) || t < 0.0) continue;
      const double depth = t / optical(u, v).norm();
      double noisy = depth;
      if (params.outlier_fraction > 0.0 && uni(rng) < params.outlier_fraction) {
        const double lo = std::min(params.min_range, depth);
        noisy = lo + (depth - lo) * uni(rng);
      } else if (params.noise_k > 0.0) {
        noisy = depth + params.noise_k * depth * depth * gauss(rng);
      }
      if (noisy > 0.0) f.depth[i] = static_cast<float>(noisy);
    }
  }
  // Pass 3: the speckle filter, then the points and the free ends.
  std::vector<std::uint8_t> keep(f.depth.size(), 1);
  if (params.speckle_min_neighbors > 0)
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        const float z = f.depth[i];
        if (!(z > 0.0f)) continue;
        int agree = 0;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            if ((!du && !dv) || u + du < 0 || v + dv < 0 || u + du >= w || v + dv >= h) continue;
            const float n = f.depth[static_cast<std::size_t>(v + dv) * w + (u + du)];
            agree += n > 0.0f && std::abs(n - z) <= params.speckle_tolerance * z;
          }
        keep[i] = agree >= params.speckle_min_neighbors;
      }
  f.points.reserve(f.depth.size());
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const Eigen::Vector3d dopt = optical(u, v);
      const double norm = dopt.norm();
      const Eigen::Vector3d d = rot * (dopt / norm);
      if (std::isnan(dist[i])) {
        f.free_ends.push_back((origin + params.max_range * d).cast<float>());
        continue;
      }
      if (!(f.depth[i] > 0.0f)) continue;
      if (!keep[i]) {
        f.depth[i] = 0.0f;
        continue;
      }
      f.points.push_back((origin + (f.depth[i] * norm) * d).cast<float>());
    }
  }
  return f;
}

}  // namespace vsearch::sim
