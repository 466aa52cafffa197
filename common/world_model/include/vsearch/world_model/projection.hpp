// The 2D projection of the map on the floor plane (paper §II-A, §III-F): a column between
// z_min (floor) and z_max (head) is occupied if any voxel in it is occupied, else unknown if
// any is unknown, else free. On a real map the heights are taken above the floor that the
// ground model (ground.hpp) finds in each column (project_on_ground). The humanoid's head never goes over obstacles, so this is the map
// the reachable area, the navigation function and A* work on.
#pragma once

#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/ground.hpp"

#include <cstdint>
#include <vector>

namespace vsearch::world {

// kSeen: a column seen in part with nothing occupied (PartlySeen::seen_fraction), less than the
// free rule asks: unknown to the reachable area, NF and A*, clear to the check of the body's way
// (navigation::check_swept). Any other value reads as unknown.
enum class Cell2D : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2, kSeen = 3 };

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
// ignore_isolated: an occupied voxel of a speck (its 26-connected set of occupied voxels has at most
// 3 of them: stereo mismatches, alone or where a few views' outliers met; real surfaces are never
// so small) counts as unknown, not as an obstacle.
// Partly seen columns. A column is rarely seen whole (near the robot its top is above the
// camera's view and its foot below it). With min_known_free < 1 a column with no occupied voxel
// is free when at least min_known_free of its voxels in [z_min, z_max] are known free and at
// least low_min_known_free of those in its low band [z_min, z_min + low_band] (where low
// obstacles, crates, seats, hide below what a distant view sees), and its lowest voxel and the one
// under it (between the floor and the band, where the view holds it) are known free, else unknown:
// an object one voxel high (a small box on the floor, the target among them) hides in no share,
// nor one whose top is inside the band's first voxel (rays over it find that voxel free). A column with a
// speck (above) stays unknown too: the speck may be such an object's top seen in part. In partly seen columns
// an unknown sliver (an unknown voxel with known free ones right above and below it and on both sides along x
// or along y: a gap rays grazed past) counts as known free. A column that is not free but has at least
// seen_fraction of its voxels known free, every voxel from the band's lowest up to free_to above the floor
// known free without a gap (where tables, desks, seats and crates are: a table top unseen in a column seen
// below and above it must not pass), the voxel under the band, no speck and nothing occupied is kSeen
// (seen_fraction > 1 or free_to 0: never): what it has not seen is above the furniture, where a column near
// the robot's head is out of its view.
struct PartlySeen {
  double min_known_free = 1.0;  // 1: every voxel must be known free (the strict rule)
  double low_band = 0.6;        // metres above z_min
  double low_min_known_free = 0.9;
  double seen_fraction = 2.0;
  double free_to = 0.0;  // metres above the floor (kSeen's gapless part; 0: no kSeen)
};
// With a ground model over the view's x, y grid (surfaces_of(view)), z_min and z_max are heights
// above each column's floor, and the ground model's steps are obstacles.
Grid2D project_obstacles(const DenseView& view, double z_min, double z_max, bool ignore_isolated = true,
                         const PartlySeen& partly = {}, const GroundModel* ground = nullptr);

// The projection of a real map whose floor is not at z = 0 nor flat: over [lo_x, hi_x] x
// [lo_y, hi_y] of the map, a dense view from ground_range below the robot's floor to ground_range
// plus z_max above it, the ground model grown from the robot's feet (x, y, floor_z: where it
// stands, which it knows), the obstacles between z_min and z_max above the floor of each column.
// ground, if given, receives the ground model.
struct GroundProjection {
  double x = 0.0, y = 0.0, floor_z = 0.0;  // the robot's feet
  GroundParams ground;
  double ground_range = 1.0;  // metres below and above floor_z where the floor is looked for
};
Grid2D project_on_ground(const OccupancyMap& map, double lo_x, double lo_y, double hi_x, double hi_y, double z_min,
                         double z_max, const GroundProjection& where, bool ignore_isolated = true,
                         const PartlySeen& partly = {}, GroundModel* ground = nullptr);

}  // namespace vsearch::world
