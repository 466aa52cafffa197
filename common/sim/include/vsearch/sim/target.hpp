// The target of a search mission in the simulator (paper §III-H): a textured box standing on a
// support surface of the scene (floor, table top, shelf board, top of a box), placed from a seed
// so that an experiment can repeat the same placements, and added to the scene's solids so that
// depth, collisions and the observable voxels see it like any other solid.
#pragma once

#include "vsearch/sim/scene.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::sim {

// An upright box: centre, half extents along its own x, y, z, turned by yaw about z.
struct TargetPlacement {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  std::string support;  // name of the solid it stands on ("room/floor", "table1/top", ...)
};

// A horizontal surface a target can stand on: the top face of a box solid (any yaw), at height
// top_z, with the box's centre, half extents and yaw (its top is the rectangle half.x x half.y).
struct Support {
  std::uint32_t solid = 0;  // index into scene.solids()
  double top_z = 0.0;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d half = Eigen::Vector2d::Zero();
  double yaw = 0.0;
};

// The scene's supports: top faces of box solids (room/floor included, other room solids and
// cylinders excluded) whose top lies within [z_min, z_max] above the floor (bounds_min().z),
// 1e-9 m tolerance (a 1.8 m shelf's top board is in the default range). Tops too small for a
// target, or covered by other solids (table legs' tops), are listed too: place_target sorts
// them out. In solids() order; empty for .bt scenes (no solids).
std::vector<Support> supports(const Scene& scene, double z_min = 0.0, double z_max = 1.8);

// A placement for a target of the given full size (x, y, z; x, y its footprint) drawn from seed:
// a support chosen uniformly among those whose top can hold the footprint (with 2 cm to spare on
// each side at the drawn yaw), a uniform position on it and a uniform yaw, accepted when the
// target's box grown by clearance (sides and above, not below) holds no point of another solid
// (checked with scene.occupied on a grid of at most 2 cm spacing) and lies inside the scene's
// bounds. Up to 1000 draws; std::nullopt when none is accepted. Same scene, size and seed: same
// placement. Throws std::invalid_argument for a size not finite > 0 or clearance not finite >= 0.
// Each draw takes, from the generator: the yaw, uniform in [-pi, pi); the support, uniform
// among those that hold the footprint at that yaw (supports() with the default height range);
// the position, uniform over the part of that support's top where the footprint keeps its
// 2 cm; uniform numbers are the generator's top 53 bits, so placements do not depend on the
// standard library. The returned center.z is the support's top_z + size.z / 2.
// A .bt truth has no solids to stand on: its supports are the ground model's surfaces (top faces
// of occupied voxels with free space above, 0 to 1.8 m above the floor there); a draw takes one
// uniformly, a position in its cell and a yaw, and is accepted where every column under the
// footprint holds a surface within one voxel of it, the box is clear and inside the bounds;
// support is "floor" or "surface H m above the floor".
std::optional<TargetPlacement> place_target(const Scene& scene, const Eigen::Vector3d& size, std::uint64_t seed,
                                            double clearance = 0.05);

// The scene with the target added as a box solid named "target" (last in solids()); the scene's
// ray casts, occupied() and solids_in_cone() include it. Returns its index in solids().
// Scene::add_solid's exceptions (half sizes not > 0).
std::uint32_t add_target(Scene& scene, const TargetPlacement& t);

}  // namespace vsearch::sim
