// insert_cloud: single rays, max range, free ends, equality with OcTree::insertPointCloud,
// deltas replayed on a replica.
#include "test_util.hpp"

#include "vsearch/world_model/occupancy_map.hpp"

#include <gtest/gtest.h>

#include <random>

namespace vsearch::world {
namespace {

using test::finest_voxels;
using test::key_at;

// Origin at the centre of voxel (0, 0, 0), a point in the centre of voxel (20, 0, 0).
const Eigen::Vector3d kOrigin(0.025, 0.025, 0.025);

TEST(InsertCloud, SingleRayFreeAlongEndpointOccupied) {
  OccupancyMap map;
  const MapDelta d = map.insert_cloud(kOrigin, {Eigen::Vector3f(1.025f, 0.025f, 0.025f)}, 10.0);
  for (int x = 0; x < 20; ++x) EXPECT_EQ(map.state(key_at(x, 0, 0)), VoxelState::kFree) << x;
  EXPECT_EQ(map.state(key_at(20, 0, 0)), VoxelState::kOccupied);
  EXPECT_EQ(map.state(key_at(21, 0, 0)), VoxelState::kUnknown);
  EXPECT_EQ(map.state(key_at(-1, 0, 0)), VoxelState::kUnknown);
  EXPECT_EQ(map.state(key_at(5, 1, 0)), VoxelState::kUnknown);
  EXPECT_EQ(map.count(VoxelState::kFree), 20u);
  EXPECT_EQ(map.count(VoxelState::kOccupied), 1u);
  EXPECT_EQ(d.voxels.size(), 21u);
  EXPECT_EQ(d.state_changes, 21u);
  EXPECT_EQ(d.base_version, 0u);
  EXPECT_EQ(d.version, 1u);
  EXPECT_EQ(map.version(), 1u);
  Eigen::Vector3d mn, mx;
  ASSERT_TRUE(map.known_bounds(mn, mx));
  EXPECT_NEAR(mn.x(), 0.0, 1e-9);
  EXPECT_NEAR(mx.x(), 1.05, 1e-9);
  EXPECT_NEAR(mx.y(), 0.05, 1e-9);
  EXPECT_EQ(map.count(VoxelState::kUnknown), 0u);
  // The delta carries the new log-odds of each voxel.
  for (const auto& u : d.voxels) {
    EXPECT_FLOAT_EQ(u.log_odds, u.state == VoxelState::kOccupied
                                    ? octomap::logodds(0.7)
                                    : octomap::logodds(0.4));
  }
}

TEST(InsertCloud, MaxRangeCutsTheRayAndMarksFreeOnly) {
  OccupancyMap map;
  map.insert_cloud(kOrigin, {Eigen::Vector3f(1.025f, 0.025f, 0.025f)}, 0.5);
  // cut at 0.525 m: voxel 10 holds the cut end and is not marked
  for (int x = 0; x < 10; ++x) EXPECT_EQ(map.state(key_at(x, 0, 0)), VoxelState::kFree) << x;
  for (int x = 10; x <= 21; ++x) EXPECT_EQ(map.state(key_at(x, 0, 0)), VoxelState::kUnknown) << x;
  EXPECT_EQ(map.count(VoxelState::kOccupied), 0u);
}

TEST(InsertCloud, FreeEndsMarkFreeWithoutHit) {
  OccupancyMap map;
  map.insert_cloud(kOrigin, {}, 10.0, {Eigen::Vector3f(1.025f, 0.025f, 0.025f)});
  for (int x = 0; x < 20; ++x) EXPECT_EQ(map.state(key_at(x, 0, 0)), VoxelState::kFree) << x;
  EXPECT_EQ(map.state(key_at(20, 0, 0)), VoxelState::kUnknown);
  EXPECT_EQ(map.count(VoxelState::kOccupied), 0u);
}

TEST(InsertCloud, EndpointWinsOverFreePassInTheSameView) {
  OccupancyMap map;
  // the second ray passes through the first one's endpoint
  map.insert_cloud(kOrigin,
                   {Eigen::Vector3f(0.525f, 0.025f, 0.025f), Eigen::Vector3f(1.025f, 0.025f, 0.025f)},
                   10.0);
  EXPECT_EQ(map.state(key_at(10, 0, 0)), VoxelState::kOccupied);
  EXPECT_EQ(map.state(key_at(15, 0, 0)), VoxelState::kFree);
  EXPECT_EQ(map.state(key_at(20, 0, 0)), VoxelState::kOccupied);
}

TEST(InsertCloud, RepeatedObservationsClampAndStopChanging) {
  OccupancyMap map;
  const std::vector<Eigen::Vector3f> pts = {Eigen::Vector3f(0.525f, 0.025f, 0.025f)};
  std::size_t last = 1;
  for (int i = 0; i < 20; ++i) last = map.insert_cloud(kOrigin, pts, 10.0).voxels.size();
  EXPECT_EQ(last, 0u);  // everything clamped: no voxel changes
  EXPECT_EQ(map.version(), 20u);
  const auto* n = map.octree().search(key_at(10, 0, 0));
  ASSERT_NE(n, nullptr);
  EXPECT_FLOAT_EQ(n->getLogOdds(), map.octree().getClampingThresMaxLog());
  EXPECT_THROW(map.insert_cloud(Eigen::Vector3d(1e9, 0, 0), pts, 10.0), std::invalid_argument);
}

// Points around origin in a 6 x 6 x 3 m box, 30 % of them on a wall (several per voxel).
std::vector<Eigen::Vector3f> random_cloud(std::mt19937& rng, int n, const Eigen::Vector3d& origin) {
  std::uniform_real_distribution<float> ux(-3.0f, 3.0f), uz(-0.5f, 2.5f), ur(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f p(ux(rng), ux(rng), uz(rng));
    if (ur(rng) < 0.3f) p.x() = 2.0f + 0.01f * ur(rng);
    pts.push_back(p + Eigen::Vector3f(origin.x(), origin.y(), 0.0f));
  }
  return pts;
}

void expect_same_as_octomap(const OccupancyMap& ours, const octomap::OcTree& ref) {
  const auto a = finest_voxels(ours.octree());
  const auto b = finest_voxels(ref);
  ASSERT_EQ(a.size(), b.size());
  std::size_t diff_state = 0, diff_value = 0;
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    ASSERT_NE(it, b.end());
    const float thr = ref.getOccupancyThresLog();
    if ((v >= thr) != (it->second >= thr)) ++diff_state;
    if (v != it->second && ++diff_value < 4) {
      ADD_FAILURE() << "voxel " << std::get<0>(k) - 32768 << " " << std::get<1>(k) - 32768 << " "
                    << std::get<2>(k) - 32768 << ": ours " << v << ", OctoMap " << it->second;
    }
  }
  EXPECT_EQ(diff_state, 0u);
  EXPECT_EQ(diff_value, 0u);
}

// A plain OctoMap tree with the same sensor model and thresholds as an OccupancyMap.
void configure_like(octomap::OcTree& ref, const MapParams& params) {
  ref.setProbHit(params.prob_hit);
  ref.setProbMiss(params.prob_miss);
  ref.setClampingThresMin(params.clamp_min);
  ref.setClampingThresMax(params.clamp_max);
  ref.setOccupancyThres(params.occupancy_threshold);
}

TEST(InsertCloud, SameVoxelsAsOctomapInsertPointCloud) {
  std::mt19937 rng(42);
  MapParams params;
  OccupancyMap ours(params);
  octomap::OcTree ref(params.resolution);
  configure_like(ref, params);
  std::uniform_real_distribution<double> uo(-0.5, 0.5);
  for (int frame = 0; frame < 6; ++frame) {
    const Eigen::Vector3d origin(uo(rng), uo(rng), 1.0 + uo(rng));
    const auto pts = random_cloud(rng, 600, origin);
    const double max_range = frame % 2 == 0 ? 3.0 : -1.0;
    ours.insert_cloud(origin, pts, max_range);
    octomap::Pointcloud pc;
    for (const auto& p : pts) pc.push_back(p.x(), p.y(), p.z());
    ref.insertPointCloud(pc, octomap::point3d(origin.x(), origin.y(), origin.z()), max_range,
                         false, true);
    expect_same_as_octomap(ours, ref);
  }
  EXPECT_GT(ours.count(VoxelState::kFree), 1000u);
  EXPECT_GT(ours.count(VoxelState::kOccupied), 100u);
}

TEST(InsertCloud, HugeBoxTakesTheSparsePathSameAsOctomap) {
  // rays over a hundred metres and more: the frame's box is too large for stamps
  const std::vector<Eigen::Vector3f> pts = {{200.0f, 0.3f, 1.0f}, {-180.0f, 5.0f, 2.0f},
                                            {0.4f, 110.0f, 0.5f}, {3.0f, -150.0f, 4.0f},
                                            {1.0f, 1.0f, 1.0f},   {1.01f, 1.01f, 1.01f}};
  const Eigen::Vector3d origin(0.1, 0.2, 1.3);
  MapParams params;
  OccupancyMap ours(params);
  octomap::OcTree ref(params.resolution);
  configure_like(ref, params);
  octomap::Pointcloud pc;
  for (const auto& p : pts) pc.push_back(p.x(), p.y(), p.z());
  for (double max_range : {160.0, -1.0}) {  // the first cuts two rays (free only)
    ours.insert_cloud(origin, pts, max_range);
    ref.insertPointCloud(pc, octomap::point3d(origin.x(), origin.y(), origin.z()), max_range,
                         false, true);
    expect_same_as_octomap(ours, ref);
  }
  EXPECT_GT(ours.count(VoxelState::kFree), 10000u);
  EXPECT_EQ(ours.count(VoxelState::kOccupied), 5u);  // the last two points share a voxel
}

TEST(InsertCloud, IntoPrunedBlocksSameAsOctomap) {
  // A pruned free block (read back from a pruned .bt), then views that cut through it.
  octomap::OcTree seed(0.05);
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) seed.updateNode(key_at(x, y, z), false, true);
  seed.updateInnerOccupancy();
  seed.prune();
  ASSERT_LT(seed.size(), 100u);
  std::stringstream bt;
  seed.writeBinary(bt);
  OccupancyMap ours = OccupancyMap::from_bt_bytes(bt.str());
  std::stringstream bt2(bt.str());
  octomap::OcTree ref(0.1);
  const MapParams params;  // the same floats as ours (0.12f != 0.12)
  ref.setProbHit(params.prob_hit);
  ref.setProbMiss(params.prob_miss);
  ref.setClampingThresMin(params.clamp_min);  // before reading: leaves are read as clamps
  ref.setClampingThresMax(params.clamp_max);
  ASSERT_TRUE(ref.readBinary(bt2));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.6f);
  for (int frame = 0; frame < 4; ++frame) {
    std::vector<Eigen::Vector3f> pts;
    octomap::Pointcloud pc;
    for (int i = 0; i < 200; ++i) {
      Eigen::Vector3f p(u(rng), u(rng), u(rng));
      pts.push_back(p);
      pc.push_back(p.x(), p.y(), p.z());
    }
    const Eigen::Vector3d origin(0.8, 0.8, 0.8);
    ours.insert_cloud(origin, pts, -1.0);
    ref.insertPointCloud(pc, octomap::point3d(0.8f, 0.8f, 0.8f), -1.0, false, true);
    expect_same_as_octomap(ours, ref);
  }
}

