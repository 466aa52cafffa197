// Visibility map benchmarks, each beside its baseline in the same run:
//   BM_VisibilityMap/baseline      the paper's method (§II-C): for every boundary voxel, visit every
//                                  configuration of its visibility sphere
//   BM_VisibilityMap/ours          VisibilityMap::compute (stamps + row difference arrays)
//   BM_VisibilityMapIncremental    VisibilityMap::update with one view's boundary change, beside
//                                  a full recompute of the new map
//   BM_LocalMaxima                 non-maximum suppression 9 x 9 x 3 x 3 over the reachable area
//   BM_RealMap_VisibilityMap/*     the same on the real office map fr_079.bt
// The paper's case: deploy/scenes/lab.json (12 x 6 x 3 m) at 5 cm, mapped from the robot's start
// until it has ~14,500 boundary voxels; configurations 240 x 120 x 200 (20 pan x 10 tilt bins of
// 18 degrees), Rmin 0.5 m, Rmax 3 m, visual plane 1.4 m. One core (the library is single-threaded).
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/visibility/visibility_map.hpp"
#include "vsearch/world_model/cloud_filter.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace {

using namespace vsearch;
using visibility::ConfigGrid;
using visibility::VisibilityMap;
using visibility::VisibilityParams;
using visibility::VoxelKey;

std::vector<VoxelKey> boundary_keys(const world::OccupancyMap& map) {
  const auto view = world::DenseView::of_known(map);
  const auto& o = view.origin_key();
  std::vector<VoxelKey> out;
  for (const auto& v : world::boundary_voxels(view)) out.push_back({o[0] + v.x(), o[1] + v.y(), o[2] + v.z()});
  return out;
}

struct LabCase {
  std::string error;
  VisibilityParams params;
  ConfigGrid grid;
  std::vector<VoxelKey> boundary;        // the paper's case
  std::vector<VoxelKey> added, removed;  // the next view's change
  std::vector<VoxelKey> next_boundary;
};

const LabCase& lab_case() {
  static const LabCase c = [] {
    LabCase lc;
    try {
      const auto scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
      lc.params.n_pan = 20;
      lc.params.n_tilt = 10;
      lc.params.rmin = 0.5;
      lc.params.rmax = 3.0;
      lc.params.z_head = 1.4;
      lc.grid = ConfigGrid::covering(0.05, scene.bounds_min().x(), scene.bounds_min().y(), scene.bounds_max().x(),
                                     scene.bounds_max().y());
      sim::DepthCameraParams cam;
      world::OccupancyMap map;
      const auto& s = scene.robot_start();
      std::uint64_t id = 1;
      auto insert = [&](double pan_deg, double tilt) {
        const auto pose = core::sensor_pose({s.x, s.y, s.yaw + pan_deg * M_PI / 180, tilt}, 1.4);
        const auto f = sim::render_depth(scene, pose, cam, id++);
        map.insert_cloud(pose.translation(), world::filter_cloud(f.points, {}), cam.max_range, f.free_ends);
      };
      // The first views of a look-around, a few degrees apart, until ~14,500 boundary voxels.
      double pan = 0;
      insert(pan, -0.25);
      while ((lc.boundary = boundary_keys(map)).size() < 14500) insert(pan += 4, -0.25);
      // The next view of the look-around (30 degrees on).
      insert(pan + 30, -0.25);
      lc.next_boundary = boundary_keys(map);
      std::set<std::tuple<int, int, int>> before, after;
      for (const auto& v : lc.boundary) before.insert({v.x, v.y, v.z});
      for (const auto& v : lc.next_boundary) after.insert({v.x, v.y, v.z});
      for (const auto& v : lc.next_boundary)
        if (!before.count({v.x, v.y, v.z})) lc.added.push_back(v);
      for (const auto& v : lc.boundary)
        if (!after.count({v.x, v.y, v.z})) lc.removed.push_back(v);
    } catch (const std::exception& e) {
      lc.error = e.what();
    }
    return lc;
  }();
  return c;
}

void counters(benchmark::State& state, const LabCase& c, const VisibilityMap& m) {
  state.counters["boundary_voxels"] = benchmark::Counter(static_cast<double>(c.boundary.size()));
  state.counters["configurations"] = benchmark::Counter(static_cast<double>(m.configurations()));
}

void BM_VisibilityMap_baseline(benchmark::State& state) {
  const LabCase& c = lab_case();
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  VisibilityMap ours(c.params, c.grid);
  ours.compute(c.boundary);
  for (auto _ : state) {
    auto v = visibility::per_sphere_visibility(c.params, c.grid, c.boundary);
    benchmark::DoNotOptimize(v.data());
    state.PauseTiming();
    if (v != ours.values()) state.SkipWithError("baseline and ours differ");
    state.ResumeTiming();
  }
  counters(state, c, ours);
}

void BM_VisibilityMap_ours(benchmark::State& state) {
  const LabCase& c = lab_case();
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  VisibilityMap m(c.params, c.grid);
  m.compute(c.boundary);  // builds the layer stamps once (cached per map)
  for (auto _ : state) {
    m.compute(c.boundary);
    benchmark::DoNotOptimize(m.values().data());
  }
  counters(state, c, m);
}

void BM_VisibilityMapIncremental(benchmark::State& state) {
  const LabCase& c = lab_case();
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  const bool full = state.range(0) == 1;
  VisibilityMap m(c.params, c.grid);
  m.compute(c.next_boundary);
  m.compute(c.boundary);
  VisibilityMap check(c.params, c.grid);
  check.compute(c.next_boundary);
  for (auto _ : state) {
    if (full) {
      m.compute(c.next_boundary);
    } else {
      m.update(c.added, c.removed);
    }
    state.PauseTiming();
    if (m.values() != check.values()) state.SkipWithError("incremental differs from a full recompute");
    m.compute(c.boundary);
    state.ResumeTiming();
  }
  state.SetLabel(full ? "full recompute of the new map" : "update(added, removed)");
  state.counters["added"] = benchmark::Counter(static_cast<double>(c.added.size()));
  state.counters["removed"] = benchmark::Counter(static_cast<double>(c.removed.size()));
  counters(state, c, m);
}

}  // namespace

BENCHMARK(BM_VisibilityMap_baseline)->Name("BM_VisibilityMap/baseline")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_VisibilityMap_ours)->Name("BM_VisibilityMap/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMapIncremental)->Name("BM_VisibilityMapIncremental/ours")->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMapIncremental)->Name("BM_VisibilityMapIncremental/full")->Arg(1)->Unit(benchmark::kMillisecond);
namespace {
std::size_t xruns(std::vector<VoxelKey> v) {
  std::sort(v.begin(), v.end(), [](const VoxelKey& a, const VoxelKey& b) { return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x); });
  std::size_t runs = 0;
  for (std::size_t i = 0; i < v.size(); ++i) runs += i == 0 || v[i].z != v[i-1].z || v[i].y != v[i-1].y || v[i].x != v[i-1].x + 1;
  return runs;
}
void BM_Runs(benchmark::State& state) {
  const LabCase& c = lab_case();
  for (auto _ : state) {}
  state.counters["runs_boundary"] = xruns(c.boundary);
  state.counters["runs_added"] = xruns(c.added);
  state.counters["runs_removed"] = xruns(c.removed);
}
}
BENCHMARK(BM_Runs);
