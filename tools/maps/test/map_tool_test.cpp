// Tests of vsearch_map_making and build/bin/vsearch_maps on a small synthetic map made here (a
// 4 x 4 m floor at 0.1 m with a wall and free air above; no shared data needed): each variant does
// what it says, the outdoor map has ground under every column, an open centre and is deterministic,
// and the executable's bad-input exits (code 2, the message naming the argument or the file).
#include "map_making.hpp"

#include <octomap/OcTree.h>

#include "tool_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>


namespace fs = std::filesystem;
namespace vm = vsearch::maps;
using octomap::OcTree;
using octomap::OcTreeKey;

namespace {

constexpr double kRes = 0.1;
constexpr double kPi = 3.14159265358979323846;

// Floor: occupied voxels with centres x, y in 0.05 .. 3.95, z 0.05. Wall: the row y = 3.95, z up to
// 1.95. Free air: z 0.15 .. 2.05 over the rest of the floor.
vm::MapPtr small_map() {
  vm::MapPtr t = vm::new_map(kRes);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = 0.05 + i * kRes, y = 0.05 + j * kRes;
      t->updateNode(octomap::point3d(float(x), float(y), 0.05f), true, true);
      for (int k = 1; k <= 20; ++k)
        t->updateNode(octomap::point3d(float(x), float(y), float(0.05 + k * kRes)), j == 39 && k < 20, true);
    }
  t->updateInnerOccupancy();
  t->prune();
  return t;
}

struct Voxel {
  double x, y, z;
  bool occupied;
};

// Every finest voxel of the tree, with its centre.
std::vector<Voxel> voxels(const OcTree& t) {
  std::vector<Voxel> out;
  const unsigned depth = t.getTreeDepth();
  for (auto it = t.begin_leafs(); it != t.end_leafs(); ++it) {
    const OcTreeKey base = it.getIndexKey();
    const int n = 1 << (depth - it.getDepth());
    const bool occ = t.isNodeOccupied(*it);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int c = 0; c < n; ++c)
          out.push_back({t.keyToCoord(static_cast<octomap::key_type>(base[0] + a)),
                         t.keyToCoord(static_cast<octomap::key_type>(base[1] + b)),
                         t.keyToCoord(static_cast<octomap::key_type>(base[2] + c)), occ});
  }
  return out;
}

// The lowest occupied voxel centre per (x, y) column (keys), occupied only.
std::map<std::pair<int, int>, double> floor_heights(const OcTree& t) {
  std::map<std::pair<int, int>, double> out;
  for (const auto& v : voxels(t)) {
    if (!v.occupied) continue;
    const auto k = std::make_pair(static_cast<int>(std::lround(v.x / kRes - 0.5)), static_cast<int>(std::lround(v.y / kRes - 0.5)));
    auto it = out.find(k);
    if (it == out.end() || v.z < it->second) out[k] = v.z;
  }
  return out;
}

// The .bt file's bytes (through write_map, which keeps OctoMap's chatter off stderr).
std::string bytes(OcTree& t) {
  const fs::path file = fs::temp_directory_path() / ("vsearch_map_tool_test_bytes_" + std::to_string(::getpid()) + ".bt");
  vm::write_map(t, file.string());
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  fs::remove(file);
  return s.str();
}

// The least-squares slope dz/dx of the occupied voxels with y in [1, 3] (the floor, not the wall).
double floor_slope(const OcTree& t) {
  double sx = 0, sz = 0, sxx = 0, sxz = 0, n = 0;
  for (const auto& v : voxels(t))
    if (v.occupied && v.y > 1 && v.y < 3) {
      sx += v.x;
      sz += v.z;
      sxx += v.x * v.x;
      sxz += v.x * v.z;
      n += 1;
    }
  return (n * sxz - sx * sz) / (n * sxx - sx * sx);
}

using vsearch::tool_test::Result;

Result run(const std::string& args) { return vsearch::tool_test::run(std::string(VSEARCH_MAPS_BIN), args); }

