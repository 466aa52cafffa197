// Rating benchmarks (paper §III-C..E), each beside its baseline in the same run:
//   BM_RateCandidate/ours       rating::Rater::rate on candidates as the visibility map makes them
//                               (column centres, orientation bins' centres): ray templates
//   BM_RateCandidate/ours_dda   the same candidates with templates off: computeRayKeys' DDA in
//                               SIMD lanes on the dense view, stamps (/ours_sse2, /ours_scalar:
//                               the DDA's other kernels)
//   BM_RateCandidate/ours_off_lattice  the DDA on configurations anywhere (x, y, pan, tilt
//                               uniform): what templates cannot serve
//   BM_RateCandidate/baseline   rating::rate_with_octomap on the candidates: OcTree::computeRayKeys,
//                               a search() per voxel, hash sets of keys
//   BM_RealMap_RateCandidate/*  ours and the baseline on the real office map fr_079.bt (50
//                               candidates on known-free voxels of the visual plane, seeded)
// The lab case: deploy/scenes/lab.json (12 x 6 x 3 m) at 5 cm after a 36-view look-around from
// the robot's start (12 azimuths x tilts -35, -10, 15 degrees, as `vsearch lookaround`), a
// uniform probability over its unknown and free voxels (sum 1), Rmin 0.5 m, Rmax 3 m,
// 33 x 33 degrees (37 x 37 rays), visual plane 1.4 m; 50 candidates spread over the room
// (seeded: a configuration cell uniform, its sensor voxel not occupied, one of the visibility
// map's 20 pan bins, one of its tilt bins within [-45, 45] degrees: -45, -27, -9, 9, 27, 45);
// off the lattice: x, y, pan uniform, tilt uniform in [-45, 45] degrees.
// Each iteration rates all of them; ms_per_candidate is the wall time per configuration, one
// core. Before timing, ours and the baseline are compared on every configuration (exactly equal
// terms); that pass also builds the templates (templates, template_build_ms: per template, kept
// across map versions by the rating worker, so not in the timing). The DDA uses the best kernel
// the CPU has (AVX2 on x86-64 with it); /ours_sse2 and /ours_scalar the others. The label names
// the path.
#include "vsearch/core/geometry.hpp"
#include "vsearch/rating/rating.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/world_model/cloud_filter.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include "lab_look_around.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using namespace vsearch;

struct RatingCase {
  std::string error;
  std::unique_ptr<world::OccupancyMap> map;
  world::DenseView view;
  std::vector<float> probability;
  rating::RatingParams params;
  std::vector<core::SensorConfiguration> configs;
  std::vector<rating::Terms> expected;  // the baseline's terms per configuration
  std::vector<core::SensorConfiguration> off_lattice;
  std::vector<rating::Terms> off_expected;
};

rating::RatingParams paper_params() {
  rating::RatingParams p;
  p.rmin = 0.5;
  p.rmax = 3.0;
  p.hfov = p.vfov = 33.0 * M_PI / 180.0;
  p.z_head = 1.4;
  return p;
}

// Uniform over the view's unknown and free voxels; configurations in [lo, hi] whose sensor voxel
// is not occupied (free_only: known free), seeded.
void finish(RatingCase& c, double x0, double y0, double x1, double y1, bool free_only, unsigned seed) {
  c.view = world::DenseView::of_known(*c.map);
  const auto& cells = c.view.cells();
  std::size_t open = 0;
  for (auto s : cells) open += s != static_cast<std::uint8_t>(world::VoxelState::kOccupied);
  c.probability.assign(cells.size(), 0.0f);
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (cells[i] != static_cast<std::uint8_t>(world::VoxelState::kOccupied))
      c.probability[i] = static_cast<float>(1.0 / static_cast<double>(open));
  c.params = paper_params();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double res = c.map->resolution();
  auto usable = [&](const core::SensorConfiguration& cfg) {
    const auto s = c.map->state_at({cfg.x, cfg.y, c.params.z_head});
    return !(s == world::VoxelState::kOccupied || (free_only && s != world::VoxelState::kFree));
  };
  // The visibility map's cells and bins (VisibilityParams' defaults: 20 pan bins of 18 degrees,
  // 10 tilt bins of 18 degrees centred on -81 + 18 j).
  for (int tries = 0; c.configs.size() < 50 && tries < 100000; ++tries) {
    const double kx = std::floor((x0 + u(rng) * (x1 - x0)) / res),
                 ky = std::floor((y0 + u(rng) * (y1 - y0)) / res);
    const int k = static_cast<int>(u(rng) * 20) % 20, j = 2 + static_cast<int>(u(rng) * 6) % 6;
    const core::SensorConfiguration cfg{(kx + 0.5) * res, (ky + 0.5) * res,
                                        core::wrap_angle(k * (2 * M_PI / 20)),
                                        -M_PI / 2 + (j + 0.5) * (M_PI / 10)};
    if (usable(cfg)) c.configs.push_back(cfg);
  }
  for (int tries = 0; c.off_lattice.size() < 50 && tries < 100000; ++tries) {
    const core::SensorConfiguration cfg{x0 + u(rng) * (x1 - x0), y0 + u(rng) * (y1 - y0),
                                        (u(rng) * 2 - 1) * M_PI, (u(rng) * 2 - 1) * M_PI / 4};
    if (usable(cfg)) c.off_lattice.push_back(cfg);
  }
  if (c.configs.size() < 50 || c.off_lattice.size() < 50) throw std::runtime_error("too few configurations");
  for (const auto& cfg : c.configs)
    c.expected.push_back(rating::rate_with_octomap(c.map->octree(), c.view, c.probability, c.params, cfg));
  for (const auto& cfg : c.off_lattice)
    c.off_expected.push_back(
        rating::rate_with_octomap(c.map->octree(), c.view, c.probability, c.params, cfg));
}

