// The simulated stereo head's left camera image: a grey image rendered by ray casting the scene,
// every surface textured so that SIFT finds features as it would in a furnished room (procedural
// clutter, deterministic per solid), the target's four vertical faces carrying the object's real
// texture (an image such as shared/data/images/box.png), Lambert shading under a light at the
// camera, sensor noise; with the depth along the optical axis of every pixel (the stereo depth
// the recognizer positions its features with).
#pragma once

#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <vector>

namespace vsearch::sim {

// mono8, rows top to bottom, width * height bytes.
struct GreyTexture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> grey;
};

struct ImageCameraParams {
  int width = 640;              // the head's cameras are 640 x 480; the depth camera is subsampled
  int height = 480;
  double h_fov_deg = 33.0;
  double v_fov_deg = 0.0;       // 0: from the aspect ratio with square pixels
  double min_range = 0.3;       // no depth nearer (the pixel still has its colour)
  double max_range = 6.0;       // no depth farther
  double noise_grey = 2.0;      // sigma of the additive grey-level noise
  double depth_noise_k = 0.001; // depth sigma = k * d^2, as DepthCameraParams::noise_k
  std::uint64_t seed = 1;
};

struct ImageFrame {
  Eigen::Isometry3d sensor_pose = Eigen::Isometry3d::Identity();  // world from optical (z forward, x right, y down)
  Pinhole camera{};
  std::vector<std::uint8_t> grey;  // width * height
  std::vector<float> depth;        // per pixel along z, 0 = none (nothing within [min_range, max_range])
};

// Rendering (pinhole as pinhole() gives for width, height and the fields of view; one ray per
// pixel, culled per 16 x 16 tile with Scene::solids_in_cone, hits by Scene::raycast_hit):
//   grey = albedo * (0.3 + 0.7 |cos(normal, ray)|) + N(0, noise_grey), rounded, clamped to
//   [0, 255]; a pixel whose ray meets nothing within max_range is 40 (+ noise).
//   albedo of the target's vertical faces: the texture, by a mip pyramid sampled trilinearly
//   along the major axis of the pixel's footprint on the face (up to 8 taps, anisotropic).
//   albedo elsewhere (clutter): a grey per (solid, face) plus, at cells of 30, 10 and 3 cm on
//   the face's own coordinates (a box face's local axes, a cylinder's arc length and height, a
//   voxel's world axes), a rectangle of random grey in 70 % of the cells, from a hash of
//   (solid, face, scale, cell): fixed on the surface, the same from every pose, its edges
//   box-filtered over the pixel's footprint.
//   depth = distance along the ray * cos(ray, optical axis) + N(0, depth_noise_k * depth^2),
//   where the distance is within [min_range, max_range], else 0.
// The noise is drawn in pixel order (for each pixel the grey's draw, then the depth's when it has
// one) from std::mt19937_64(params.seed ^ (view_id * 0x9E3779B97F4A7C15)), as the depth camera.
//
// Renders one view. target_solid: index in scene.solids() of the target (add_target), or
// std::nullopt; its four vertical faces show target_texture (not empty when target_solid is set),
// mapped upright and unmirrored as seen from outside the face: the texture's left edge at the
// face's left as seen from outside, its top row at the top of the face, stretched over the face.
// The texture is filtered for its footprint on the pixel (no aliasing when minified). Other
// surfaces, and the target's top and bottom, get the procedural clutter. Noise comes from a
// generator seeded with params.seed ^ f(view_id): a view renders the same every time.
// Throws std::invalid_argument for nonsensical params, a target_solid out of range or without
// texture, or a texture whose size does not match its data (or is empty), a target_solid that
// is not a box. A texture without target_solid is checked and otherwise unused.
ImageFrame render_image(const Scene& scene, const Eigen::Isometry3d& sensor_pose, const ImageCameraParams& params,
                        std::optional<std::uint32_t> target_solid, const GreyTexture* target_texture,
                        std::uint64_t view_id = 0);

}  // namespace vsearch::sim