fs::path temp_dir() { return vsearch::tool_test::temp_dir("vsearch_map_tool_test"); }

TEST(MapInfo, CountsTheSmallMap) {
  const auto t = small_map();
  const auto info = vm::map_info(*t);
  EXPECT_DOUBLE_EQ(info.resolution, kRes);
  EXPECT_EQ(info.occupied, 40u * 40u + 40u * 19u);
  EXPECT_EQ(info.free, 40u * 40u * 20u - 40u * 19u);
  EXPECT_NEAR(info.min_occupied_z, 0.05, 1e-6);
  EXPECT_NEAR(info.max_occupied_z, 1.95, 1e-6);
  EXPECT_NEAR(info.min[0], 0, 1e-6);
  EXPECT_NEAR(info.max[0], 4, 1e-6);
  EXPECT_NEAR(info.max[2], 2.1, 1e-6);
  std::uint64_t hist = 0;
  for (const auto& [bin, n] : info.z_histogram) hist += n;
  EXPECT_EQ(hist, info.occupied);
  EXPECT_EQ(info.z_histogram.front().first, 0);  // the floor, in [0, 0.25)
  EXPECT_EQ(info.z_histogram.front().second, 40u * 40u + 40u);
}

TEST(Variant, ShiftMovesTheMapDown) {
  const auto t = small_map();
  std::string what;
  const auto s = vm::shift_z(*t, -0.5, &what);
  const auto a = vm::map_info(*t), b = vm::map_info(*s);
  EXPECT_NEAR(b.min_occupied_z - a.min_occupied_z, -0.5, 1e-6);
  EXPECT_NEAR(b.min[2] - a.min[2], -0.5, 1e-6);
  EXPECT_EQ(a.occupied, b.occupied);
  EXPECT_EQ(a.free, b.free);
  EXPECT_NE(what.find("-0.500"), std::string::npos) << what;
}

