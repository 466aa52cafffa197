// The PCL cloud filter: downsampling and radius outlier removal.
#include "vsearch/world_model/cloud_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <tuple>

namespace vsearch::world {
namespace {

// A 0.5 x 0.5 m patch at z = 1 sampled every 1 cm, symmetric in each 5 cm voxel.
std::vector<Eigen::Vector3f> patch() {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) pts.emplace_back(0.005f + 0.01f * i, 0.005f + 0.01f * j, 1.025f);
  return pts;
}

TEST(CloudFilter, RemovesAnIsolatedPointAndKeepsADensePatch) {
  auto pts = patch();
  pts.emplace_back(3.0f, 3.0f, 3.0f);  // a stereo mismatch
  pts.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  CloudFilterParams params;
  CloudFilterStats stats;
  const auto out = filter_cloud(pts, params, &stats);
  EXPECT_EQ(stats.input, pts.size());
  EXPECT_EQ(stats.after_voxel_grid, 101u);
  EXPECT_EQ(stats.after_outlier_removal, 100u);
  ASSERT_EQ(out.size(), 100u);
  float min_d = 1e9f;
  std::set<std::tuple<int, int, int>> voxels;
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_GT((out[i] - Eigen::Vector3f(3, 3, 3)).norm(), 1.0f);
    EXPECT_LT(out[i].x(), 0.5f);
    voxels.insert({static_cast<int>(std::floor(out[i].x() / 0.05f)),
                   static_cast<int>(std::floor(out[i].y() / 0.05f)),
                   static_cast<int>(std::floor(out[i].z() / 0.05f))});
    for (std::size_t j = i + 1; j < out.size(); ++j) min_d = std::min(min_d, (out[i] - out[j]).norm());
  }
  EXPECT_EQ(voxels.size(), out.size());  // one point per leaf
  EXPECT_GE(min_d, 0.05f - 1e-4f);       // spacing of a uniform patch: the leaf size
}

TEST(CloudFilter, OutlierRemovalDisabledWithZeroNeighbours) {
  auto pts = patch();
  pts.emplace_back(3.0f, 3.0f, 3.0f);
  CloudFilterParams params;
  params.outlier_min_neighbors = 0;
  const auto out = filter_cloud(pts, params);
  EXPECT_EQ(out.size(), 101u);
}

TEST(CloudFilter, RandomCloudOnePointPerLeaf) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 20000; ++i) pts.emplace_back(u(rng), u(rng), 0.2f * u(rng));
  CloudFilterParams params;
  params.leaf_size = 0.1;
  params.outlier_min_neighbors = 0;
  const auto out = filter_cloud(pts, params);
  std::set<std::tuple<int, int, int>> voxels;
  for (const auto& p : out)
    voxels.insert({static_cast<int>(std::floor(p.x() / 0.1f)), static_cast<int>(std::floor(p.y() / 0.1f)),
                   static_cast<int>(std::floor(p.z() / 0.1f))});
  EXPECT_EQ(voxels.size(), out.size());
  EXPECT_EQ(out.size(), 20u * 20 * 4);
  EXPECT_TRUE(filter_cloud({}, CloudFilterParams{}).empty());
}

// Ours against pcl::VoxelGrid then pcl::RadiusOutlierRemoval: the same leaves in the same order,
// each centroid within float rounding (PCL sums a leaf's points in its sort's order, which is not
// stable; ours in input order), the same points kept.
TEST(CloudFilter, SameAsPclVoxelGridAndRadiusOutlierRemoval) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f), small(-0.08f, 0.08f);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<Eigen::Vector3f> pts;
    // surfaces, clusters of a few points, and lone points
    for (int i = 0; i < 8000; ++i) pts.emplace_back(u(rng), u(rng), 0.5f + 0.01f * u(rng));
    for (int c = 0; c < 60; ++c) {
      const Eigen::Vector3f centre(u(rng), u(rng), 1.5f + u(rng));
      const int size = c % 4;
      for (int i = 0; i <= size; ++i) pts.push_back(centre + Eigen::Vector3f(small(rng), small(rng), small(rng)));
    }
    CloudFilterParams params;
    params.leaf_size = trial % 2 ? 0.05 : 0.1;
    params.outlier_radius = 0.1 + 0.05 * trial;
    params.outlier_min_neighbors = 1 + trial % 4;
    CloudFilterStats a, b;
    const auto ours = filter_cloud(pts, params, &a);
    const auto ref = filter_cloud_pcl(pts, params, &b);
    EXPECT_EQ(a.after_voxel_grid, b.after_voxel_grid);
    EXPECT_EQ(a.after_outlier_removal, b.after_outlier_removal) << "trial " << trial;
    ASSERT_EQ(ours.size(), ref.size());
    for (std::size_t i = 0; i < ours.size(); ++i) EXPECT_LT((ours[i] - ref[i]).norm(), 1e-5f) << i;
    EXPECT_LT(a.after_outlier_removal, a.after_voxel_grid);
    // The voxel grid alone, on points of both signs, a leaf apart and on leaf boundaries.
    CloudFilterParams grid_only = params;
    grid_only.outlier_min_neighbors = 0;
    for (int i = 0; i < 500; ++i) pts.emplace_back(0.05f * static_cast<float>(i % 40 - 20), -1.0f, 0.0f);
    pts.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
    const auto grid = filter_cloud(pts, grid_only, &a);
    const auto grid_ref = filter_cloud_pcl(pts, grid_only, &b);
    EXPECT_EQ(a.input, pts.size());
    EXPECT_EQ(a.after_voxel_grid, b.after_voxel_grid);
    ASSERT_EQ(grid.size(), grid_ref.size());
    for (std::size_t i = 0; i < grid.size(); ++i) EXPECT_LT((grid[i] - grid_ref[i]).norm(), 1e-5f) << i;
  }
}

}  // namespace
}  // namespace vsearch::world
