// Visibility map benchmarks, each beside its baseline in the same run:
//   BM_VisibilityMap/baseline      the paper's method (§II-C): for every boundary voxel, visit every
//                                  configuration of its visibility sphere
//   BM_VisibilityMap/ours          VisibilityMap::compute (stamps + row difference arrays), rows
//                                  over the machine's cores (up to 4); /ours_1_thread on one
//   BM_VisibilityMapIncremental    VisibilityMap::update with one view's boundary change, beside
//                                  a full recompute of the new map (/ours_1_thread: one thread)
//   BM_VisibilityMapIncremental/lookaround_36_views   every view of a 36-view look-around in turn
//   BM_LocalMaxima                 non-maximum suppression 9 x 9 x 3 x 3 over the reachable area
//                                  (/ours_1_thread: one thread)
//   BM_LocalMaxima/baseline        the same rule by scanning each configuration's whole window
//                                  (both over all configurations; /ours_reachable: the reachable area)
//   BM_Projection/ours             the 2D projection on the ground model, as the service makes it for
//                                  each map version (beside the flat one: /flat_baseline)
//   BM_RealMap_*                   the same on the real office map fr_079.bt (the per-sphere
//                                  baseline there on every 64th boundary voxel, beside ours on the
//                                  same sample: on all of them it would take minutes)
// The paper's case: deploy/scenes/lab.json (12 x 6 x 3 m) at 5 cm, mapped from the robot's start
// until it has ~14,500 boundary voxels; configurations 240 x 120 x 200 (20 pan x 10 tilt bins of
// 18 degrees), Rmin 0.5 m, Rmax 3 m, visual plane 1.4 m. The visibility map folds its rows on
// the machine's cores (VisibilityMap::set_threads, up to 4), the local maxima their rows likewise
// (LocalMaximaParams::threads); the /ours_1_thread rows are the same on one thread.
// The reachable area (for local maxima) is taken from the most open free place of each map.
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/visibility/boundary_tracker.hpp"
#include "vsearch/visibility/local_maxima.hpp"
#include "vsearch/visibility/reachable.hpp"
#include "vsearch/visibility/visibility_map.hpp"
#include "vsearch/world_model/cloud_filter.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include "lab_look_around.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <stdexcept>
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

// One benchmark case: a map's boundary voxels, the change one more view makes, the reachable area.
struct Case {
  std::string error;
  VisibilityParams params;
  ConfigGrid grid;
  std::vector<VoxelKey> boundary;
  std::vector<VoxelKey> added, removed;  // the next view's change
  std::vector<VoxelKey> next_boundary;
  std::vector<std::uint8_t> reachable;
  double robot_x = 0, robot_y = 0;
};

VisibilityParams paper_params(double z_head) {
  VisibilityParams p;
  p.n_pan = 20;  // the paper's 200 orientations: 20 x 10 bins of 18 degrees
  p.n_tilt = 10;
  p.rmin = 0.5;
  p.rmax = 3.0;
  p.z_head = z_head;
  return p;
}