TEST(Variant, TiltTiltsTheFloor) {
  const auto t = small_map();
  for (const double deg : {1.0, 10.0}) {
    const auto s = vm::tilt_about_y(*t, deg);
    // Across the 4 m floor the height changes by 4 tan(A), within one voxel; it falls towards +x.
    EXPECT_NEAR(floor_slope(*s) * 4, -4 * std::tan(deg * kPi / 180), kRes) << deg << " deg";
    const auto a = vm::map_info(*t), b = vm::map_info(*s);
    EXPECT_NEAR(double(b.occupied), double(a.occupied), 0.03 * double(a.occupied)) << deg << " deg";
  }
  // 1 degree: the floor's columns stay within two voxel layers.
  const auto heights = floor_heights(*vm::tilt_about_y(*t, 1.0));
  double lo = 1e9, hi = -1e9;
  for (const auto& [k, z] : heights) {
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  EXPECT_LE(hi - lo, kRes + 1e-6);
}

TEST(Variant, StrayAddsIsolatedVoxelsBelowTheFloor) {
  auto t = small_map();
  const auto before = vm::map_info(*t);
  std::mt19937_64 rng(5);
  const std::size_t placed = vm::add_stray(*t, 30, 1.0, rng);
  EXPECT_EQ(placed, 30u);
  const auto after = vm::map_info(*t);
  EXPECT_EQ(after.occupied, before.occupied + 30);
  std::vector<Voxel> below;
  for (const auto& v : voxels(*t))
    if (v.occupied && v.z < 0.05 - 1e-6) below.push_back(v);
  ASSERT_EQ(below.size(), 30u);
  for (const auto& v : below) {
    EXPECT_GE(v.z, 0.05 - 1.0 - kRes / 2 - 1e-6);
    EXPECT_LE(v.z, 0.05 - 0.1 + kRes / 2 + 1e-6);
    EXPECT_GE(v.x, 0);
    EXPECT_LE(v.x, 4);
    for (const auto& w : below)  // isolated: no other stray among the 26 neighbours
      if (&v != &w) {
        EXPECT_FALSE(std::abs(v.x - w.x) < 1.5 * kRes && std::abs(v.y - w.y) < 1.5 * kRes && std::abs(v.z - w.z) < 1.5 * kRes);
      }
  }
}

TEST(Variant, UnevenMovesTilesByWholeVoxelsWithinAmp) {
  const auto t = small_map();
  std::mt19937_64 rng(7);
  const auto u = vm::make_uneven(*t, 0.3, 1.0, rng);
  const auto a = vm::map_info(*t), b = vm::map_info(*u);
  EXPECT_EQ(a.occupied, b.occupied);
  EXPECT_EQ(a.free, b.free);
  std::map<std::pair<int, int>, std::set<long>> tile_offsets;  // tile -> offsets in voxels
  for (const auto& [k, z] : floor_heights(*u)) {
    const double steps = (z - 0.05) / kRes;
    EXPECT_NEAR(steps, std::round(steps), 1e-6);  // whole voxels
    EXPECT_LE(std::abs(z - 0.05), 0.3 + 1e-6);    // within AMP
    tile_offsets[{k.first / 10, k.second / 10}].insert(std::lround(steps));
  }
  EXPECT_EQ(tile_offsets.size(), 16u);
  std::set<long> all;
  for (const auto& [tile, offs] : tile_offsets) {
    EXPECT_EQ(offs.size(), 1u) << "a tile moves as one";
    all.insert(offs.begin(), offs.end());
  }
  EXPECT_GT(all.size(), 1u) << "tiles have their own offsets";
  // Same seed, same map.
  std::mt19937_64 rng2(7);
  EXPECT_EQ(bytes(*u), bytes(*vm::make_uneven(*t, 0.3, 1.0, rng2)));
}

TEST(Variant, EmptyRegionLeavesNoNodeWithinR) {
  const auto t = small_map();
  std::string what;
  const auto e = vm::empty_region(*t, 2.0, 2.0, 1.0, &what);
  std::uint64_t inside = 0;
  for (const auto& v : voxels(*t)) inside += std::hypot(v.x - 2, v.y - 2) <= 1.0;
  ASSERT_GT(inside, 0u);
  for (const auto& v : voxels(*e)) ASSERT_GT(std::hypot(v.x - 2, v.y - 2), 1.0) << v.x << " " << v.y << " " << v.z;
  const auto a = vm::map_info(*t), b = vm::map_info(*e);
  EXPECT_EQ(a.occupied + a.free - b.occupied - b.free, inside);
  EXPECT_NE(what.find(std::to_string(inside) + " voxels deleted"), std::string::npos) << what;
  const auto c = vm::xy_centre(*t);
  EXPECT_NEAR(c.first, 2.0, 1e-6);
  EXPECT_NEAR(c.second, 2.0, 1e-6);
}

vm::OutdoorOptions small_outdoor(std::uint64_t seed) {
  vm::OutdoorOptions o;
  o.size_x = 40;
  o.size_y = 40;
  o.size_z = 10;
  o.resolution = 0.2;
  o.buildings = 2;
  o.trees = 5;
  o.seed = seed;
  return o;
}

TEST(Outdoor, GroundEverywhereOpenCentreDeterministic) {
  const auto o = small_outdoor(3);
  vm::OutdoorLayout layout;
  const auto m = vm::make_outdoor(o, &layout);
  EXPECT_EQ(layout.buildings.size(), 2u);
  EXPECT_EQ(layout.trees.size(), 5u);
  for (const auto& b : layout.buildings) {
    const double dx = std::max({b.x0, -b.x1, 0.0}), dy = std::max({b.y0, -b.y1, 0.0});
    EXPECT_GE(std::hypot(dx, dy), 8.0);
    EXPECT_GE(b.x1 - b.x0, 6.0 - 0.2 - 1e-6);
    EXPECT_LE(b.top_z, o.size_z + 1e-6);
  }
  for (const auto& tr : layout.trees) EXPECT_GE(std::hypot(tr.x, tr.y), 5.0 + tr.crown_radius - 1e-6);

  const double res = o.resolution;
  const int kz_lo = m->coordToKey(-o.hills - 1 + res / 2), kz_hi = m->coordToKey(o.size_z - res / 2);
  int columns = 0, open_columns = 0;
  double steepest = 0;
  for (double x = -o.size_x / 2 + res / 2; x < o.size_x / 2; x += res)
    for (double y = -o.size_y / 2 + res / 2; y < o.size_y / 2; y += res) {
      ++columns;
      const double ground = layout.terrain.height(x, y);
      steepest = std::max(steepest, layout.terrain.slope(x, y));
      ASSERT_LE(std::abs(ground), o.hills + 1e-9);
      bool ground_found = false, above = false;
      const OcTreeKey kx = m->coordToKey(x, y, 0.0);
      for (int kz = kz_lo; kz <= kz_hi; ++kz) {
        const OcTreeKey k(kx[0], kx[1], static_cast<octomap::key_type>(kz));
        const auto* node = m->search(k);
        if (!node || !m->isNodeOccupied(node)) continue;
        const double z = m->keyToCoord(k[2]);
        if (std::abs(z - ground) <= res) ground_found = true;
        if (z > ground + 0.5) above = true;
      }
      ASSERT_TRUE(ground_found) << "no ground under (" << x << ", " << y << ")";
      if (std::hypot(x, y) < 5.0 - res) {
        ++open_columns;
        ASSERT_FALSE(above) << "an obstacle in the open centre at (" << x << ", " << y << ")";
        const auto* air = m->search(x, y, ground + 1.0);
        ASSERT_TRUE(air && !m->isNodeOccupied(air)) << "no free air at (" << x << ", " << y << ")";
      }
    }
  EXPECT_EQ(columns, 200 * 200);
  EXPECT_GT(open_columns, 1500);
  EXPECT_LT(steepest, 0.05);
  const auto info = vm::map_info(*m);
  EXPECT_GE(info.min[2], -o.hills - 1 - 1e-6);
  EXPECT_LE(info.max[2], o.size_z + 1e-6);
  EXPECT_NEAR(info.min[0], -20, 1e-6);
  EXPECT_NEAR(info.max[0], 20, 1e-6);

  EXPECT_EQ(bytes(*m), bytes(*vm::make_outdoor(small_outdoor(3))));
  EXPECT_NE(bytes(*m), bytes(*vm::make_outdoor(small_outdoor(4))));
}

TEST(Tool, WritesAVariantAndRejectsBadInput) {
  const fs::path dir = temp_dir();
  const std::string in = (dir / "small.bt").string(), out = (dir / "down.bt").string();
  auto t = small_map();
  vm::write_map(*t, in);

  Result r = run("variant " + in + " " + out + " --shift-z -0.5 --stray 5 --seed 2");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  const auto d = vm::read_map(out);
  const double lowest = vm::map_info(*d).min_occupied_z;  // a stray below the moved floor (0.05 - 0.5)
  EXPECT_LT(lowest, 0.05 - 0.5 - 0.1 + 1e-6);
  EXPECT_GT(lowest, 0.05 - 0.5 - 1.0 - 0.1);

  r = run("info " + out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("resolution  0.1 m"), std::string::npos) << r.out;

  const std::string missing = (dir / "missing.bt").string();
  r = run("variant " + missing + " " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(missing), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;

  r = run("variant " + in + " " + out + " --tilt-deg nan");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--tilt-deg"), std::string::npos) << r.out;

  r = run("variant " + in + " " + out + " --empty-region 1,x");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--empty-region"), std::string::npos) << r.out;

  r = run("outdoor " + out + " --size 40,40");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--size"), std::string::npos) << r.out;

  r = run("info " + in + ".txt");
  EXPECT_EQ(r.code, 2) << r.out;
  fs::remove_all(dir);
}

}  // namespace
