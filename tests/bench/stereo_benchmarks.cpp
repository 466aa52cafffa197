// Stereo benchmarks (issue 18), one core, on the simulator's 640 x 480 pair of the lab from the
// robot's start (the left camera at (1.2, 3.0, 1.4) looking along +x, 20 degrees down):
//   BM_Stereo/sgbm   stereo::disparity with StereoSGBM (the default parameters)
//   BM_Stereo/bm     the same with plain StereoBM (the baseline)
//   BM_Stereo/view   the whole view: the pair to the disparity, its cloud in the world, the map
//                    server's filter and OccupancyMap::insert_cloud into an empty map at 5 cm
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/stereo/stereo.hpp"
#include "vsearch/world_model/cloud_filter.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>

namespace {

using namespace vsearch;

struct PairCase {
  std::string error;
  stereo::Image left, right;
  stereo::Intrinsics k;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

const PairCase& lab_pair() {
  static const PairCase c = [] {
    PairCase pc;
    try {
      const auto scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
      sim::ImageCameraParams ip;
      pc.pose = core::sensor_pose({1.2, 3.0, 0.0, -20.0 * M_PI / 180}, 1.4);
      const auto l = sim::render_image(scene, pc.pose, ip, std::nullopt, nullptr, 1);
      const auto r =
          sim::render_image(scene, pc.pose * Eigen::Translation3d(0.14, 0, 0), ip, std::nullopt, nullptr, 2);
      pc.left = {l.camera.width, l.camera.height, l.grey};
      pc.right = {r.camera.width, r.camera.height, r.grey};
      pc.k = {l.camera.fx, l.camera.fy, l.camera.cx, l.camera.cy};
    } catch (const std::exception& e) {
      pc.error = e.what();
    }
    return pc;
  }();
  return c;
}

void match(benchmark::State& state, stereo::Matcher m) {
  const PairCase& c = lab_pair();
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  const stereo::StereoParams p;
  double valid = 0;
  for (auto _ : state) {
    const auto r = stereo::disparity(c.left, c.right, p, m);
    if (!r.ok) return state.SkipWithError(r.error.c_str());
    valid = r.disparity.valid_fraction;
  }
  state.counters["valid_fraction"] = valid;
  state.SetLabel(m == stereo::Matcher::kSgbm ? "StereoSGBM 640x480" : "StereoBM 640x480");
}

void BM_Stereo_sgbm(benchmark::State& s) { match(s, stereo::Matcher::kSgbm); }
void BM_Stereo_bm(benchmark::State& s) { match(s, stereo::Matcher::kBm); }

void BM_Stereo_view(benchmark::State& state) {
  const PairCase& c = lab_pair();
  if (!c.error.empty()) return state.SkipWithError(c.error.c_str());
  const stereo::StereoParams p;
  double disparity_ms = 0, cloud_ms = 0, map_ms = 0, points = 0;
  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  for (auto _ : state) {
    state.PauseTiming();
    world::OccupancyMap map;
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = stereo::disparity(c.left, c.right, p);
    const auto t1 = std::chrono::steady_clock::now();
    auto cloud = stereo::to_cloud(r.disparity, c.k, p);
    for (auto& q : cloud) q = (c.pose * q.cast<double>()).cast<float>();
    const auto t2 = std::chrono::steady_clock::now();
    const auto filtered = world::filter_cloud(cloud, world::CloudFilterParams{});
    map.insert_cloud(c.pose.translation(), filtered, p.max_range);
    const auto t3 = std::chrono::steady_clock::now();
    disparity_ms += ms(t0, t1);
    cloud_ms += ms(t1, t2);
    map_ms += ms(t2, t3);
    points = static_cast<double>(cloud.size());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["disparity_ms"] = disparity_ms / n;
  state.counters["cloud_ms"] = cloud_ms / n;
  state.counters["filter_and_map_ms"] = map_ms / n;
  state.counters["points"] = points;
  state.SetLabel("pair -> disparity -> cloud -> filter -> map");
}

}  // namespace

BENCHMARK(BM_Stereo_sgbm)->Name("BM_Stereo/sgbm")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stereo_bm)->Name("BM_Stereo/bm")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stereo_view)->Name("BM_Stereo/view")->Unit(benchmark::kMillisecond);
