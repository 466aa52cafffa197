// The ground model: the floor's height per cell of a 2D grid (2.5D), found in a map, for maps
// whose floor is neither at z = 0 nor flat (scanned buildings, tilted scans, outdoor terrain).
// The obstacle band of the 2D projection, the body box of collisions, the reachable area and
// the visual plane are taken relative to it.
//
// Surfaces: in each column, every occupied voxel whose voxel above is known
// free (in a tree of occupied voxels, with fewer free ones than a tenth of them: not
// occupied): where something could stand, seen from
// above (a ceiling's top, seen only from below, is none). Its height is the voxel's centre: the
// surface lies somewhere in it (a floor at z = 0 seen with noise fills the voxels on both sides
// of 0), so heights are half a voxel below a top face; the obstacle band above it then starts
// as it would above a flat floor at z = 0. A floor is a surface joined to its
// neighbours by steps no higher than step_max; growing it from a seed (the robot's feet, or
// the largest such region of a ground truth) picks in each cell the surface nearest to the
// height it came from, so that stray voxels below the floor, a table top above it and a wall's
// top are never taken for it.
//   kFloor     a surface joined to the seed;
//   kInferred  no surface seen (unknown, or only surfaces far below): the height carried from
//              the nearest floor, and the step allowed down from it grows with the distance
//              crossed (slope_max per metre, gap_step_max at most), so that a slope seen again
//              after a gap still joins; up it stays step_max (a surface a step higher after a gap
//              may be an obstacle's top: taken for the floor, it would hide the obstacle);
//   kStep      surfaces, none within the step allowed from any neighbour: an obstacle (a wall,
//              a kerb, a step the robot cannot climb, or one-voxel steps up rising faster than
//              grade_max: the floor's lowest height along the way, let rise by grade_max per
//              metre, is where the next step is measured from as well);
//   kNone      not reached.
// Growing by small steps can still climb a cluttered scan (boxes, seats, desks in a row): a last
// pass brings every cell down to within step_max + 2 slope_max of a plane fitted to its
// neighbourhood's floor from below (see settle()). And a patch raised above the floor around it
// that the body cannot stand on (smaller than its footprint) is an obstacle, kStep (see
// drop_bumps()): a box on the floor climbed along its rim and through unseen columns.
#pragma once

#include "vsearch/world_model/dense_view.hpp"

#include <octomap/OcTree.h>

#include <cstdint>
#include <optional>
#include <vector>

namespace vsearch::world {

// Candidate floor heights per column of a 2D grid (CSR: column i's heights are
// heights[begin[i] .. begin[i + 1]), ascending). Column i is (i % nx, i / nx); cell (0, 0)'s
// min corner at (origin_x, origin_y).
struct Surfaces {
  double resolution = 0.0;
  double origin_x = 0.0;
  double origin_y = 0.0;
  int nx = 0;
  int ny = 0;
  std::vector<std::uint32_t> begin;  // nx * ny + 1 entries
  std::vector<float> heights;        // the top voxels' centres, metres
};

// The columns of a dense view (the robot's map): its x, y grid; a lone occupied voxel (no occupied
// 26-neighbour, a stereo mismatch) is no surface.
Surfaces surfaces_of(const DenseView& view);

// The columns of an octree (a ground truth) over [min_x, max_x] x [min_y, max_y] at the tree's
// resolution, cells aligned with its keys; only voxels with centres in [min_z, max_z] count.
// Throws std::length_error when the grid would exceed max_cells (a box too large: the caller
// names the map and suggests a region).
Surfaces surfaces_of(const octomap::OcTree& tree, double min_x, double min_y, double min_z, double max_x,
                     double max_y, double max_z, std::size_t max_cells = 100'000'000);

struct GroundParams {
  // metres: the highest step between neighbouring cells the robot walks; at least a voxel (a
  // slope is steps of one voxel at any resolution: at 0.2 m a 0.15 m kerb is one too)
  double step_max = 0.10;
  double slope_max = 0.05;  // metres per metre: the step allowed grows by this across inferred cells...
  double gap_step_max = 0.2;  // ...by this much at most (a desk top seen after a gap is no floor)
  // metres per metre: the steepest rise walked. Steps of one voxel each are allowed (a slope at any
  // resolution looks so), but not a stair of them rising faster than this: a box a little higher
  // than step_max, seen at a graze, has a rim one voxel up, and floor, rim and top would otherwise
  // join (the top taken for floor hides the box from the projection).
  double grade_max = 0.35;
  // m^2: the body's footprint (robot description: footprint, 0.6 x 0.5 m for HRP-2). A patch of
  // seen floor standing more than a step above the median floor within half the footprint's side
  // around it, smaller than this, is no floor but an object's top that the growth reached along a
  // rim and unseen columns (a box of 0.14 m on the floor, the target itself): kStep. 0: never.
  double body_area = 0.30;
};

class GroundModel {
 public:
  enum class Kind : std::uint8_t { kNone = 0, kFloor = 1, kInferred = 2, kStep = 3 };

