// The visibility map (paper §II-C): a statistical accumulator over the sensor configurations
// c = (x, y, pan, tilt) on the visual plane z = z_head, visibility(c) = the number of boundary
// voxels c could recognise the object at, without occlusion.
//
// Discretisation rule (the brute-force reference and the fast paths implement exactly this):
// - x, y: one configuration cell per voxel column of the map (same resolution, cells aligned with
//   the OctoMap keys); the sensor stands at the column's centre, at height z_head.
// - pan: n_pan bins over 360 degrees, width w_p = 360 / n_pan, bin k centred on pan_k = k w_p
//   (world azimuth, 0 = +x). By default n_pan = round(360 / (hfov / 2)): bins of half the field of view.
// - tilt: n_tilt bins over [-90, 90] degrees, width w_t = 180 / n_tilt, bin j centred on
//   tilt_j = -90 + (j + 1/2) w_t (+ up). By default n_tilt = round(180 / (vfov / 2)).
// - Configuration (x, y, k, j) sees voxel v (centre p_v; d = p_v - (x, y, z_head)) when
//     Rmin <= |d| <= Rmax,
//     azimuth(d)   in [pan_k - w_p, pan_k + w_p)    (mod 360; atan2 of d's x, y),
//     elevation(d) in [tilt_j - w_t, tilt_j + w_t)  (closed at +90), atan2(d_z, |d_xy|):
//   the field of view is a window of two bins by two bins (2 w_p x 2 w_t ~ the camera's
//   hfov x vfov) in azimuth and elevation around the configuration's line of sight.
//   Every voxel thus falls in exactly one "elementary" cell (pan slice a = floor(az / w_p),
//   tilt slice b = floor((el - tilt_0) / w_t) + 1 in 0..n_tilt) and is seen by the 2 x 2
//   configurations k in {a, a + 1}, j in {b - 1, b} around it.
//   The paper's 240 x 120 x 200 configurations are n_pan = 20, n_tilt = 10 (bins of 18 degrees).
//
// How it is fast: the set of cells of the plane whose centre falls in one elementary cell of a
// voxel depends only on the voxel's offset from the cell, which is an integer number of cells in
// x, y and a function of the voxel's layer in z. So each layer has a precomputed "stamp": per row,
// runs of cells in one elementary cell. The full map is computed row by row: every voxel within
// Rmax of the row adds its stamp's runs to a difference array of the row (two writes per run),
// a prefix sum along x and the 2 x 2 sum over elementary cells give the row's visibilities.
// Rows are independent: threads fold every T-th row each (set_threads). The rows' difference cells
// are 16 bits where every count of the call fits (a full compute's counts at most its voxels, an
// update's changes at most its added or removed ones: sums modulo 2^16 are then exact), else 32.
// The cost per voxel is proportional to the perimeter of its footprint, not its area; the
// incremental update runs the same on the voxels that appeared (+1) and vanished (-1).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vsearch::visibility {

struct VisibilityParams {
  double rmin = 0.5;                   // metres, from the object model (paper §II-B)
  double rmax = 3.0;
  double hfov = 33.0 * 3.14159265358979323846 / 180.0;  // radians (HRP-2's cameras)
  double vfov = 33.0 * 3.14159265358979323846 / 180.0;
  int n_pan = 0;                       // 0: round(360 / (hfov / 2))
  int n_tilt = 0;                      // 0: round(180 / (vfov / 2))
  double z_head = 1.4;                 // the visual plane, metres

  int pan_bins() const;
  int tilt_bins() const;
  double pan_width() const;            // radians
  double tilt_width() const;
  double pan_center(int k) const;      // radians in [0, 2 pi)
  double tilt_center(int j) const;     // radians in (-pi/2, pi/2)
  // Throws std::invalid_argument naming the parameter and its value.
  void validate() const;
};

// The configuration cells: voxel columns [key_x0, key_x0 + nx) x [key_y0, key_y0 + ny).
struct ConfigGrid {
  double resolution = 0.05;
  int key_x0 = 0;  // OctoMap key of cell (0, 0)
  int key_y0 = 0;
  int nx = 0;
  int ny = 0;

  // The columns whose centres lie in [x0, x1] x [y0, y1] (metres).
  static ConfigGrid covering(double resolution, double x0, double y0, double x1, double y1);
  double x_of(int ix) const;  // centre of cell ix, metres
  double y_of(int iy) const;
  // Cell holding the point; false when outside the grid.
  bool cell_of(double x, double y, int& ix, int& iy) const;
  std::size_t cells() const { return static_cast<std::size_t>(nx) * ny; }
  bool operator==(const ConfigGrid& o) const;
  bool operator!=(const ConfigGrid& o) const { return !(*this == o); }
};

