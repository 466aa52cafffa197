// Collision of the robot's body with the ground truth: the body is the upright box of its
// walking footprint, tested against the scene's solids (exactly, by 2D geometry and a height
// interval) or against the occupied voxels of a .bt truth. Walks check every pose sample.
#pragma once

#include "vsearch/sim/scene.hpp"

#include <Eigen/Core>

#include <optional>
#include <string>

namespace vsearch::sim {

// Where the body meets the scene.
struct Contact {
  // A point in both the body and the solid (its overlap's middle height); for a .bt truth, the
  // centre of the occupied voxel met.
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  std::string solid;  // the solid's name (Solid::name); "" for a .bt truth
};

// The robot's body: the box of its walking footprint centred on (x, y), half_length along the
// body's x (the yaw direction) and half_width across, from z_min to z_max (world z; take z_min
// about 0.05 above the floor so that the floor itself is not a collision).
//
// JSON scenes: exact. A solid meets the body when its footprint (a box's rectangle turned by its
// yaw, a cylinder's circle) meets the body's rectangle (closed sets: touching counts) and its
// height interval meets [z_min, z_max]. The room's walls are solids just outside the interior,
// the floor a slab just below it: standing in the room is free, touching a wall is a contact.
// The first contact in the order of Scene::solids() is returned. O(solids), no allocation
// unless there is a contact.
//
// .bt truth: the voxels (at the tree's resolution) whose cubes meet the body's box (faces that
// only touch do not count) are looked up; one with occupancy > 0.5 is a contact. Unknown space
// is free.
//
// Returns nullopt when the body meets nothing.
std::optional<Contact> body_collision(const Scene& scene, double x, double y, double yaw, double half_length,
                                      double half_width, double z_min, double z_max);

}  // namespace vsearch::sim
