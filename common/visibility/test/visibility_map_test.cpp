// The visibility map against the brute-force reference on small seeded random maps, the
// incremental update against a full recompute, pan wrap-around and the tilt limits.
#include "vsearch/visibility/visibility_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <tuple>

namespace vsearch::visibility {
namespace {

constexpr int kZero = 32768;  // key of coordinate 0

VisibilityParams small_params() {
  VisibilityParams p;
  p.rmin = 0.12;
  p.rmax = 0.6;
  p.z_head = 0.5;
  return p;  // 33 degrees: 22 x 11 bins
}

ConfigGrid small_grid(int nx = 23, int ny = 17) {
  ConfigGrid g;
  g.resolution = 0.05;
  g.key_x0 = kZero;
  g.key_y0 = kZero;
  g.nx = nx;
  g.ny = ny;
  return g;
}

std::vector<VoxelKey> random_voxels(std::mt19937& rng, int n, const ConfigGrid& g) {
  // Some voxels lie outside the grid (their spheres still reach into it).
  std::uniform_int_distribution<int> x(g.key_x0 - 8, g.key_x0 + g.nx + 8), y(g.key_y0 - 8, g.key_y0 + g.ny + 8),
      z(kZero - 2, kZero + 22);
  std::set<std::tuple<int, int, int>> seen;
  std::vector<VoxelKey> out;
  while (static_cast<int>(out.size()) < n) {
    VoxelKey v{x(rng), y(rng), z(rng)};
    if (seen.insert({v.x, v.y, v.z}).second) out.push_back(v);
  }
  return out;
}

TEST(VisibilityMap, DefaultBinsAreHalfTheFieldOfView) {
  VisibilityParams p;
  EXPECT_EQ(p.pan_bins(), 22);   // 360 / 16.5 = 21.8
  EXPECT_EQ(p.tilt_bins(), 11);  // 180 / 16.5 = 10.9
  p.n_pan = 20;
  p.n_tilt = 10;
  EXPECT_NEAR(p.pan_width() * 180 / M_PI, 18.0, 1e-12);
  EXPECT_NEAR(p.tilt_center(0) * 180 / M_PI, -81.0, 1e-12);
  EXPECT_NEAR(p.tilt_center(9) * 180 / M_PI, 81.0, 1e-12);
  VisibilityMap m(p, ConfigGrid::covering(0.05, 0.0, 0.0, 12.0, 6.0));
  EXPECT_EQ(m.grid().nx, 240);
  EXPECT_EQ(m.grid().ny, 120);
  EXPECT_EQ(m.configurations(), 5760000u);
}

TEST(VisibilityMap, EqualsBruteForceOnRandomMaps) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937 rng(seed);
    const ConfigGrid g = small_grid(20 + static_cast<int>(seed), 14 + static_cast<int>(seed));
    VisibilityParams p = small_params();
    if (seed % 2) {
      p.n_pan = 20;
      p.n_tilt = 10;
    }
    const auto voxels = random_voxels(rng, 150, g);
    VisibilityMap m(p, g);
    m.compute(voxels);
    const auto ref = brute_force_visibility(p, g, voxels);
    ASSERT_EQ(m.values().size(), ref.size());
    std::size_t differ = 0, nonzero = 0;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      differ += m.values()[i] != ref[i];
      nonzero += ref[i] != 0;
    }
    EXPECT_EQ(differ, 0u) << "seed " << seed;
    EXPECT_GT(nonzero, ref.size() / 10) << "the test map should light up many configurations";
    EXPECT_EQ(per_sphere_visibility(p, g, voxels), ref) << "seed " << seed;
  }
}

TEST(VisibilityMap, IncrementalEqualsFullAfterRandomDeltas) {
  std::mt19937 rng(7);
  const ConfigGrid g = small_grid();
  const VisibilityParams p = small_params();
  auto pool = random_voxels(rng, 400, g);
  std::vector<VoxelKey> current(pool.begin(), pool.begin() + 100);
  VisibilityMap inc(p, g);
  inc.compute(current);
  for (int step = 0; step < 12; ++step) {
    std::shuffle(current.begin(), current.end(), rng);
    const std::size_t n_removed = std::min<std::size_t>(current.size(), rng() % 30);
    std::vector<VoxelKey> removed(current.end() - static_cast<std::ptrdiff_t>(n_removed), current.end());
    current.resize(current.size() - n_removed);
    std::vector<VoxelKey> added;
    for (const auto& v : pool) {
      if (added.size() >= rng() % 40) break;
      if (std::find(current.begin(), current.end(), v) == current.end() &&
          std::find(removed.begin(), removed.end(), v) == removed.end())
        added.push_back(v);
    }
    current.insert(current.end(), added.begin(), added.end());
    inc.update(added, removed);
    VisibilityMap full(p, g);
    full.compute(current);
    ASSERT_EQ(inc.values(), full.values()) << "step " << step;
  }
  EXPECT_EQ(inc.values(), brute_force_visibility(p, g, current));
}

