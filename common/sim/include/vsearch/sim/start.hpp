// Where the robot starts: a start given by the user is checked against the body box, and for a
// .bt truth without one a start is chosen where the whole body fits, on the largest connected
// floor (the floor found by the scene's ground model).
#pragma once

#include "vsearch/core/robot_description.hpp"
#include "vsearch/sim/collision.hpp"
#include "vsearch/sim/scene.hpp"

#include <optional>

namespace vsearch::sim {

// The body box at a pose: the footprint turned by yaw, from max(body_z_min, the robot's
// step_max) above the floor under it (Scene::floor_under; the robot steps over what is lower)
// to the robot's body height above that. What it meets first, if anything.
std::optional<Contact> body_contact(const Scene& scene, const core::RobotDescription& robot, double x, double y,
                                    double yaw, double body_z_min = 0.05);

struct StartChoice {
  RobotStart start;
  std::size_t floor_cells = 0;  // cells of the connected free floor it stands on
  double clearance = 0.0;       // metres from the start to the nearest cell where the body does not fit (capped at 1 m)
};

// JSON scenes: their own robot_start. A .bt truth: the cells of the ground model's floor
// (region 0) that the scan mapped (two of the voxels 0.5, 1.0 and 1.4 m above the floor known
// free, when the tree holds free space) where no occupied voxel lies from max(body_z_min, step_max) above the floor to the
// body's height (which must end inside the bounds) within footprint_radius + safety_margin (a square, so any yaw fits); of their largest
// 8-connected set, the cell farthest from its edge (capped at 1 m), the nearest to the set's
// centroid among equals; yaw 0. Throws std::runtime_error naming the scene when no cell fits.
StartChoice choose_start(const Scene& scene, const core::RobotDescription& robot, double body_z_min = 0.05);

}  // namespace vsearch::sim
