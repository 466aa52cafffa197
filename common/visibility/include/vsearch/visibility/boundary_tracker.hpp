// The set of boundary voxels of a map (paper §II-C: occupied or unknown voxels with a free
// 6-neighbour), kept up to date from map deltas: only the changed voxels and their 6-neighbours
// can change status, so a delta yields the voxels that became boundary and those that stopped
// (their states read from a dense copy of the delta's box where it is compact, else the octree).
#pragma once

#include "vsearch/visibility/visibility_map.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <cstdint>
#include <unordered_set>
#include <vector>

namespace vsearch::visibility {

struct BoundaryChange {
  std::vector<VoxelKey> added;
  std::vector<VoxelKey> removed;
};

class BoundaryTracker {
 public:
  // All boundary voxels of the map (dense scan of its known box).
  void reset(const world::OccupancyMap& map);
  // After map.apply_delta(delta) (or insert_cloud): the change of the boundary set.
  BoundaryChange update(const world::OccupancyMap& map, const world::MapDelta& delta);
  std::vector<VoxelKey> voxels() const;
  std::size_t size() const { return set_.size(); }
  // Bounding box of the boundary voxels' keys; false when empty.
  bool key_bounds(VoxelKey& lo, VoxelKey& hi) const;

 private:
  static std::uint64_t pack(int x, int y, int z) {
    return (static_cast<std::uint64_t>(x) << 32) | (static_cast<std::uint64_t>(y) << 16) | static_cast<std::uint64_t>(z);
  }
  std::unordered_set<std::uint64_t> set_;
  std::vector<std::uint8_t> seen_;  // update's scratch: the delta's box, voxels looked at
};

}  // namespace vsearch::visibility
