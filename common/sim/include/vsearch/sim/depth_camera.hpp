// The simulated stereo head's depth: a pinhole depth image rendered by ray casting the scene
// at a sensor pose, with stereo-like noise (sigma = noise_k * depth^2 along the ray) and a few
// spurious points (mismatches) that a speckle filter mostly removes, turned into a world-frame cloud.
#pragma once

#include "vsearch/sim/scene.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace vsearch::sim {

struct DepthCameraParams {
  int width = 320;
  int height = 240;
  double h_fov_deg = 33.0;         // horizontal field of view (HRP-2's stereo head, paper §II-C)
  double v_fov_deg = 0.0;          // 0: from the aspect ratio with square pixels
  double min_range = 0.3;          // closer than this: no depth
  double max_range = 6.0;          // farther: no depth (ray cut there, free space)
  double noise_k = 0.001;          // depth noise sigma = noise_k * d^2 (metres)
  double outlier_fraction = 0.0005;  // share of pixels with a spurious depth
  // The stereo pipeline's speckle filter (as OpenCV's filterSpeckles after block matching): a pixel
  // whose depth agrees (within speckle_tolerance of it) with fewer than speckle_min_neighbors of
  // its 8 neighbours has no depth. Lone mismatches go; surfaces, edges and thin poles (two
  // neighbours along them) stay. speckle_min_neighbors 0: no filter.
  int speckle_min_neighbors = 2;
  double speckle_tolerance = 0.05;
  std::uint64_t seed = 1;
};

// Intrinsics of the pinhole the params describe: fx = (width / 2) / tan(h_fov / 2), fy = fx when
// v_fov_deg is 0; pixel (u, v) has its centre at integer coordinates, cx = (width - 1) / 2,
// cy = (height - 1) / 2, and its ray is ((u - cx) / fx, (v - cy) / fy, 1) in the optical frame.
struct Pinhole {
  double fx, fy, cx, cy;
  int width, height;
};
Pinhole pinhole(const DepthCameraParams& p);

struct DepthFrame {
  Eigen::Isometry3d sensor_pose = Eigen::Isometry3d::Identity();  // world from optical
  Pinhole camera{};
  std::vector<float> depth;             // per pixel, along the optical axis (z), 0 = none
  std::vector<Eigen::Vector3f> points;  // world frame, pixels with depth
  std::vector<Eigen::Vector3f> free_ends;  // world frame, ends at max_range of rays that hit nothing
};

// For the renderers, culling per image tile: appends to out the solids a tile of pixels
// [u0, u1] x [v0, v1] (inclusive) may see, those meeting the cone about the tile's centre ray
// through its corner pixels (Scene::solids_in_cone). Nothing for .bt scenes (no solids).
void tile_solids(const Scene& scene, const Eigen::Isometry3d& sensor_pose, const Pinhole& cam, int u0, int v0, int u1,
                 int v1, double max_range, std::vector<std::uint32_t>& out);

// Renders one frame. noise and outliers are drawn from a generator seeded with
// params.seed ^ (view_id * odd constant), so a view renders the same every time.
// depth[v * width + u]. Throws std::invalid_argument for nonsensical params.
DepthFrame render_depth(const Scene& scene, const Eigen::Isometry3d& sensor_pose,
                        const DepthCameraParams& params, std::uint64_t view_id = 0);

}  // namespace vsearch::sim