// A boundary voxel by its OctoMap key.
struct VoxelKey {
  int x = 0;
  int y = 0;
  int z = 0;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

// Values are stored [iy][ix][k * n_tilt + j].
class VisibilityMap {
 public:
  VisibilityMap(const VisibilityParams& params, const ConfigGrid& grid);

  const VisibilityParams& params() const { return params_; }
  const ConfigGrid& grid() const { return grid_; }
  int pan_bins() const { return n_pan_; }
  int tilt_bins() const { return n_tilt_; }
  int orientations() const { return n_pan_ * n_tilt_; }
  std::uint64_t configurations() const { return static_cast<std::uint64_t>(grid_.cells()) * orientations(); }

  // Moves to another grid of the same resolution (values cleared; the layer stamps, which do not
  // depend on the grid, are kept). Throws std::invalid_argument for another resolution.
  void set_grid(const ConfigGrid& grid);
  // The rows of compute() and update() are folded by this many threads (each its own row
  // buffers; the values do not depend on it): 1..kMaxThreads, 0 = the machine's cores, at most
  // kDefaultThreads (the default). Throws std::invalid_argument out of range.
  static constexpr int kMaxThreads = 64, kDefaultThreads = 4;
  void set_threads(int threads);
  int threads() const { return threads_; }
  // Recompute from all boundary voxels.
  void compute(const std::vector<VoxelKey>& boundary);
  // Apply a change of the boundary set: the result equals compute() on the new set.
  void update(const std::vector<VoxelKey>& added, const std::vector<VoxelKey>& removed);
  void clear();

  std::uint32_t at(int ix, int iy, int k, int j) const {
    return values_[(static_cast<std::size_t>(iy) * grid_.nx + ix) * orientations() + k * n_tilt_ + j];
  }
  const std::vector<std::uint32_t>& values() const { return values_; }
  std::size_t index(int ix, int iy, int k, int j) const {
    return (static_cast<std::size_t>(iy) * grid_.nx + ix) * orientations() + k * n_tilt_ + j;
  }

  // The elementary cell (a * (n_tilt + 1) + b) of a voxel seen from a cell at key offset
  // (dx, dy) and height difference dz (metres), or -1 when out of [Rmin, Rmax].
  int elementary_cell(int dx, int dy, double dz) const;
  // Height of a voxel layer's centre above the visual plane.
  double dz_of(int key_z) const;

 private:
  // A run of cells [dx0, dx1] in one elementary cell e, as the two offsets its difference-array
  // writes have in the row buffer from the voxel's column: dx0 * n_elem + e and (dx1 + 1) * n_elem + e.
  struct Run {
    std::int32_t first, past;
  };
  struct Stamp {
    std::vector<Run> runs;
    std::vector<std::uint32_t> row_begin;  // 2 * reach + 2 entries, runs of row dy in [row_begin[dy+reach], ...)
  };
  const Stamp& stamp(int key_z);
  // Adds sign * footprints of voxels to the difference rows and folds them into values_.
  void accumulate(const std::vector<VoxelKey>& added, const std::vector<VoxelKey>& removed, bool fresh);

  VisibilityParams params_;
  ConfigGrid grid_;
  int n_pan_ = 0, n_tilt_ = 0, n_elem_ = 0;
  int reach_ = 0;  // cells: ceil(Rmax / resolution)
  double rmin2_ = 0, rmax2_ = 0, wp_ = 0, wt_ = 0, tilt0_ = 0;
  std::vector<Stamp> stamps_;          // by key_z (65536, built on demand)
  std::vector<bool> stamp_built_;
  std::vector<std::uint32_t> values_;
  int pad_ = 0;                        // row buffer cells left of column 0 (runs starting left of the grid)
  struct RowBuffer {
    std::vector<std::int32_t> row;   // [pad + ix][e] difference / prefix row, ix in [-pad, nx + pad)
    std::vector<std::int32_t> row2;  // the same, second-order differences of runs of voxels
    std::vector<std::uint16_t> row16, row16b;  // the same in 16 bits (sums modulo 2^16), made on first use
  };
  std::vector<RowBuffer> rows_;  // one per thread
  int threads_ = 1;
};

// The reference: for every configuration, count the boundary voxels it sees (same layout).
std::vector<std::uint32_t> brute_force_visibility(const VisibilityParams& params, const ConfigGrid& grid,
                                                  const std::vector<VoxelKey>& boundary);
// The paper's method (§II-C): for every boundary voxel, visit every configuration of its
// visibility sphere and add one (same layout and values as VisibilityMap).
std::vector<std::uint32_t> per_sphere_visibility(const VisibilityParams& params, const ConfigGrid& grid,
                                                 const std::vector<VoxelKey>& boundary);

}  // namespace vsearch::visibility