void finish_case(Case& c, world::OccupancyMap& map, double z_floor, const std::function<void()>& next_view) {
  c.boundary = boundary_keys(map);
  // The 2D projection over the configuration grid (the robot's own column is unknown).
  const double h = c.grid.resolution / 2;
  const world::Grid2D g2 = world::project_obstacles(
      world::DenseView::of(map, world::Box{{c.grid.x_of(0) - h, c.grid.y_of(0) - h, z_floor},
                                           {c.grid.x_of(c.grid.nx - 1) + h, c.grid.y_of(c.grid.ny - 1) + h,
                                            c.params.z_head}}),
      z_floor, c.params.z_head);
  // The robot in the most open place it could be (the largest reachable area on a 0.5 m lattice).
  std::size_t best = 0;
  for (int iy = 0; iy < c.grid.ny; iy += 10)
    for (int ix = 0; ix < c.grid.nx; ix += 10) {
      auto a = visibility::reachable_area(g2, c.grid, c.grid.x_of(ix), c.grid.y_of(iy));
      if (a.ok() && a.cells > best && g2.at(static_cast<int>((c.grid.x_of(ix) - g2.origin_x) / g2.resolution),
                                             static_cast<int>((c.grid.y_of(iy) - g2.origin_y) / g2.resolution)) ==
                                          world::Cell2D::kFree) {
        best = a.cells;
        c.robot_x = c.grid.x_of(ix);
        c.robot_y = c.grid.y_of(iy);
        c.reachable = std::move(a.mask);
      }
    }
  if (best == 0) throw std::runtime_error("no free place in the map");
  next_view();
  c.next_boundary = boundary_keys(map);
  std::set<std::tuple<int, int, int>> before, after;
  for (const auto& v : c.boundary) before.insert({v.x, v.y, v.z});
  for (const auto& v : c.next_boundary) after.insert({v.x, v.y, v.z});
  for (const auto& v : c.next_boundary)
    if (!before.count({v.x, v.y, v.z})) c.added.push_back(v);
  for (const auto& v : c.boundary)
    if (!after.count({v.x, v.y, v.z})) c.removed.push_back(v);
}

const Case& lab_case() {
  static const Case c = [] {
    Case lc;
    try {
      const auto scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
      lc.params = paper_params(1.4);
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
      // The first views of a look-around: at the floor in front (so that the robot has
      // somewhere to go), then ahead a few degrees apart until ~14,500 boundary voxels; then the
      // next view of the look-around, 30 degrees on.
      double pan = 0;
      insert(pan, -1.2);
      insert(pan, -0.7);
      while (boundary_keys(map).size() < 14500) insert(pan += 4, -0.25);
      finish_case(lc, map, 0.05, [&] { insert(pan + 30, -0.25); });
    } catch (const std::exception& e) {
      lc.error = e.what();
    }
    return lc;
  }();
  return c;
}

// The real office map: configurations over its whole x-y extent; "one view" rendered in the map
// itself (a sim scene over the octree) from the robot's place and inserted.
const std::string kRealMap = VSEARCH_DATA_DIR "/maps/fr_079.bt";
const Case& real_case() {
  static const Case c = [] {
    Case rc;
    try {
      if (!std::filesystem::exists(kRealMap)) throw std::runtime_error(kRealMap + " missing");
      world::OccupancyMap map = world::OccupancyMap::load_bt(kRealMap);
      Eigen::Vector3d lo, hi;
      map.known_bounds(lo, hi);
      const double z_floor = 0.1;  // the floor's voxels are at z = -0.1 .. 0
      rc.params = paper_params(1.4);
      rc.grid = ConfigGrid::covering(map.resolution(), lo.x(), lo.y(), hi.x(), hi.y());
      auto truth = std::make_shared<octomap::OcTree>(map.octree());
      const auto scene = sim::Scene::from_octree(truth);
      finish_case(rc, map, z_floor, [&] {
        sim::DepthCameraParams cam;
        const auto pose = core::sensor_pose({rc.robot_x, rc.robot_y, 0.0, -0.25}, rc.params.z_head);
        const auto f = sim::render_depth(scene, pose, cam, 1);
        map.insert_cloud(pose.translation(), world::filter_cloud(f.points, {}), cam.max_range, f.free_ends);
      });
    } catch (const std::exception& e) {
      rc.error = e.what();
    }
    return rc;
  }();
  return c;
}

void counters(benchmark::State& state, const Case& c, const VisibilityMap& m) {
  state.counters["boundary_voxels"] = benchmark::Counter(static_cast<double>(c.boundary.size()));
  state.counters["configurations"] = benchmark::Counter(static_cast<double>(m.configurations()));
}

