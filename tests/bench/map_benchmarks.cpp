// Map benchmarks, each beside its baseline (plain OctoMap, the way its users do it):
//   BM_MapUpdate/baseline   OcTree::insertPointCloud of the raw frame (max-range rays as points
//                           past max_range, OctoMap's convention for free space)
//   BM_MapUpdate/ours       filter_cloud + OccupancyMap::insert_cloud of the same frame
//   BM_CloudFilter/pcl|ours the filter alone, pcl::RadiusOutlierRemoval beside ours
//   BM_RealMap/*            the real office map fr_079.bt: load, dense view, boundary voxels
// Frames: the simulated 320x240 head in deploy/scenes/lab.json at the robot's start, into a
// map that already holds a few earlier views; a handful of frames in turn, the map reset to the
// prior every round (untimed), so updates are steady-state and not all clamped.
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/world_model/cloud_filter.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

namespace {

using vsearch::world::CloudFilterParams;
using vsearch::world::CloudFilterStats;
using vsearch::world::DenseView;
using vsearch::world::OccupancyMap;
using vsearch::world::VoxelState;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Frame {
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> free_ends;
  octomap::Pointcloud raw;  // baseline input: points + free ends pushed past max_range
};

struct MapUpdateFixture {
  std::string error;
  double max_range = 6.0;
  CloudFilterParams filter;
  std::unique_ptr<OccupancyMap> prior;
  std::vector<Frame> frames;
};

Frame render(const vsearch::sim::Scene& scene, const vsearch::sim::DepthCameraParams& cam,
             double pan, double tilt, std::uint64_t view_id) {
  const auto& start = scene.robot_start();
  const Eigen::Isometry3d pose =
      vsearch::core::sensor_pose({start.x, start.y, start.yaw + pan, tilt}, 1.4);
  const auto f = vsearch::sim::render_depth(scene, pose, cam, view_id);
  Frame out;
  out.origin = pose.translation();
  out.points = f.points;
  out.free_ends = f.free_ends;
  const Eigen::Vector3f o = out.origin.cast<float>();
  for (const auto& p : f.points) out.raw.push_back(p.x(), p.y(), p.z());
  for (const auto& p : f.free_ends) {
    const Eigen::Vector3f q = o + (p - o) * 1.01f;
    out.raw.push_back(q.x(), q.y(), q.z());
  }
  return out;
}

const MapUpdateFixture& map_update_fixture() {
  static const MapUpdateFixture fx = [] {
    MapUpdateFixture f;
    try {
      const auto scene = vsearch::sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
      vsearch::sim::DepthCameraParams cam;  // 320 x 240, HRP-2's 33 degrees, 6 m
      f.max_range = cam.max_range;
      f.prior = std::make_unique<OccupancyMap>();
      std::uint64_t id = 1;
      // earlier views: a sweep of the head
      for (double pan_deg : {-80.0, -40.0, 0.0, 40.0, 80.0}) {
        const Frame pf = render(scene, cam, pan_deg * M_PI / 180.0, -0.25, id++);
        f.prior->insert_cloud(pf.origin, vsearch::world::filter_cloud(pf.points, f.filter),
                              f.max_range, pf.free_ends);
      }
      // measured views: between and beside the earlier ones, other tilts
      for (double pan_deg : {-60.0, -20.0, 20.0, 60.0, 100.0, -100.0}) {
        for (double tilt : {-0.45, 0.0}) {
          f.frames.push_back(render(scene, cam, pan_deg * M_PI / 180.0, tilt, id++));
        }
      }
    } catch (const std::exception& e) {
      f.error = std::string("lab scene / simulator: ") + e.what();
    }
    return f;
  }();
  return fx;
}

double g_baseline_ms_per_frame = 0.0;  // set by BM_MapUpdate/baseline, read by .../ours

void BM_MapUpdate_baseline(benchmark::State& state) {
  const auto& fx = map_update_fixture();
  if (!fx.error.empty()) {
    state.SkipWithError(fx.error.c_str());
    return;
  }
  auto tree = std::make_unique<octomap::OcTree>(fx.prior->octree());
  std::size_t i = 0, points = 0;
  double timed_ms = 0.0;
  for (auto _ : state) {
    if (i > 0 && i % fx.frames.size() == 0) {
      state.PauseTiming();
      tree = std::make_unique<octomap::OcTree>(fx.prior->octree());
      state.ResumeTiming();
    }
    const Frame& f = fx.frames[i % fx.frames.size()];
    const auto t0 = Clock::now();
    tree->insertPointCloud(f.raw, octomap::point3d(f.origin.x(), f.origin.y(), f.origin.z()),
                           fx.max_range);
    timed_ms += ms_since(t0);
    points += f.raw.size();
    ++i;
  }
  g_baseline_ms_per_frame = timed_ms / static_cast<double>(i);
  state.counters["points_in"] = benchmark::Counter(static_cast<double>(points) / i);
  state.counters["ms_per_frame"] = benchmark::Counter(g_baseline_ms_per_frame);
}

void BM_MapUpdate_ours(benchmark::State& state) {
  const auto& fx = map_update_fixture();
  if (!fx.error.empty()) {
    state.SkipWithError(fx.error.c_str());
    return;
  }
  OccupancyMap map = *fx.prior;
  std::size_t i = 0;
  double in = 0, after_grid = 0, after_filter = 0, free_ends = 0, updated = 0, changes = 0;
  double filter_ms = 0.0, insert_ms = 0.0;
  for (auto _ : state) {
    if (i > 0 && i % fx.frames.size() == 0) {
      state.PauseTiming();
      map = *fx.prior;
      state.ResumeTiming();
    }
    const Frame& f = fx.frames[i % fx.frames.size()];
    const auto t0 = Clock::now();
    CloudFilterStats st;
    const auto filtered = vsearch::world::filter_cloud(f.points, fx.filter, &st);
    const auto t1 = Clock::now();
    const auto delta = map.insert_cloud(f.origin, filtered, fx.max_range, f.free_ends);
    insert_ms += ms_since(t1);
    filter_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    benchmark::DoNotOptimize(delta.voxels.data());
    in += static_cast<double>(st.input);
    after_grid += static_cast<double>(st.after_voxel_grid);
    after_filter += static_cast<double>(st.after_outlier_removal);
    free_ends += static_cast<double>(f.free_ends.size());
    updated += static_cast<double>(delta.voxels.size());
    changes += static_cast<double>(delta.state_changes);
    ++i;
  }
  const double n = static_cast<double>(i);
  state.counters["points_in"] = benchmark::Counter(in / n);
  state.counters["after_grid"] = benchmark::Counter(after_grid / n);
  state.counters["after_filter"] = benchmark::Counter(after_filter / n);
  state.counters["free_ends"] = benchmark::Counter(free_ends / n);
  state.counters["voxels_updated"] = benchmark::Counter(updated / n);
  state.counters["state_changes"] = benchmark::Counter(changes / n);
  state.counters["filter_ms"] = benchmark::Counter(filter_ms / n);
  state.counters["insert_ms"] = benchmark::Counter(insert_ms / n);
  const double ours_ms = (filter_ms + insert_ms) / n;
  state.counters["ms_per_frame"] = benchmark::Counter(ours_ms);
  if (g_baseline_ms_per_frame > 0.0) {
    state.counters["baseline_ms"] = benchmark::Counter(g_baseline_ms_per_frame);
    state.counters["speedup"] = benchmark::Counter(g_baseline_ms_per_frame / ours_ms);
  }
}

// The filter alone: ours beside the reference with pcl::RadiusOutlierRemoval itself.
template <bool kPcl>
void BM_CloudFilter(benchmark::State& state) {
  const auto& fx = map_update_fixture();
  if (!fx.error.empty()) {
    state.SkipWithError(fx.error.c_str());
    return;
  }
  auto run = [&](const Frame& f) {
    return kPcl ? vsearch::world::filter_cloud_pcl(f.points, fx.filter)
                : vsearch::world::filter_cloud(f.points, fx.filter);
  };
  std::size_t i = 0;
  for (auto _ : state) {
    const auto out = run(fx.frames[i++ % fx.frames.size()]);
    benchmark::DoNotOptimize(out.data());
  }
  double kept = 0;  // per frame, over all frames (the same figure for both)
  for (const Frame& f : fx.frames) kept += static_cast<double>(run(f).size());
  state.counters["after_filter"] = benchmark::Counter(kept / static_cast<double>(fx.frames.size()));
}

// ---- the real map -----------------------------------------------------------------------

const std::string kRealMap = VSEARCH_DATA_DIR "/maps/fr_079.bt";

bool real_map_missing(benchmark::State& state) {
  if (std::filesystem::exists(kRealMap)) return false;
  state.SkipWithError((kRealMap + " missing").c_str());
  return true;
}

const OccupancyMap& real_map() {
  static const OccupancyMap map = OccupancyMap::load_bt(kRealMap);
  return map;
}

const DenseView& real_view() {
  static const DenseView view = DenseView::of_known(real_map());
  return view;
}

void BM_RealMap_load_baseline(benchmark::State& state) {
  if (real_map_missing(state)) return;
  std::size_t nodes = 0;
  for (auto _ : state) {
    octomap::OcTree tree(0.1);
    tree.readBinary(kRealMap);
    nodes = tree.size();
  }
  state.counters["nodes"] = benchmark::Counter(static_cast<double>(nodes));
}

void BM_RealMap_load(benchmark::State& state) {
  if (real_map_missing(state)) return;
  std::size_t nodes = 0, leaves = 0;
  for (auto _ : state) {
    const OccupancyMap map = OccupancyMap::load_bt(kRealMap);
    nodes = map.octree().size();
    state.PauseTiming();
    leaves = map.octree().getNumLeafNodes();
    state.ResumeTiming();
  }
  state.counters["nodes"] = benchmark::Counter(static_cast<double>(nodes));
  state.counters["leaves"] = benchmark::Counter(static_cast<double>(leaves));
}

// Baseline dense copy: OctoMap's leaf_bbx_iterator over the known box.
void BM_RealMap_dense_view_baseline(benchmark::State& state) {
  if (real_map_missing(state)) return;
  const OccupancyMap& map = real_map();
  const octomap::OcTree& tree = map.octree();
  Eigen::Vector3d mn, mx;
  map.known_bounds(mn, mx);
  const double r = map.resolution();
  const Eigen::Vector3d a = mn + Eigen::Vector3d::Constant(r / 2), b = mx - Eigen::Vector3d::Constant(r / 2);
  const octomap::OcTreeKey lo = tree.coordToKey(a.x(), a.y(), a.z());
  const octomap::OcTreeKey hi = tree.coordToKey(b.x(), b.y(), b.z());
  const int nx = hi[0] - lo[0] + 1, ny = hi[1] - lo[1] + 1, nz = hi[2] - lo[2] + 1;
  for (auto _ : state) {
    std::vector<std::uint8_t> cells(static_cast<std::size_t>(nx) * ny * nz, 0);
    for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
      const std::uint8_t v = tree.isNodeOccupied(*it) ? 2 : 1;
      const octomap::OcTreeKey k = it.getIndexKey();
      const int s = 1 << (16 - it.getDepth());
      for (int z = std::max<int>(k[2], lo[2]); z < std::min<int>(k[2] + s, hi[2] + 1); ++z)
        for (int y = std::max<int>(k[1], lo[1]); y < std::min<int>(k[1] + s, hi[1] + 1); ++y)
          for (int x = std::max<int>(k[0], lo[0]); x < std::min<int>(k[0] + s, hi[0] + 1); ++x)
            cells[(static_cast<std::size_t>(z - lo[2]) * ny + (y - lo[1])) * nx + (x - lo[0])] = v;
    }
    benchmark::DoNotOptimize(cells.data());
  }
  state.counters["voxels"] = benchmark::Counter(static_cast<double>(nx) * ny * nz);
}