const RatingCase& lab_case() {
  static const RatingCase c = [] {
    RatingCase rc;
    try {
      const auto scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
      rc.map = std::make_unique<world::OccupancyMap>(bench::lab_look_around(scene));
      const auto lo = scene.bounds_min(), hi = scene.bounds_max();
      finish(rc, lo.x() + 0.3, lo.y() + 0.3, hi.x() - 0.3, hi.y() - 0.3, false, 7);
    } catch (const std::exception& e) {
      rc.error = e.what();
    }
    return rc;
  }();
  return c;
}

const std::string kRealMap = VSEARCH_DATA_DIR "/maps/fr_079.bt";
const RatingCase& real_case() {
  static const RatingCase c = [] {
    RatingCase rc;
    try {
      if (!std::filesystem::exists(kRealMap)) throw std::runtime_error(kRealMap + " missing");
      rc.map = std::make_unique<world::OccupancyMap>(world::OccupancyMap::load_bt(kRealMap));
      Eigen::Vector3d lo, hi;
      rc.map->known_bounds(lo, hi);
      finish(rc, lo.x(), lo.y(), hi.x(), hi.y(), true, 11);  // in the corridors and offices
    } catch (const std::exception& e) {
      rc.error = e.what();
    }
    return rc;
  }();
  return c;
}

bool same(const rating::Terms& a, const rating::Terms& b) {
  return a.n == b.n && a.i_min == b.i_min && a.i_max == b.i_max && a.dp == b.dp && a.ni == b.ni;
}

std::string kernel_name(rating::RayKernel k) {
  return k == rating::RayKernel::kScalar ? "scalar" : k == rating::RayKernel::kSse2 ? "sse2" : "avx2";
}

enum class Path { kTemplates, kDda, kBaseline };

