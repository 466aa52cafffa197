// Coverage: the environment's unknown share kept from deltas equals the one counted on the whole
// map, falls as views come in, and the observable mask counts only its own voxels.
#include "vsearch/world_model/coverage.hpp"

#include <gtest/gtest.h>

namespace vsearch::world {
namespace {

std::vector<Eigen::Vector3f> wall(float x, int n) {  // points on a wall x = const, in front of the origin
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) pts.emplace_back(x, -0.5f + 1.0f * i / n, 0.2f + 1.0f * j / n);
  return pts;
}

TEST(Coverage, FromDeltasAsFromTheWholeMap) {
  const Box room{{-1.0, -1.0, 0.0}, {3.0, 1.0, 1.5}};
  Coverage inc(room, 0.05);
  EXPECT_EQ(inc.voxels(), 80u * 40u * 30u);
  EXPECT_DOUBLE_EQ(inc.unknown_percent(), 100.0);
  EXPECT_DOUBLE_EQ(inc.observable_unknown_percent(), -1.0);
  OccupancyMap map;
  std::uint64_t revealed = 0;
  double last = 100.0;
  for (float x : {1.0f, 2.0f, 2.5f}) {
    const MapDelta d = map.insert_cloud({0.0, 0.0, 0.7}, wall(x, 30), -1);
    const auto r = inc.apply(d);
    revealed += r;
    EXPECT_GT(r, 0u);
    EXPECT_LT(inc.unknown_percent(), last);
    last = inc.unknown_percent();
  }
  Coverage whole(room, 0.05);
  whole.rebuild(map);
  EXPECT_EQ(whole.known(), inc.known());
  EXPECT_EQ(inc.known(), revealed);
  // A voxel once known is not counted again.
  const MapDelta again = map.insert_cloud({0.0, 0.0, 0.7}, wall(1.0f, 30), -1);
  EXPECT_EQ(inc.apply(again), 0u);
}

TEST(Coverage, MaskCountsItsVoxelsOnly) {
  const Box room{{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}};
  Coverage c(room, 0.05);
  octomap::OcTree mask(0.05);
  for (int i = 0; i < 10; ++i) mask.updateNode(0.025 + 0.05 * i, 0.525, 0.525, true);  // a row of 10 voxels
  mask.updateNode(5.0, 5.0, 5.0, true);                                               // outside the room
  c.set_mask(mask);
  EXPECT_DOUBLE_EQ(c.observable_unknown_percent(), 100.0);
  MapDelta d;
  for (int i = 0; i < 5; ++i) {
    VoxelUpdate v;
    v.key = mask.coordToKey(0.025 + 0.05 * i, 0.525, 0.525);
    v.state = VoxelState::kFree;
    d.voxels.push_back(v);
  }
  EXPECT_EQ(c.apply(d), 5u);
  EXPECT_DOUBLE_EQ(c.observable_unknown_percent(), 50.0);
  EXPECT_THROW(c.set_mask(octomap::OcTree(0.1)), std::invalid_argument);
  EXPECT_THROW(Coverage(Box{{0, 0, 0}, {0, 1, 1}}, 0.05), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::world
