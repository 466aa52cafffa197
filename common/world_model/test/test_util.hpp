// Helpers shared by the world_model tests.
#pragma once

#include "vsearch/world_model/occupancy_map.hpp"

#include <map>
#include <tuple>
#include <vector>

namespace vsearch::world::test {

using KeyTuple = std::tuple<int, int, int>;

// Every finest voxel of the tree with its log-odds (pruned leaves expanded). Small trees only.
inline std::map<KeyTuple, float> finest_voxels(const octomap::OcTree& tree) {
  std::map<KeyTuple, float> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey k = it.getIndexKey();
    const int size = 1 << (16 - it.getDepth());
    for (int z = 0; z < size; ++z)
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) out[{k[0] + x, k[1] + y, k[2] + z}] = it->getLogOdds();
  }
  return out;
}

inline octomap::OcTreeKey key_at(int x, int y, int z) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(32768 + x),
                            static_cast<octomap::key_type>(32768 + y),
                            static_cast<octomap::key_type>(32768 + z));
}

struct VoxelSet {
  int x, y, z;
  VoxelState state;
};

// Sets voxels (relative to key 32768 = coordinate 0) to free / occupied through a delta.
inline void set_voxels(OccupancyMap& map, const std::vector<VoxelSet>& voxels) {
  MapDelta d;
  d.base_version = map.version();
  d.version = map.version() + 1;
  d.resolution = map.resolution();
  const float lo_free = octomap::logodds(map.params().clamp_min);
  const float lo_occ = octomap::logodds(map.params().clamp_max);
  for (const auto& v : voxels) {
    VoxelUpdate u;
    u.key = key_at(v.x, v.y, v.z);
    u.state = v.state;
    u.log_odds = v.state == VoxelState::kOccupied ? lo_occ : lo_free;
    d.voxels.push_back(u);
  }
  map.apply_delta(d);
}

// A box of voxels [x0, x1] x [y0, y1] x [z0, z1] in one state.
inline std::vector<VoxelSet> box(int x0, int x1, int y0, int y1, int z0, int z1, VoxelState s) {
  std::vector<VoxelSet> out;
  for (int z = z0; z <= z1; ++z)
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) out.push_back({x, y, z, s});
  return out;
}

}  // namespace vsearch::world::test