// Rows folded by 1, 2, 3 or 7 threads (more threads than some grids have rows): the same values
// as the reference, full and incremental.
TEST(VisibilityMap, EveryThreadCountGivesTheSameValues) {
  std::mt19937 rng(11);
  const VisibilityParams p = small_params();
  for (int ny : {5, 17}) {
    const ConfigGrid g = small_grid(23, ny);
    const auto voxels = random_voxels(rng, 200, g);
    const std::vector<VoxelKey> before(voxels.begin(), voxels.begin() + 120);
    const std::vector<VoxelKey> added(voxels.begin() + 120, voxels.end());
    const std::vector<VoxelKey> removed(voxels.begin(), voxels.begin() + 30);
    std::vector<VoxelKey> after(voxels.begin() + 30, voxels.end());
    const auto ref = brute_force_visibility(p, g, voxels);
    const auto ref_after = brute_force_visibility(p, g, after);
    for (int threads : {1, 2, 3, 7}) {
      VisibilityMap m(p, g);
      m.set_threads(threads);
      EXPECT_EQ(m.threads(), threads);
      m.compute(voxels);
      EXPECT_EQ(m.values(), ref) << threads << " threads, " << ny << " rows";
      m.compute(before);
      m.update(added, removed);
      EXPECT_EQ(m.values(), ref_after) << threads << " threads, " << ny << " rows, update";
    }
  }
  VisibilityMap m(p, small_grid());
  EXPECT_THROW(m.set_threads(-1), std::invalid_argument);
  EXPECT_THROW(m.set_threads(VisibilityMap::kMaxThreads + 1), std::invalid_argument);
  m.set_threads(0);
  EXPECT_GE(m.threads(), 1);
  EXPECT_LE(m.threads(), VisibilityMap::kDefaultThreads);
}

// Counts beyond 16 bits take the 32-bit rows: a full compute of 70,000 copies of one voxel, and an
// update that adds 40,000 copies and removes 33,000 of another (changes beyond +-32,767); the
// same values as the reference.
TEST(VisibilityMap, CountsBeyondSixteenBitsTakeTheWideRows) {
  const VisibilityParams p = small_params();
  const ConfigGrid g = small_grid(12, 9);
  const VoxelKey a{kZero + 6, kZero + 4, kZero + 9}, b{kZero + 3, kZero + 5, kZero + 12};
  std::vector<VoxelKey> many(70000, a);
  many.push_back(b);
  VisibilityMap m(p, g);
  m.compute(many);
  EXPECT_EQ(m.values(), brute_force_visibility(p, g, many));
  std::vector<VoxelKey> before(33000, b), added(40000, a), removed(33000, b);
  before.push_back(a);
  m.compute(before);
  m.update(added, removed);
  std::vector<VoxelKey> after(40001, a);
  EXPECT_EQ(m.values(), brute_force_visibility(p, g, after));
  EXPECT_GT(*std::max_element(m.values().begin(), m.values().end()), 40000u);
}

// Walls and floors: runs of voxels along x (the second-order path), some crossing the grid's edges.
TEST(VisibilityMap, RunsOfVoxelsEqualBruteForce) {
  std::mt19937 rng(11);
  const ConfigGrid g = small_grid(30, 12);
  const VisibilityParams p = small_params();
  std::uniform_int_distribution<int> x(g.key_x0 - 20, g.key_x0 + g.nx + 5), y(g.key_y0 - 6, g.key_y0 + g.ny + 6),
      z(kZero, kZero + 20), len(1, 25);
  std::set<std::tuple<int, int, int>> seen;
  std::vector<VoxelKey> voxels, removed;
  for (int r = 0; r < 30; ++r) {
    const int x0 = x(rng), y0 = y(rng), z0 = z(rng), n = len(rng);
    for (int i = 0; i < n; ++i)
      if (seen.insert({x0 + i, y0, z0}).second) voxels.push_back({x0 + i, y0, z0});
  }
  VisibilityMap m(p, g);
  m.compute(voxels);
  EXPECT_EQ(m.values(), brute_force_visibility(p, g, voxels));
  // Remove a run from the middle of a wall and part of another: still the reference.
  const std::vector<VoxelKey> before = voxels;
  removed.assign(voxels.begin() + 3, voxels.begin() + 40);
  voxels.erase(voxels.begin() + 3, voxels.begin() + 40);
  m.update({}, removed);
  EXPECT_EQ(m.values(), brute_force_visibility(p, g, voxels));
  m.update(removed, {});
  EXPECT_EQ(m.values(), brute_force_visibility(p, g, before));
}