  GroundModel() = default;
  // Grows the floor from (x, y) at height z (the seed cell is kFloor when it holds a surface
  // within step_max of z, else kInferred at z). A seed outside the grid gives an empty model.
  static GroundModel grow(const Surfaces& s, double x, double y, double z, const GroundParams& p = {});
  // The floor of a ground truth: grown as grow() from a patch of the most common surface height
  // (a floor is the largest level surface: tilted or uneven, its local height is still the most
  // common one); then the surfaces it did not reach (a platform, a crate's top), each a region
  // of its own, so that every cell with a surface has a height. Empty when there is no surface.
  static GroundModel largest(const Surfaces& s, const GroundParams& p = {});

  double resolution() const { return resolution_; }
  double origin_x() const { return origin_x_; }
  double origin_y() const { return origin_y_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  bool empty() const { return nx_ == 0 || ny_ == 0; }
  // Cell of (x, y), false outside the grid.
  bool cell_of(double x, double y, int& ix, int& iy) const;
  Kind kind(int ix, int iy) const { return static_cast<Kind>(kind_[index(ix, iy)]); }
  float height(int ix, int iy) const { return height_[index(ix, iy)]; }
  // Region id of a cell (0: the seed's, or the largest's; others 1, 2, ...; -1 for kNone).
  int region(int ix, int iy) const { return region_[index(ix, iy)]; }
  // The floor height under (x, y): the cell's height, or nullopt outside the grid or kNone.
  std::optional<double> height_at(double x, double y) const;
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * nx_ + ix; }
  // Cells of each kind in region 0.
  std::size_t count(Kind k) const;
  // The median of the kFloor heights of region 0 (NaN when none).
  double median_floor() const;

 private:
  void init(const Surfaces& s);
  // Region 0's cells standing higher than the local floor allows (furniture tops reached by
  // chains of small steps in a cluttered scan) come down to it: per tile of 1 m a plane fitted to
  // the floor cells within 0.5 m, refitted to those not above it (furniture drops out, slopes
  // stay), is the reference; step_max + 2 slope_max above it is too high.
  void settle(const Surfaces& s, const GroundParams& p);
  // Region 0's raised patches smaller than body_area become kStep at the floor beside them
  // (GroundParams::body_area).
  void drop_bumps(const GroundParams& p);
  // Grows region `id` from the queue's cells (already set), inferring across at most gap_max
  // metres of unseen cells; returns its kFloor cells.
  std::size_t spread(const Surfaces& s, const GroundParams& p, std::vector<std::uint32_t>& queue, int id,
                     double gap_max);

  double resolution_ = 0.0, origin_x_ = 0.0, origin_y_ = 0.0;
  int nx_ = 0, ny_ = 0;
  std::vector<float> height_;
  std::vector<float> gap_;  // metres crossed through inferred cells since the last floor
  std::vector<float> base_;  // the lowest height along the way here, risen by grade_max per metre
  std::vector<std::uint8_t> kind_;
  std::vector<std::int32_t> region_;
};

}  // namespace vsearch::world
