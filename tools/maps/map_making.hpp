// vsearch_map_making: the functions behind build/bin/vsearch_maps (tools/maps/map_tool.cpp), which
// writes test maps as OctoMap binary trees (.bt): hard variants of a real scan (shifted down,
// tilted, stray returns below the floor, an uneven floor, an emptied region) and a large synthetic
// outdoor map. Every map keeps occupied/free only (what a .bt holds), at its input's resolution.
// OctoMap stays out of this header (octomap::OcTree is only declared); map_making.cpp has it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace octomap {
class OcTree;
}

namespace vsearch::maps {

// A file that cannot be read or written, or parameters a map cannot be made from; the message
// names the file or the parameter.
class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MapDeleter {
  void operator()(octomap::OcTree* tree) const;
};
using MapPtr = std::unique_ptr<octomap::OcTree, MapDeleter>;

MapPtr new_map(double resolution);
// Bad maps for tests of the refusals: "no-floor" (free space only), "no-free" (a solid block
// filling its bounds), "huge" (two floor patches 4 km apart). MapError for another kind.
MapPtr make_bad(const std::string& kind, double resolution);
// Reads a .bt (checks the header line first; OctoMap's own chatter on stderr is kept off).
MapPtr read_map(const std::string& path);
// Writes a .bt (OctoMap converts the tree to maximum likelihood and prunes it first).
void write_map(octomap::OcTree& tree, const std::string& path);

// Counts at the finest resolution: a leaf of size s holds (s / resolution)^3 voxels.
struct MapInfo {
  double resolution = 0;
  double min[3] = {0, 0, 0}, max[3] = {0, 0, 0};  // metric bounds of all known nodes
  std::size_t leaves = 0;
  std::uint64_t occupied = 0, free = 0;
  // Centres of the lowest and highest occupied voxel; NaN without occupied voxels.
  double min_occupied_z = 0, max_occupied_z = 0;
  double bin = 0.25;
  // Occupied voxel centres per height bin: (i, n) counts z in [i * bin, (i + 1) * bin).
  std::vector<std::pair<int, std::uint64_t>> z_histogram;
};
MapInfo map_info(const octomap::OcTree& tree, double bin = 0.25);
std::string summary_line(const MapInfo& info);  // one line: voxels, bounds, occupied z range
std::string info_text(const MapInfo& info);      // several lines, the histogram included

// Each variant returns a new map (or changes it in place, add_stray) and says what it did in
// `what` (a short phrase for the tool's summary line) when given.
// The whole map moved by dz metres, rounded to whole voxels.
MapPtr shift_z(const octomap::OcTree& tree, double dz, std::string* what = nullptr);
// The whole map rotated by `degrees` about the y axis through the centre of its bounds (right-
// handed: for degrees > 0 a level floor falls towards +x). Every voxel is re-inserted at its
// rotated centre, free ones first, so that occupied wins where both land in one voxel; a voxel
// that two voxels land in leaves another one unset (rare at small angles: a few unknown holes).
MapPtr tilt_about_y(const octomap::OcTree& tree, double degrees, std::string* what = nullptr);
// n isolated occupied voxels (no occupied neighbour among the 26) at uniform x, y within the
// map's bounds and z uniform in [lowest occupied z - depth, lowest occupied z - 0.1]: stray
// returns below the floor. Returns how many were placed (n unless the region is too crowded).
std::size_t add_stray(octomap::OcTree& tree, int n, double depth, std::mt19937_64& rng, std::string* what = nullptr);
// The floor made uneven: the map cut into patch x patch m tiles from its minimum x, y corner, every
// voxel (occupied and free) of a tile moved in z by that tile's offset, uniform in [-amp, amp]
// rounded to whole voxels (and kept within amp). Tiles are independent, so the steps at tile
// edges (up to 2 amp) exceed a robot's step limit and the edges become obstacles.
// smooth: the random offsets are the tiles' corners', interpolated bilinearly in between (a
// continuous floor whose neighbouring columns differ by at most a voxel: walkable slopes).
MapPtr make_uneven(const octomap::OcTree& tree, double amp, double patch, std::mt19937_64& rng,
                   std::string* what = nullptr, bool smooth = false);
// Deletes every voxel (occupied and free, all heights) whose centre lies within r of (x, y) in x, y.
MapPtr empty_region(const octomap::OcTree& tree, double x, double y, double r, std::string* what = nullptr);
// The centre of the map's x, y bounds.
std::pair<double, double> xy_centre(const octomap::OcTree& tree);

// The synthetic outdoor map: x, y span [-size_x / 2, size_x / 2] x [-size_y / 2, size_y / 2],
// z from -hills - 1 to size_z (nothing is written outside).
struct OutdoorOptions {
  double size_x = 200, size_y = 200, size_z = 20;
  double resolution = 0.2;
  std::uint64_t seed = 1;
  int buildings = 25;
  int trees = 150;
  double hills = 1.5;  // the terrain's amplitude: |height| <= hills
  double air = 3.0;    // free voxels from the ground up to ground + air (what a scan would have seen)
};
// The terrain: sum of a few plane waves, h(x, y) = sum a_i sin(k_i . (x, y) + phase_i), with
// sum a_i = hills and wavelengths stretched until the steepest slope over the map is under 4.5 %.
struct Terrain {
  struct Wave {
    double amplitude, kx, ky, phase;
  };
  std::vector<Wave> waves;
  double height(double x, double y) const;
  double slope(double x, double y) const;  // |grad h|
};
struct Building {  // a hollow box: walls one voxel thick and a roof
  double x0, y0, x1, y1;  // footprint
  double base_z, top_z;   // base at the terrain's lowest height under the footprint
};
struct TreeSpec {  // a 0.4 m square trunk and a solid sphere crown that the trunk reaches into
  double x, y, ground_z, trunk_height, crown_radius, crown_z;
};
struct OutdoorLayout {
  Terrain terrain;
  std::vector<Building> buildings;
  std::vector<TreeSpec> trees;
};
// Buildings keep 8 m from the map's centre (x, y = 0), trees (crowns included) 5 m, and trees
// stay clear of buildings. Fewer than asked are placed when they do not fit (layout says).
MapPtr make_outdoor(const OutdoorOptions& options, OutdoorLayout* layout = nullptr);

}  // namespace vsearch::maps
