// The part of the ground truth the robot can see at all: the voxels its camera observes from
// anywhere in its reachable area. Coverage is measured against it (a map cannot know more than
// this), so unreachable or hidden space does not count against a search.
#pragma once

#include "vsearch/core/robot_description.hpp"
#include "vsearch/sim/scene.hpp"

#include <octomap/OcTree.h>

namespace vsearch::world {
struct Grid2D;
}

#include <cstddef>
#include <functional>
#include <memory>

namespace vsearch::sim {

struct ObservableParams {
  double resolution = 0.05;     // voxel size of the mask (the map's) and of the reachable grid
  double position_step = 0.5;   // metres between sampled sensor positions in the reachable area
  double angle_step_deg = 2.0;  // ray spacing in azimuth and elevation at each position
  // The 2D projection of obstacles for the reachable area spans [z_floor, visual_plane_height]
  // above the floor (Scene::floor_at).
  double z_floor = 0.05;
  // Threads for the rays (0: one per core), and limits: past max_seconds (0: none), or after 5 s
  // when the rate so far says it would take longer, or for a mask of more than
  // max_mask_bytes (one bit per voxel of the bounds, per thread) it stops with a
  // std::runtime_error that says so (with the time it would take) and suggests a region.
  unsigned threads = 0;
  double max_seconds = 0.0;
  double max_mask_bytes = 2e9;
  // Called about every progress_every_s seconds with the positions done, their number and the
  // seconds so far.
  std::function<void(std::size_t, std::size_t, double)> progress;
  double progress_every_s = 5.0;
};

struct Observable {
  // Every voxel observable, as occupied leaves at `resolution` (free voxels crossed by a ray
  // and the first occupied voxel hit), inside the scene bounds; not pruned.
  std::shared_ptr<octomap::OcTree> voxels;
  std::size_t voxel_count = 0;      // leaves of voxels
  std::size_t positions = 0;        // sensor positions sampled
  std::size_t reachable_cells = 0;  // cells of the truth's reachable area
};

// The voxels of the ground truth that the robot's camera can observe from its reachable area.
//
// Reachable area: the cells of a 2D grid (at resolution, aligned with the voxel columns inside
// the bounds) joined by an 8-connected flood fill to the robot's start cell, where a cell is
// free when no solid meets the column [floor + z_floor, floor + visual_plane_height] within
// footprint_radius() + safety_margin of the cell's centre (floor: Scene::floor_at, the room's
// floor of a JSON scene, the ground model's of a .bt truth). For a .bt truth the solids are the
// occupied leaves (occupancy > 0.5) above the floor under them, from the robot's step_max up
// (it steps over lower things; a step it cannot climb has voxels above that), and an occupied
// voxel blocks as the grid cell(s) under it. The start cell counts even when blocked; then the fill also starts
// from the free cell nearest to it within 2 (footprint_radius() + safety_margin), since the
// robot can step out of its margin.
//
// Sensor positions: the robot's start and the reachable cells on a lattice of position_step
// (rounded to whole cells), at z = floor + visual_plane_height (the floor under each). From each, rays up to max_range
// (Scene::raycast) in elevation every angle_step_deg over [tilt_min - vfov/2, tilt_max + vfov/2]
// clamped to [-90, 90] deg (both ends included), and in azimuth over 360 deg every
// angle_step_deg / cos(elevation) (so neighbouring rays stay about angle_step_deg apart on the
// sphere; one ray straight up or down), the azimuths turned by a different angle at each
// position so that positions fill each other's gaps (deterministic).
//
// A voxel is observable when a ray crosses it before its hit (or its end at max_range) or
// contains the hit (entered at, or within 1e-4 resolution past, the hit distance, so that the
// voxel behind a face lying on a voxel boundary counts); only voxels whose centres are in
// [bounds_min, bounds_max] count. Voxels are marked into a dense bitset over the bounds, and the
// tree is built from it at the end.
//
// Throws std::invalid_argument for a non-positive resolution, position_step or angle_step_deg,
// or bounds too large for an OcTree at that resolution.
Observable observable_voxels(const Scene& scene, const core::RobotDescription& robot,
                             const ObservableParams& params = {});

// The ground truth's outline for pictures: over the bounds at resolution, a cell occupied where a
// solid or an occupied voxel meets [0.05, visual_plane_height] above the floor there (obstacles
// not inflated), else free. Empty (no cells) for bounds over 1e8 cells.
world::Grid2D truth_outline(const Scene& scene, const core::RobotDescription& robot, double resolution);

// The count of cells of the truth's reachable area (observable_voxels' rule, without the rays):
// where the body truly fits, joined to the start.
std::size_t reachable_cells(const Scene& scene, const core::RobotDescription& robot,
                            const ObservableParams& params = {});

}  // namespace vsearch::sim
