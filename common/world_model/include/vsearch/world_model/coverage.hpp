// Coverage of the environment: how much of it the map still does not know, as the paper's
// exploration table measures it (§IV-A: the share of the environment's voxels still unknown),
// and the same over a mask of the voxels that can be observed at all (from the reachable area,
// from the ground truth: a fairer 100 %). Kept incrementally from each version's delta: a voxel
// once known stays known (OctoMap's clamping never makes a voxel unknown again), so a bit per
// voxel of the environment's box is enough.
#pragma once

#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vsearch::world {

class Coverage {
 public:
  Coverage() = default;
  // The environment: the voxels (at resolution, octree-aligned) whose centres lie in box.
  // Throws std::invalid_argument for an empty or non-finite box or a bad resolution.
  Coverage(const Box& bounds, double resolution);

  bool enabled() const { return !known_.empty(); }
  // The observable voxels: the occupied leaves of mask (a .bt of the same resolution), those in
  // the box. Throws std::invalid_argument on another resolution.
  void set_mask(const octomap::OcTree& mask);
  bool has_mask() const { return mask_count_ > 0; }

  // Counts the known voxels of a whole map (on start or restore); returns how many were new.
  std::uint64_t rebuild(const OccupancyMap& map);
  // The voxels of delta known now that were unknown before: returns how many (in the box).
  std::uint64_t apply(const MapDelta& delta);

  std::uint64_t voxels() const { return total_; }
  std::uint64_t known() const { return known_count_; }
  double unknown_percent() const;             // -1 when not enabled
  double observable_unknown_percent() const;  // -1 without a mask

 private:
  std::int64_t index(const octomap::OcTreeKey& k) const;  // -1 outside the box
  std::uint64_t mark(const octomap::OcTreeKey& k);        // 1 if newly known

  double resolution_ = 0.0;
  int kmin_[3] = {0, 0, 0};
  int n_[3] = {0, 0, 0};
  std::uint64_t total_ = 0, known_count_ = 0, mask_count_ = 0, mask_known_ = 0;
  std::vector<std::uint8_t> known_, mask_;  // one byte per voxel: simple and fast enough (1.7 M for the lab)
};

}  // namespace vsearch::world