TEST(Deltas, ReplicaFollowsTheSourceMap) {
  std::mt19937 rng(1234);
  OccupancyMap source;
  OccupancyMap replica;
  std::uniform_real_distribution<double> uo(-0.3, 0.3);
  for (int frame = 0; frame < 12; ++frame) {
    const Eigen::Vector3d origin(uo(rng), uo(rng), 1.2 + uo(rng));
    auto pts = random_cloud(rng, 400, origin);
    std::vector<Eigen::Vector3f> free_ends;
    for (int i = 0; i < 50; ++i) free_ends.push_back(random_cloud(rng, 1, origin)[0] * 2.0f);
    const MapDelta d = source.insert_cloud(origin, pts, 3.5, free_ends);
    EXPECT_EQ(d.base_version, replica.version());
    replica.apply_delta(d);
    EXPECT_EQ(replica.version(), source.version());
    ASSERT_TRUE(replica.same_voxels(source)) << "after frame " << frame;
    if (frame == 0) {
      EXPECT_EQ(d.state_changes, d.voxels.size());
    }
  }
  // A copy, pruned, still has the same voxels.
  OccupancyMap pruned = source;
  pruned.prune();
  EXPECT_LT(pruned.octree().size(), source.octree().size());
  EXPECT_TRUE(pruned.same_voxels(source));
  EXPECT_TRUE(source.same_voxels(pruned));
  EXPECT_EQ(pruned.count(VoxelState::kFree), source.count(VoxelState::kFree));
  // One more view that the replica misses: no longer the same.
  source.insert_cloud(Eigen::Vector3d(0, 0, 1), random_cloud(rng, 100, Eigen::Vector3d::Zero()), 3.0);
  EXPECT_FALSE(replica.same_voxels(source));
}

