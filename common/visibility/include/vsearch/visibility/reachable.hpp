// The reachable area (paper §II-D): the cells of the visual plane connected to the robot's cell
// on the 2D projection of the map (obstacles between floor and head height), after inflating
// obstacles by the robot's footprint radius plus a safety margin.
// - Walkable: known free cells clear of the inflated obstacles, and unknown cells within
//   blind_radius of the robot (the floor its camera does not see from where it stands, about
//   z_head / tan(lowest tilt + vfov / 2): 1.1 m for a head at 1.4 m tilted 35 degrees down, more where the
//   look-around left gaps). unknown_walkable = true makes every unknown cell walkable (only obstacles block):
//   candidates may then lie behind walls not seen yet.
// - Bridges: floor merely shadowed (a band of unknown or partly seen cells, behind a table's top
//   or below the head's view near where it stood) must not close the way to the free floor
//   beyond, which the camera saw from afar. With bridge > 0 such cells, clear of the inflated
//   obstacles and within bridge metres of a walkable cell, join the walkable cells into one area
//   (a band up to 2 bridge wide is crossed); the area's cells are still only walkable ones: no
//   candidate stands on floor nobody has seen, and the walk across the band is made safe by the
//   walk itself (the gateway looks at unseen floor before it walks it, or the planner looks first).
// - Obstacle cells within footprint_radius of the robot are ignored (the robot itself or sensor
//   artefacts: a real obstacle there would touch it already), the robot's own cell included (it
//   stands there: the map's occupied voxels there come from a view straight down or a stereo
//   mismatch). The robot's own cell is reachable,
//   and within blind_radius so is a cell no nearer to an obstacle than the robot's own (a robot
//   standing too near an obstacle may step away, never nearer): the gateway's A* and the
//   planner's navigation function follow the same rule (navigation::inflate's free disc).
#pragma once

#include "vsearch/visibility/visibility_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vsearch::visibility {

struct ReachableParams {
  double footprint_radius = 0.39;  // metres: hypot(0.30, 0.25), the HRP-2 walking bounding box (as the planner)
  double safety_margin = 0.10;     // metres
  double blind_radius = 1.5;       // metres
  bool unknown_walkable = false;
  double bridge = 0.0;  // metres: unseen floor this near a walkable cell joins the area (0: never)
};

struct ReachableArea {
  enum class Error { kNone, kOutsideMap, kBadMap };
  std::vector<std::uint8_t> mask;  // over the ConfigGrid, iy * nx + ix, 1 = reachable
  std::size_t cells = 0;           // reachable cells
  Error kind = Error::kNone;
  std::string error;               // what was wrong, naming the robot's position
  bool ok() const { return kind == Error::kNone; }
};

// obstacles: the 2D projection (same resolution as the grid, cells aligned with the OctoMap keys).
ReachableArea reachable_area(const world::Grid2D& obstacles, const ConfigGrid& grid, double robot_x, double robot_y,
                             const ReachableParams& params = {});

}  // namespace vsearch::visibility
