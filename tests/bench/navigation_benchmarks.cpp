// Navigation benchmarks on the paper's 240 x 120 grid (12 x 6 m at 5 cm) with walls and a dozen
// seeded boxes of furniture, the robot at the centre:
//   BM_Inflate              obstacles inflated for the footprint (OpenCV distance transform)
//   BM_NavigationFunction   the 3-4 Chamfer wavefront from the robot
#include "vsearch/navigation/navigation.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace {

using namespace vsearch;

world::Grid2D room() {
  world::Grid2D g;
  g.resolution = 0.05;
  g.origin_x = -6.0;
  g.origin_y = -3.0;
  g.width = 240;
  g.height = 120;
  g.cells.assign(240 * 120, 0);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> px(0, 239), py(0, 119), len(4, 30);
  for (int k = 0; k < 12; ++k) {
    const int x0 = px(rng), y0 = py(rng), lx = len(rng), ly = len(rng) / 2;
    for (int y = y0; y < std::min(120, y0 + ly); ++y)
      for (int x = x0; x < std::min(240, x0 + lx); ++x) g.cells[static_cast<std::size_t>(y) * 240 + x] = 1;
  }
  for (int x = 0; x < 240; ++x) g.cells[x] = g.cells[119 * 240 + x] = 1;
  for (int y = 0; y < 120; ++y) g.cells[y * 240] = g.cells[y * 240 + 239] = 1;
  for (int y = 40; y < 80; ++y)
    for (int x = 100; x < 140; ++x) g.cells[static_cast<std::size_t>(y) * 240 + x] = 0;
  return g;
}

void BM_Inflate(benchmark::State& state) {
  const auto g = room();
  for (auto _ : state) benchmark::DoNotOptimize(navigation::inflate(g, {}, 0.0, 0.0));
}

void BM_NavigationFunction(benchmark::State& state) {
  const auto g = room();
  const auto blocked = navigation::inflate(g, {}, 0.0, 0.0);
  std::size_t reached = 0;
  for (auto _ : state) {
    const auto nf = navigation::navigation_function(g, blocked, 0.0, 0.0);
    state.PauseTiming();
    reached = static_cast<std::size_t>(std::count_if(nf.distance.begin(), nf.distance.end(), [](float v) { return std::isfinite(v); }));
    state.ResumeTiming();
  }
  state.counters["cells_reached"] = static_cast<double>(reached);
}

}  // namespace

BENCHMARK(BM_Inflate)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NavigationFunction)->Unit(benchmark::kMillisecond);
