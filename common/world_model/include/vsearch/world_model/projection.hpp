// The 2D projection of the map on the floor plane (paper §II-A, §III-F): a column between
// z_min (floor) and z_max (head) is occupied if any voxel in it is occupied, else unknown if
// any is unknown, else free. The humanoid's head never goes over obstacles, so this is the map
// the reachable area, the navigation function and A* work on.
#pragma once

#include "vsearch/world_model/dense_view.hpp"

#include <cstdint>
#include <vector>

namespace vsearch::world {

enum class Cell2D : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

struct Grid2D {
  double resolution = 0.0;
  double origin_x = 0.0;  // world position of cell (0, 0)'s min corner
  double origin_y = 0.0;
  int width = 0;
  int height = 0;
  double z_min = 0.0;
  double z_max = 0.0;
  std::vector<std::uint8_t> cells;  // row-major, x fastest, values of Cell2D

  Cell2D at(int x, int y) const {
    return (x < 0 || y < 0 || x >= width || y >= height) ? Cell2D::kUnknown
                                                         : static_cast<Cell2D>(cells[y * width + x]);
  }
};

// Voxels of the view whose centre lies in [z_min, z_max] take part (make the view span that
// range: of_known covers all known space). A column without any such voxel is unknown.
// ignore_isolated: an occupied voxel with no occupied 26-neighbour (a lone stereo mismatch; real
// surfaces are never one voxel alone) counts as unknown, not as an obstacle.
// Partly seen columns. A column is rarely seen whole (near the robot its top is above the
// camera's view and its foot below it). With min_known_free < 1 a column with no occupied voxel
// is free when at least min_known_free of its voxels in [z_min, z_max] are known free and at
// least low_min_known_free of those in its low band [z_min, z_min + low_band] (where low
// obstacles, crates, seats, hide below what a distant view sees), else unknown.
struct PartlySeen {
  double min_known_free = 1.0;  // 1: every voxel must be known free (the strict rule)
  double low_band = 0.6;        // metres above z_min
  double low_min_known_free = 0.9;
};
Grid2D project_obstacles(const DenseView& view, double z_min, double z_max, bool ignore_isolated = true,
                         const PartlySeen& partly = {});

}  // namespace vsearch::world
