// A dense, cache-friendly copy of a box of the map (one byte per finest voxel, x fastest) for
// hot loops: boundary voxels, the visibility map, ray casting for rating. Built from the octree
// in one pass over its leaves; a pruned leaf fills its whole block.
#pragma once

#include "vsearch/world_model/occupancy_map.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace vsearch::world {

struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

class DenseView {
 public:
  DenseView() = default;
  // The voxels of region (grown outward to whole voxels). Voxels outside the octree are unknown.
  static DenseView of(const OccupancyMap& map, const Box& region);
  // The box that holds every known voxel.
  static DenseView of_known(const OccupancyMap& map);

  const Eigen::Vector3i& dims() const { return dims_; }
  double resolution() const { return resolution_; }
  const octomap::OcTreeKey& origin_key() const { return origin_key_; }  // key of voxel (0,0,0)
  Eigen::Vector3d origin() const;  // min corner of voxel (0, 0, 0), metres

  bool inside(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < dims_.x() && y < dims_.y() && z < dims_.z();
  }
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * dims_.y() + y) * dims_.x() + x;
  }
  // The voxel (x, y, z) holding the point p, as the octree's keys place it; may lie outside.
  Eigen::Vector3i voxel_of(const Eigen::Vector3d& p) const;
  // State of a voxel; outside the view: unknown.
  VoxelState at(int x, int y, int z) const {
    return inside(x, y, z) ? static_cast<VoxelState>(cells_[index(x, y, z)]) : VoxelState::kUnknown;
  }
  Eigen::Vector3d center(int x, int y, int z) const;
  octomap::OcTreeKey key(int x, int y, int z) const;
  const std::vector<std::uint8_t>& cells() const { return cells_; }

 private:
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  double resolution_ = 0.0;
  octomap::OcTreeKey origin_key_{0, 0, 0};
  std::vector<std::uint8_t> cells_;
};

// Boundary voxels (paper §II-C): occupied or unknown voxels with at least one free 6-neighbour.
// Returned as dense indices (x, y, z), in index order.
std::vector<Eigen::Vector3i> boundary_voxels(const DenseView& view);

}  // namespace vsearch::world