void BM_RealMap_dense_view(benchmark::State& state) {
  if (real_map_missing(state)) return;
  const OccupancyMap& map = real_map();
  std::size_t voxels = 0;
  for (auto _ : state) {
    const DenseView view = DenseView::of_known(map);
    voxels = view.cells().size();
    benchmark::DoNotOptimize(view.cells().data());
  }
  state.counters["voxels"] = benchmark::Counter(static_cast<double>(voxels));
}

// Baseline boundary voxels: frontier search on the octree, as OctoMap exploration code does it:
// every finest voxel of a free leaf asks the octree for its 6 neighbours (inside the known box,
// the same rule as the dense view's edge).
void BM_RealMap_boundary_voxels_baseline(benchmark::State& state) {
  if (real_map_missing(state)) return;
  const OccupancyMap& map = real_map();
  const octomap::OcTree& tree = map.octree();
  const DenseView& view = real_view();
  const octomap::OcTreeKey lo = view.origin_key();
  const Eigen::Vector3i d = view.dims();
  std::size_t found = 0;
  for (auto _ : state) {
    std::unordered_set<octomap::OcTreeKey, octomap::OcTreeKey::KeyHash> boundary;
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      if (tree.isNodeOccupied(*it)) continue;
      const octomap::OcTreeKey k = it.getIndexKey();
      const int s = 1 << (16 - it.getDepth());
      for (int z = 0; z < s; ++z)
        for (int y = 0; y < s; ++y)
          for (int x = 0; x < s; ++x) {
            if (s > 1 && x > 0 && y > 0 && z > 0 && x < s - 1 && y < s - 1 && z < s - 1) continue;
            static const int kN[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
            for (const auto& o : kN) {
              const int n[3] = {k[0] + x + o[0], k[1] + y + o[1], k[2] + z + o[2]};
              bool inside = true;
              for (int a = 0; a < 3; ++a) inside = inside && n[a] >= lo[a] && n[a] < lo[a] + d[a];
              if (!inside) continue;
              const octomap::OcTreeKey nk(static_cast<octomap::key_type>(n[0]),
                                          static_cast<octomap::key_type>(n[1]),
                                          static_cast<octomap::key_type>(n[2]));
              const octomap::OcTreeNode* node = tree.search(nk);
              if (node == nullptr || tree.isNodeOccupied(node)) boundary.insert(nk);
            }
          }
    }
    found = boundary.size();
  }
  state.counters["boundary"] = benchmark::Counter(static_cast<double>(found));
}