// The baseline: rate_with_octomap; else Rater::rate with templates or the DDA alone, with `kernel`
// (kAuto: the best this CPU has); off_lattice: the configurations anywhere.
void rate_candidates(benchmark::State& state, const RatingCase& c, Path path,
                     rating::RayKernel kernel = rating::RayKernel::kAuto, bool off_lattice = false) {
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  const bool baseline = path == Path::kBaseline;
  const auto& configs = off_lattice ? c.off_lattice : c.configs;
  const auto& expected = off_lattice ? c.off_expected : c.expected;
  auto templates = std::make_shared<rating::RayTemplateCache>();
  rating::Rater rater(c.view, c.probability, c.params, templates);
  rater.use_templates(path == Path::kTemplates);
  try {
    rater.use_kernel(kernel);
  } catch (const std::exception& e) {
    return state.SkipWithError(e.what());
  }
  double n = 0, i_min = 0, i_max = 0, dp = 0;
  for (std::size_t k = 0; k < configs.size(); ++k) {  // untimed: ours == baseline, exactly
    const rating::Terms t = rater.rate(configs[k]);
    if (!same(t, expected[k])) {
      const std::string e = "ours and the baseline differ at configuration " + std::to_string(k);
      return state.SkipWithError(e.c_str());
    }
    n += t.n;
    i_min += t.i_min;
    i_max += t.i_max;
    dp += t.dp;
  }
  const rating::RateCounts before = rater.counts();
  double seconds = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& cfg : configs) {
      const rating::Terms t =
          baseline ? rating::rate_with_octomap(c.map->octree(), c.view, c.probability, c.params, cfg)
                   : rater.rate(cfg);
      benchmark::DoNotOptimize(t);
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const double m = static_cast<double>(configs.size());
  const rating::RateCounts after = rater.counts();
  const double rated = static_cast<double>(after.templated + after.dda - before.templated - before.dda);
  state.SetLabel(baseline ? "OcTree::computeRayKeys + search"
                 : after.templated > before.templated
                     ? "ray templates (" + std::to_string(after.templated - before.templated) + " of " +
                           std::to_string(static_cast<long long>(rated)) + ")"
                     : "dense view DDA + stamps, " + kernel_name(rater.kernel()));
  if (!baseline) {
    const auto ts = templates->stats();
    state.counters["templates"] = benchmark::Counter(static_cast<double>(ts.built));
    if (ts.built > 0) {
      state.counters["template_build_ms"] =
          benchmark::Counter(1e3 * ts.build_seconds / static_cast<double>(ts.built));
      state.counters["template_MiB"] = benchmark::Counter(static_cast<double>(ts.bytes) / (1 << 20));
      state.counters["rays_rewalked"] =
          benchmark::Counter(static_cast<double>(after.rays_checked - before.rays_checked) / rated);
      state.counters["rays_differing"] =
          benchmark::Counter(static_cast<double>(after.rays_different - before.rays_different) / rated);
    }
  }
  state.counters["candidates"] = benchmark::Counter(m);
  state.counters["ms_per_candidate"] =
      benchmark::Counter(1e3 * seconds / (static_cast<double>(state.iterations()) * m));
  state.counters["rays"] =
      benchmark::Counter(static_cast<double>(rater.params().rays_x * rater.params().rays_y));
  state.counters["N_mean"] = benchmark::Counter(n / m);
  state.counters["Imin_mean"] = benchmark::Counter(i_min / m);
  state.counters["Imax_mean"] = benchmark::Counter(i_max / m);
  state.counters["DP_mean"] = benchmark::Counter(dp / m);
}

void BM_RateCandidate_ours(benchmark::State& s) { rate_candidates(s, lab_case(), Path::kTemplates); }
void BM_RateCandidate_ours_dda(benchmark::State& s) { rate_candidates(s, lab_case(), Path::kDda); }
void BM_RateCandidate_ours_sse2(benchmark::State& s) {
  rate_candidates(s, lab_case(), Path::kDda, rating::RayKernel::kSse2);
}
void BM_RateCandidate_ours_scalar(benchmark::State& s) {
  rate_candidates(s, lab_case(), Path::kDda, rating::RayKernel::kScalar);
}
void BM_RateCandidate_ours_off_lattice(benchmark::State& s) {
  rate_candidates(s, lab_case(), Path::kTemplates, rating::RayKernel::kAuto, true);
}
void BM_RateCandidate_baseline(benchmark::State& s) { rate_candidates(s, lab_case(), Path::kBaseline); }
void BM_RealMap_RateCandidate_ours(benchmark::State& s) { rate_candidates(s, real_case(), Path::kTemplates); }
void BM_RealMap_RateCandidate_ours_dda(benchmark::State& s) { rate_candidates(s, real_case(), Path::kDda); }
void BM_RealMap_RateCandidate_baseline(benchmark::State& s) {
  rate_candidates(s, real_case(), Path::kBaseline);
}

}  // namespace

BENCHMARK(BM_RateCandidate_ours)->Name("BM_RateCandidate/ours")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RateCandidate_ours_dda)->Name("BM_RateCandidate/ours_dda")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RateCandidate_ours_sse2)->Name("BM_RateCandidate/ours_sse2")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RateCandidate_ours_scalar)->Name("BM_RateCandidate/ours_scalar")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RateCandidate_ours_off_lattice)
    ->Name("BM_RateCandidate/ours_off_lattice")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RateCandidate_baseline)->Name("BM_RateCandidate/baseline")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_RateCandidate_ours)
    ->Name("BM_RealMap_RateCandidate/ours")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_RateCandidate_ours_dda)
    ->Name("BM_RealMap_RateCandidate/ours_dda")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealMap_RateCandidate_baseline)
    ->Name("BM_RealMap_RateCandidate/baseline")
    ->Unit(benchmark::kMillisecond);