// Moving to another grid keeps the stamps and gives the same values as a fresh map.
TEST(VisibilityMap, SetGridEqualsAFreshMap) {
  std::mt19937 rng(5);
  const ConfigGrid a = small_grid(20, 15);
  ConfigGrid b = small_grid(31, 12);
  b.key_x0 -= 4;
  const auto voxels = random_voxels(rng, 120, b);
  VisibilityMap m(small_params(), a);
  m.compute(voxels);
  m.set_grid(b);
  m.compute(voxels);
  EXPECT_EQ(m.values(), brute_force_visibility(small_params(), b, voxels));
  ConfigGrid c = b;
  c.resolution = 0.1;
  EXPECT_THROW(m.set_grid(c), std::invalid_argument);
}

// A voxel just beside the +x axis on either side of it: seen by the bins around pan 0
// (k = 0 and, across 360 degrees, k = n - 1), never by the opposite ones.
TEST(VisibilityMap, PanWrapsAroundZero) {
  VisibilityParams p = small_params();
  p.n_pan = 20;
  p.n_tilt = 10;
  const ConfigGrid g = small_grid(1, 1);
  for (int dy : {-1, 1}) {
    VisibilityMap m(p, g);
    m.compute({{kZero + 8, kZero + dy, kZero + 9}});  // 0.4 m ahead, ~7 degrees off the axis, at head height
    int seen = 0;
    for (int k = 0; k < 20; ++k)
      for (int j = 0; j < 10; ++j)
        if (m.at(0, 0, k, j)) {
          ++seen;
          EXPECT_TRUE(dy > 0 ? (k == 0 || k == 1) : (k == 0 || k == 19)) << "dy " << dy << " seen by pan bin " << k;
          EXPECT_TRUE(j == 4 || j == 5) << "tilt bin " << j;
        }
    EXPECT_EQ(seen, 4);
  }
}

// Straight below and straight above: only the lowest / highest tilt bin (tilt range ends at
// +-90 degrees); any pan.
TEST(VisibilityMap, TiltLimitsHoldVoxelsStraightBelowAndAbove) {
  VisibilityParams p = small_params();
  p.n_pan = 20;
  p.n_tilt = 10;
  const ConfigGrid g = small_grid(1, 1);
  for (int dz : {-6, 6}) {
    VisibilityMap m(p, g);
    // z_head 0.5 = top of layer kZero + 9 (centre 0.475): layer kZero + 9 + dz is |dz| - 0.5 voxels away.
    const int kz = kZero + (dz < 0 ? 9 + dz : 10 + dz - 1);
    m.compute({{kZero, kZero, kz}});
    std::uint32_t total = 0;
    for (int k = 0; k < 20; ++k)
      for (int j = 0; j < 10; ++j) {
        total += m.at(0, 0, k, j);
        if (m.at(0, 0, k, j)) {
          EXPECT_EQ(j, dz < 0 ? 0 : 9) << "dz " << dz;
        }
      }
    EXPECT_EQ(total, 2u) << "two pan bins around azimuth 0 (atan2(0, 0) = 0)";
  }
}

TEST(VisibilityMap, DistanceLimitsAreRminAndRmax) {
  VisibilityParams p = small_params();  // [0.12, 0.6]
  const ConfigGrid g = small_grid(1, 1);
  VisibilityMap m(p, g);
  // at head height (dz = -0.025): 0.1 m (too near), 0.3 m (in), 0.7 m (too far)
  for (auto [dx, in] : {std::pair{2, false}, {6, true}, {14, false}}) {
    m.compute({{kZero + dx, kZero, kZero + 9}});
    const auto& v = m.values();
    EXPECT_EQ(std::accumulate(v.begin(), v.end(), 0u) > 0, in) << "dx " << dx;
  }
}

TEST(VisibilityMap, BadParametersAreNamed) {
  VisibilityParams p;
  p.rmax = 0.2;
  p.rmin = 0.5;
  try {
    VisibilityMap m(p, small_grid());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rmax"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ConfigGrid::covering(0.05, 0, 0, std::nan(""), 1), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::visibility
