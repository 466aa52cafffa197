// Filtering of a depth or stereo cloud before it enters the map: voxel-grid downsampling at the
// map resolution, then radius outlier removal of isolated points (stereo mismatches); PCL's
// filters are the reference.
// Plain data in and out, so that PCL's headers stay in one translation unit.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace vsearch::world {

struct CloudFilterParams {
  double leaf_size = 0.05;        // voxel-grid leaf, metres (the map resolution)
  double outlier_radius = 0.15;   // neighbourhood searched around each downsampled point
  int outlier_min_neighbors = 4;  // fewer neighbours than this: an outlier (0 disables); a surface at
                                  // the map resolution has about 28 within 0.15 m, 0.05 % uniform
                                  // mismatches in a view looking down about 1.6
};

struct CloudFilterStats {
  std::size_t input = 0;
  std::size_t after_voxel_grid = 0;
  std::size_t after_outlier_removal = 0;
};

// The voxel grid of pcl::VoxelGrid (the centroid of each leaf, PCL's leaves in PCL's order) by a
// counting sort of leaf numbers, without PCL's copy of the cloud and its sort of pairs (2.4 of
// the map update's 5.6 ms), then the outlier test of pcl::RadiusOutlierRemoval (a point is kept
// when at least outlier_min_neighbors other points lie within outlier_radius) evaluated on a hash
// grid of radius-sized cells, without its per-point FLANN queries (about 3 us each): the points of
// filter_cloud_pcl, each within float rounding. Non-finite points are dropped first. Output
// order: PCL's voxel order.
std::vector<Eigen::Vector3f> filter_cloud(const std::vector<Eigen::Vector3f>& points,
                                          const CloudFilterParams& params,
                                          CloudFilterStats* stats = nullptr);

// The reference: pcl::VoxelGrid then pcl::RadiusOutlierRemoval itself (tests, benchmarks).
std::vector<Eigen::Vector3f> filter_cloud_pcl(const std::vector<Eigen::Vector3f>& points,
                                              const CloudFilterParams& params,
                                              CloudFilterStats* stats = nullptr);

}  // namespace vsearch::world
