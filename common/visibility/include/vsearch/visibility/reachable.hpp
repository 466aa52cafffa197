// The reachable area (paper §II-D): the cells of the visual plane connected to the robot's cell
// on the 2D projection of the map (obstacles between floor and head height), after inflating
// obstacles by the robot's footprint radius plus a safety margin. Unknown cells are not
// walkable, except within the footprint around the robot (its own column is never seen).
#pragma once

#include "vsearch/visibility/visibility_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vsearch::visibility {

struct ReachableParams {
  double footprint_radius = 0.35;  // metres, half the HRP-2's walking bounding box diagonal
  double safety_margin = 0.10;     // metres
};

struct ReachableArea {
  std::vector<std::uint8_t> mask;  // over the ConfigGrid, iy * nx + ix, 1 = reachable
  std::size_t cells = 0;           // reachable cells
  std::string error;               // non-empty: the robot is outside the map or in an obstacle
  bool ok() const { return error.empty(); }
};

// obstacles: the 2D projection (same resolution as the grid, cells aligned with the OctoMap keys).
ReachableArea reachable_area(const world::Grid2D& obstacles, const ConfigGrid& grid, double robot_x, double robot_y,
                             const ReachableParams& params = {});

}  // namespace vsearch::visibility