TEST(Deltas, WrongBaseVersionThrowsWithBothVersions) {
  OccupancyMap source, replica;
  const MapDelta d1 = source.insert_cloud(kOrigin, {Eigen::Vector3f(1.0f, 0.0f, 0.0f)}, 5.0);
  const MapDelta d2 = source.insert_cloud(kOrigin, {Eigen::Vector3f(0.0f, 1.0f, 0.0f)}, 5.0);
  try {
    replica.apply_delta(d2);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("version 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("version 0"), std::string::npos) << msg;
  }
  EXPECT_EQ(replica.version(), 0u);
  replica.apply_delta(d1);
  replica.apply_delta(d2);
  EXPECT_TRUE(replica.same_voxels(source));
  EXPECT_THROW(replica.apply_delta(d2), std::invalid_argument);
}

TEST(Map, CopyAndStateQueries) {
  OccupancyMap map;
  map.insert_cloud(kOrigin, {Eigen::Vector3f(1.025f, 0.025f, 0.025f)}, 10.0);
  OccupancyMap copy = map;
  EXPECT_TRUE(copy.same_voxels(map));
  EXPECT_EQ(copy.version(), map.version());
  EXPECT_EQ(map.state_at(Eigen::Vector3d(1.03, 0.01, 0.01)), VoxelState::kOccupied);
  EXPECT_EQ(map.state_at(Eigen::Vector3d(0.5, 0.01, 0.01)), VoxelState::kFree);
  EXPECT_EQ(map.state_at(Eigen::Vector3d(0.5, 0.5, 0.01)), VoxelState::kUnknown);
  EXPECT_EQ(map.state_at(Eigen::Vector3d(1e7, 0, 0)), VoxelState::kUnknown);
  EXPECT_FALSE(map.key_of(Eigen::Vector3d(1e7, 0, 0)).has_value());
  const auto k = map.key_of(Eigen::Vector3d(1.03, 0.01, 0.01));
  ASSERT_TRUE(k.has_value());
  EXPECT_TRUE(*k == key_at(20, 0, 0));
  EXPECT_TRUE(map.center_of(*k).isApprox(Eigen::Vector3d(1.025, 0.025, 0.025)));
  OccupancyMap moved = std::move(copy);
  EXPECT_TRUE(moved.same_voxels(map));
  OccupancyMap empty;
  Eigen::Vector3d mn, mx;
  EXPECT_FALSE(empty.known_bounds(mn, mx));
  EXPECT_EQ(empty.count(VoxelState::kFree), 0u);
  EXPECT_TRUE(empty.same_voxels(OccupancyMap()));
  EXPECT_FALSE(empty.same_voxels(map));
}

}  // namespace
}  // namespace vsearch::world