void BM_RealMap_boundary_voxels(benchmark::State& state) {
  if (real_map_missing(state)) return;
  const DenseView& view = real_view();
  std::size_t found = 0;
  for (auto _ : state) {
    const auto b = vsearch::world::boundary_voxels(view);
    found = b.size();
    benchmark::DoNotOptimize(b.data());
  }
  state.counters["boundary"] = benchmark::Counter(static_cast<double>(found));
  state.counters["voxels"] = benchmark::Counter(static_cast<double>(view.cells().size()));
}

}  // namespace

// Baselines first: the ours row then shows the ratio.
BENCHMARK(BM_MapUpdate_baseline)->Name("BM_MapUpdate/baseline")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MapUpdate_ours)->Name("BM_MapUpdate/ours")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_CloudFilter, true)->Name("BM_CloudFilter/pcl")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_CloudFilter, false)->Name("BM_CloudFilter/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_load_baseline)->Name("BM_RealMap/load_baseline")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_load)->Name("BM_RealMap/load")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_dense_view_baseline)
    ->Name("BM_RealMap/dense_view_baseline")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_dense_view)->Name("BM_RealMap/dense_view")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_boundary_voxels_baseline)
    ->Name("BM_RealMap/boundary_voxels_baseline")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_boundary_voxels)->Name("BM_RealMap/boundary_voxels")->Unit(benchmark::kMillisecond);