// Every 64th boundary voxel: the per-sphere method on the whole real map would take minutes.
std::vector<VoxelKey> sample(const std::vector<VoxelKey>& v, std::size_t every) {
  std::vector<VoxelKey> out;
  for (std::size_t i = 0; i < v.size(); i += every) out.push_back(v[i]);
  return out;
}

void visibility_baseline(benchmark::State& state, const Case& c, std::size_t every) {
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  const auto voxels = sample(c.boundary, every);
  VisibilityMap ours(c.params, c.grid);
  ours.compute(voxels);
  for (auto _ : state) {
    auto v = visibility::per_sphere_visibility(c.params, c.grid, voxels);
    benchmark::DoNotOptimize(v.data());
    state.PauseTiming();
    if (v != ours.values()) state.SkipWithError("baseline and ours differ");
    state.ResumeTiming();
  }
  counters(state, c, ours);
  state.counters["voxels_used"] = benchmark::Counter(static_cast<double>(voxels.size()));
}

// threads: VisibilityMap::set_threads (0: its default, the machine's cores up to 4).
void visibility_ours(benchmark::State& state, const Case& c, std::size_t every, int threads = 0) {
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  const auto voxels = sample(c.boundary, every);
  VisibilityMap m(c.params, c.grid);
  m.set_threads(threads);
  m.compute(voxels);  // builds the layer stamps once (cached per map)
  for (auto _ : state) {
    m.compute(voxels);
    benchmark::DoNotOptimize(m.values().data());
  }
  counters(state, c, m);
  state.counters["voxels_used"] = benchmark::Counter(static_cast<double>(voxels.size()));
  state.SetLabel(std::to_string(m.threads()) + " thread(s)");
}

void incremental(benchmark::State& state, const Case& c, bool full, int threads = 0) {
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  VisibilityMap m(c.params, c.grid);
  m.set_threads(threads);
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
  state.SetLabel(std::string(full ? "full recompute of the new map" : "update(added, removed)") + ", " +
                 std::to_string(m.threads()) + " thread(s)");
  state.counters["added"] = benchmark::Counter(static_cast<double>(c.added.size()));
  state.counters["removed"] = benchmark::Counter(static_cast<double>(c.removed.size()));
  counters(state, c, m);
}

// Over every configuration (the paper's 5.76 million), or over the reachable area only.
void maxima(benchmark::State& state, const Case& c, bool reference, bool reachable_only, int threads = 0) {
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  VisibilityMap m(c.params, c.grid);
  m.compute(c.boundary);
  const std::vector<std::uint8_t> mask = reachable_only ? c.reachable : std::vector<std::uint8_t>{};
  visibility::LocalMaximaParams lp;
  lp.threads = threads;
  const auto expect = visibility::local_maxima(m, mask, lp);
  std::size_t n = 0;
  for (auto _ : state) {
    const auto cand =
        reference ? visibility::local_maxima_reference(m, mask) : visibility::local_maxima(m, mask, lp);
    n = cand.size();
    state.PauseTiming();
    if (cand.size() != expect.size()) state.SkipWithError("reference and ours differ");
    state.ResumeTiming();
  }
  std::size_t reachable = 0;
  for (auto r : c.reachable) reachable += r != 0;
  state.SetLabel(reachable_only ? "reachable area" : "all configurations");
  state.counters["candidates"] = benchmark::Counter(static_cast<double>(n));
  state.counters["reachable_cells"] = benchmark::Counter(static_cast<double>(reachable));
  counters(state, c, m);
}

// A whole look-around from the lab's start (12 azimuths x 3 tilts, as `vsearch lookaround`):
// the boundary change of every view, applied in turn; the last map checked against a full one.
struct LookAround {
  std::string error;
  VisibilityParams params;
  ConfigGrid grid;
  std::vector<std::vector<VoxelKey>> added, removed;
  std::vector<VoxelKey> last;
};

