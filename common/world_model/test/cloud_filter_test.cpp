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

}  // namespace
}  // namespace vsearch::world