const LookAround& look_around() {
  static const LookAround c = [] {
    LookAround la;
    try {
      const auto scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
      la.params = paper_params(1.4);
      la.grid = ConfigGrid::covering(0.05, scene.bounds_min().x(), scene.bounds_min().y(), scene.bounds_max().x(),
                                     scene.bounds_max().y());
      visibility::BoundaryTracker tracker;
      tracker.reset(world::OccupancyMap());
      bench::lab_look_around(scene, [&](const world::OccupancyMap& map, const world::MapDelta& delta) {
        auto change = tracker.update(map, delta);
        la.added.push_back(std::move(change.added));
        la.removed.push_back(std::move(change.removed));
      });
      la.last = tracker.voxels();
    } catch (const std::exception& e) {
      la.error = e.what();
    }
    return la;
  }();
  return c;
}

void BM_VisibilityMapIncremental_lookaround(benchmark::State& state) {
  const LookAround& c = look_around();
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  VisibilityMap m(c.params, c.grid);
  VisibilityMap check(c.params, c.grid);
  check.compute(c.last);
  std::size_t changes = 0, largest = 0;
  for (std::size_t v = 0; v < c.added.size(); ++v) {
    changes += c.added[v].size() + c.removed[v].size();
    largest = std::max(largest, c.added[v].size() + c.removed[v].size());
  }
  for (auto _ : state) {
    state.PauseTiming();
    m.clear();
    state.ResumeTiming();
    for (std::size_t v = 0; v < c.added.size(); ++v) m.update(c.added[v], c.removed[v]);
    state.PauseTiming();
    if (m.values() != check.values()) state.SkipWithError("incremental differs from a full recompute");
    state.ResumeTiming();
  }
  const double views = static_cast<double>(c.added.size());
  state.SetLabel("36 views; time is for all of them");
  state.counters["views"] = benchmark::Counter(views);
  state.counters["ms_per_view"] = benchmark::Counter(
      views, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["changes_per_view"] = benchmark::Counter(static_cast<double>(changes) / views);
  state.counters["largest_change"] = benchmark::Counter(static_cast<double>(largest));
  state.counters["final_boundary_voxels"] = benchmark::Counter(static_cast<double>(c.last.size()));
}

void BM_VisibilityMap_baseline(benchmark::State& s) { visibility_baseline(s, lab_case(), 1); }
void BM_VisibilityMap_ours(benchmark::State& s) { visibility_ours(s, lab_case(), 1); }
void BM_VisibilityMap_ours_1_thread(benchmark::State& s) { visibility_ours(s, lab_case(), 1, 1); }
void BM_VisibilityMapIncremental_ours(benchmark::State& s) { incremental(s, lab_case(), false); }
void BM_VisibilityMapIncremental_ours_1_thread(benchmark::State& s) { incremental(s, lab_case(), false, 1); }
void BM_VisibilityMapIncremental_full(benchmark::State& s) { incremental(s, lab_case(), true); }
void BM_LocalMaxima_ours(benchmark::State& s) { maxima(s, lab_case(), false, false); }
void BM_LocalMaxima_ours_1_thread(benchmark::State& s) { maxima(s, lab_case(), false, false, 1); }
void BM_LocalMaxima_baseline(benchmark::State& s) { maxima(s, lab_case(), true, false); }
void BM_LocalMaxima_reachable(benchmark::State& s) { maxima(s, lab_case(), false, true); }
void BM_RealMap_VisibilityMap_baseline(benchmark::State& s) { visibility_baseline(s, real_case(), 64); }
void BM_RealMap_VisibilityMap_ours_sample(benchmark::State& s) { visibility_ours(s, real_case(), 64); }
void BM_RealMap_VisibilityMap_ours(benchmark::State& s) { visibility_ours(s, real_case(), 1); }
void BM_RealMap_VisibilityMapIncremental_ours(benchmark::State& s) { incremental(s, real_case(), false); }
void BM_RealMap_VisibilityMapIncremental_full(benchmark::State& s) { incremental(s, real_case(), true); }
void BM_RealMap_LocalMaxima_ours(benchmark::State& s) { maxima(s, real_case(), false, false); }
void BM_RealMap_LocalMaxima_reachable(benchmark::State& s) { maxima(s, real_case(), false, true); }

// The 2D projection the visibility map service makes of each map version (its defaults: from
// 0.10 m to the body's top at 1.55 m above the floor the ground model finds from the robot's feet,
// partly seen columns walkable from half known free), over the lab after the 36-view look-around;
// baseline: the flat projection of the same box (no ground model, the floor at z = 0).
void projection(benchmark::State& state, bool ground) {
  static const auto map = [] {
    const auto scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
    return std::make_pair(bench::lab_look_around(scene), scene.robot_start());
  }();
  Eigen::Vector3d lo, hi;
  map.first.known_bounds(lo, hi);
  std::size_t cells = 0;
  for (auto _ : state) {
    world::Grid2D g;
    if (ground) {
      world::GroundProjection where;
      where.x = map.second.x;
      where.y = map.second.y;
      where.floor_z = 0.0;
      where.ground.step_max = 0.10;
      where.ground.body_area = 0.30;
      g = world::project_on_ground(map.first, lo.x() - 1.0, lo.y() - 1.0, hi.x() + 1.0, hi.y() + 1.0, 0.10,
                                   1.55, where, true, world::PartlySeen{0.5, 0.6, 0.0});
    } else {
      g = world::project_obstacles(
          world::DenseView::of(
              map.first, world::Box{{lo.x() - 1.0, lo.y() - 1.0, 0.10}, {hi.x() + 1.0, hi.y() + 1.0, 1.55}}),
          0.10, 1.55);
    }
    cells = static_cast<std::size_t>(g.width) * g.height;
    benchmark::DoNotOptimize(g);
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.SetLabel(ground ? "project_on_ground (ground model)" : "project_obstacles (flat)");
}
void BM_Projection_ours(benchmark::State& s) { projection(s, true); }
void BM_Projection_flat(benchmark::State& s) { projection(s, false); }

}  // namespace

BENCHMARK(BM_VisibilityMap_baseline)->Name("BM_VisibilityMap/baseline")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_VisibilityMap_ours)->Name("BM_VisibilityMap/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMap_ours_1_thread)
    ->Name("BM_VisibilityMap/ours_1_thread")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMapIncremental_ours)->Name("BM_VisibilityMapIncremental/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMapIncremental_ours_1_thread)
    ->Name("BM_VisibilityMapIncremental/ours_1_thread")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMapIncremental_full)->Name("BM_VisibilityMapIncremental/full")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisibilityMapIncremental_lookaround)->Name("BM_VisibilityMapIncremental/lookaround_36_views")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LocalMaxima_baseline)->Name("BM_LocalMaxima/baseline")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LocalMaxima_ours)->Name("BM_LocalMaxima/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LocalMaxima_ours_1_thread)->Name("BM_LocalMaxima/ours_1_thread")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LocalMaxima_reachable)->Name("BM_LocalMaxima/ours_reachable")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_VisibilityMap_baseline)->Name("BM_RealMap_VisibilityMap/baseline_1_in_64")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_RealMap_VisibilityMap_ours_sample)->Name("BM_RealMap_VisibilityMap/ours_1_in_64")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_VisibilityMap_ours)->Name("BM_RealMap_VisibilityMap/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_VisibilityMapIncremental_ours)->Name("BM_RealMap_VisibilityMapIncremental/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_VisibilityMapIncremental_full)->Name("BM_RealMap_VisibilityMapIncremental/full")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_LocalMaxima_ours)->Name("BM_RealMap_LocalMaxima/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_LocalMaxima_reachable)->Name("BM_RealMap_LocalMaxima/ours_reachable")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Projection_ours)->Name("BM_Projection/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Projection_flat)->Name("BM_Projection/flat_baseline")->Unit(benchmark::kMillisecond);
