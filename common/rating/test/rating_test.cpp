// The rating terms on small hand-built maps, and Rater against the OctoMap baseline.
#include "vsearch/rating/rating.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

namespace {

using namespace vsearch;
using rating::RatingParams;
using rating::Terms;
using world::VoxelState;

constexpr double kPi = 3.14159265358979323846;

struct Voxel {
  int x, y, z;  // relative to key 32768 (voxel 0 spans [0, resolution) on each axis)
  VoxelState state;
};

// Sets voxels to free / occupied (clamping log-odds) through one delta.
void set_voxels(world::OccupancyMap& map, const std::vector<Voxel>& voxels) {
  world::MapDelta d;
  d.base_version = map.version();
  d.version = map.version() + 1;
  d.resolution = map.resolution();
  for (const auto& v : voxels) {
    world::VoxelUpdate u;
    u.key = octomap::OcTreeKey(static_cast<octomap::key_type>(32768 + v.x),
                               static_cast<octomap::key_type>(32768 + v.y),
                               static_cast<octomap::key_type>(32768 + v.z));
    u.state = v.state;
    u.log_odds =
        octomap::logodds(v.state == VoxelState::kOccupied ? map.params().clamp_max : map.params().clamp_min);
    d.voxels.push_back(u);
  }
  map.apply_delta(d);
}

world::OccupancyMap map_at(double resolution) {
  world::MapParams mp;
  mp.resolution = resolution;
  return world::OccupancyMap(mp);
}

// The corridor along +x at 10 cm, row y = z = 0: voxel x has its centre at 0.05 + 0.1 x.
//   x:     0 1 2 3 | 4 5 | 6 | 7 | 8 9 10 11
//   state: free    | unkn| f | occ | free
// The camera sits at the centre of voxel 0 looking along +x: voxel x is at distance 0.1 x.
world::OccupancyMap corridor(const std::function<VoxelState(int)>& state) {
  auto map = map_at(0.1);
  std::vector<Voxel> v;
  for (int x = 0; x <= 11; ++x) {
    const VoxelState s = state(x);
    if (s != VoxelState::kUnknown) v.push_back({x, 0, 0, s});
  }
  set_voxels(map, v);
  return map;
}

VoxelState corridor_state(int x) {
  if (x == 4 || x == 5) return VoxelState::kUnknown;
  if (x == 7) return VoxelState::kOccupied;
  return VoxelState::kFree;
}

RatingParams corridor_params(int rays) {
  RatingParams p;
  p.rmin = 0.25;           // voxels 3.. are in range (0.3 m and on)
  p.rmax = 1.0;            // the ray ends in voxel 10 (excluded): voxels 0..9
  p.hfov = p.vfov = 0.02;  // at most 1 cm off the row's axis at 1 m: every ray stays in the row
  p.rays_x = p.rays_y = rays;
  p.z_head = 0.05;
  return p;
}

const core::SensorConfiguration kAlongX{0.05, 0.05, 0.0, 0.0};

std::vector<float> probability_on(const world::DenseView& view,
                                  const std::vector<std::pair<int, float>>& xs) {
  std::vector<float> p(view.cells().size(), 0.0f);
  for (const auto& [x, value] : xs) {
    const int vx = x - (view.origin_key()[0] - 32768);
    const int vy = 0 - (view.origin_key()[1] - 32768);
    const int vz = 0 - (view.origin_key()[2] - 32768);
    p.at(view.index(vx, vy, vz)) = value;
  }
  return p;
}

// The kernels this build and CPU have (kScalar always).
std::vector<rating::RayKernel> kernels() {
  std::vector<rating::RayKernel> out;
  const auto map = world::OccupancyMap();
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  rating::Rater r(view, none, RatingParams{});
  for (auto k : {rating::RayKernel::kScalar, rating::RayKernel::kSse2, rating::RayKernel::kAvx2}) {
    try {
      r.use_kernel(k);
      out.push_back(k);
    } catch (const std::invalid_argument&) {
    }
  }
  return out;
}

std::string kernel_name(rating::RayKernel k) {
  return k == rating::RayKernel::kScalar ? "scalar" : k == rating::RayKernel::kSse2 ? "sse2" : "avx2";
}

void expect_same(const Terms& a, const Terms& b, const std::string& what) {
  EXPECT_EQ(a.n, b.n) << what;
  EXPECT_EQ(a.i_min, b.i_min) << what;
  EXPECT_EQ(a.i_max, b.i_max) << what;
  EXPECT_EQ(a.dp, b.dp) << what;  // exactly
  EXPECT_EQ(a.ni, b.ni) << what;
}

TEST(Rating, CorridorByHand) {
  const auto map = corridor(corridor_state);
  const auto view = world::DenseView::of_known(map);
  // p = 1 before range (1), on the unknown (5) and free (6) voxels in Psi, 0.5 on the wall (7),
  // 1 behind the wall (9): DP = rho(0.5) + rho(0.6) + 0.5 rho(0.7).
  const auto prob = probability_on(view, {{1, 1.0f}, {5, 1.0f}, {6, 1.0f}, {7, 0.5f}, {9, 1.0f}});
  for (const auto kernel : kernels()) {
    for (int rays : {1, 15}) {  // 15 x 15 rays cross the same voxels: each counted once
      SCOPED_TRACE(kernel_name(kernel) + ", " + std::to_string(rays) + " rays a side");
      const RatingParams p = corridor_params(rays);
      rating::Rater rater(view, prob, p);
      rater.use_kernel(kernel);
      const Terms t = rater.rate(kAlongX);
      EXPECT_EQ(t.n, 7u);      // voxels 3..9
      EXPECT_EQ(t.i_max, 2u);  // 4, 5 (before the wall)
      EXPECT_EQ(t.i_min, 1u);  // 4, the first non-free voxel
      const double dp = rating::rho(p, 0.5, 0) + rating::rho(p, 0.6, 0) + 0.5 * rating::rho(p, 0.7, 0);
      EXPECT_NEAR(t.dp, dp, 1e-12);
      EXPECT_NEAR(t.dp, 0.25 * 0.25 / 0.25 + 0.0625 / 0.36 + 0.5 * 0.0625 / 0.49, 1e-12);
      EXPECT_NEAR(t.ni, (2.0 + 1.0) / (2.0 * 7.0) + 1.0 / 2.0, 1e-12);
      expect_same(t, rating::rate_with_octomap(map.octree(), view, prob, p, kAlongX), "corridor");
      // The same rating again: stamps of the previous one do not leak.
      expect_same(t, rater.rate(kAlongX), "again");
    }
  }
}

// DP with the detector's r0 (rho_range): rho = min(1, (r0 / d)^2 cos(theta)), every kernel and
// the OctoMap baseline alike.
TEST(Rating, CorridorWithRhoRange) {
  const auto map = corridor(corridor_state);
  const auto view = world::DenseView::of_known(map);
  const auto prob = probability_on(view, {{1, 1.0f}, {5, 1.0f}, {6, 1.0f}, {7, 0.5f}, {9, 1.0f}});
  for (const auto kernel : kernels()) {
    SCOPED_TRACE(kernel_name(kernel));
    RatingParams p = corridor_params(15);
    p.rho_range = 0.55;  // full resolution up to 0.55 m: voxel 5 (0.5 m) at 1, 6 and 7 fall off
    rating::Rater rater(view, prob, p);
    rater.use_kernel(kernel);
    const Terms t = rater.rate(kAlongX);
    EXPECT_NEAR(t.dp, 1.0 + 0.3025 / 0.36 + 0.5 * 0.3025 / 0.49, 1e-12);
    expect_same(t, rating::rate_with_octomap(map.octree(), view, prob, p, kAlongX), "rho_range");
  }
  RatingParams bad;
  bad.rho_range = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Rating, StampGenerationsWrap) {
  // 14-bit generations: the stamp box is cleared after 16383 ratings; every rating stays right.
  const auto map = corridor(corridor_state);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  const rating::Rater rater(view, none, corridor_params(1));
  int wrong = 0;
  for (int i = 0; i < 17000; ++i) {
    const Terms t = rater.rate(kAlongX);
    wrong += t.n != 7u || t.i_max != 2u || t.i_min != 1u;
  }
  EXPECT_EQ(wrong, 0);
}

TEST(Rating, NiIsZeroWithoutUnknownVoxels) {
  const auto map = corridor([](int x) { return x == 5 ? VoxelState::kOccupied : VoxelState::kFree; });
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  const Terms t = rating::Rater(view, none, corridor_params(1)).rate(kAlongX);
  EXPECT_EQ(t.n, 7u);
  EXPECT_EQ(t.i_max, 0u);
  EXPECT_EQ(t.i_min, 0u);
  EXPECT_EQ(t.ni, 0.0);
  EXPECT_EQ(t.dp, 0.0);
}

TEST(Rating, OccludersNearerThanRminStillOcclude) {
  const std::vector<float> none;
  {  // occupied at 0.2 m: Psi is empty, N is not
    const auto map = corridor([](int x) { return x == 2 ? VoxelState::kOccupied : corridor_state(x); });
    const auto view = world::DenseView::of_known(map);
    const auto prob = probability_on(view, {{5, 1.0f}, {6, 1.0f}});
    const Terms t = rating::Rater(view, prob, corridor_params(1)).rate(kAlongX);
    EXPECT_EQ(t.n, 7u);
    EXPECT_EQ(t.i_max, 0u);
    EXPECT_EQ(t.i_min, 0u);
    EXPECT_EQ(t.dp, 0.0);
    EXPECT_EQ(t.ni, 0.0);
  }
  {  // unknown at 0.2 m: it hides the unknown voxels behind for Imin, not for Imax
    const auto map = corridor([](int x) { return x == 2 ? VoxelState::kUnknown : corridor_state(x); });
    const auto view = world::DenseView::of_known(map);
    const Terms t = rating::Rater(view, none, corridor_params(1)).rate(kAlongX);
    EXPECT_EQ(t.n, 7u);
    EXPECT_EQ(t.i_max, 2u);
    EXPECT_EQ(t.i_min, 0u);
    EXPECT_NEAR(t.ni, 2.0 / 14.0, 1e-12);
  }
}

TEST(Rating, IminCountsTheFirstNonFreeVoxelOfAnyRay) {
  // A horizontal fan of 9 rays over a random map of free and unknown voxels: Imin is the set of
  // the rays' first non-free voxels (in range), even where another ray crosses that voxel after
  // its own first unknown voxel. The reference comes from OctoMap's key lists of the same rays;
  // the map must hold such a crossing for the test to mean something.
  RatingParams p;
  p.rmin = 0.25;
  p.rmax = 1.6;
  p.hfov = 1.2;
  p.rays_x = 9;
  p.rays_y = 1;
  p.z_head = 0.05;
  const Eigen::Vector3d sensor(0.063, 0.071, p.z_head);
  auto map = map_at(0.1);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Voxel> v;
  for (int y = -12; y <= 12; ++y)
    for (int x = 0; x <= 16; ++x)
      if (u(rng) < 0.8 || (x == 0 && y == 0)) v.push_back({x, y, 0, VoxelState::kFree});
  set_voxels(map, v);
  const auto view = world::DenseView::of_known(map);
  auto state = [&](const octomap::OcTreeKey& k) { return map.state(k); };
  // The rays' keys, their ends as the rating computes them (pan = tilt = 0: the rotation is exact).
  std::set<std::tuple<int, int, int>> first_unknown, behind_unknown;
  for (int i = 0; i < p.rays_x; ++i) {
    const double uu = std::tan(p.hfov / 2.0) * (2.0 * i / (p.rays_x - 1) - 1.0);
    const Eigen::Vector3d d = Eigen::Vector3d(uu, 0.0, 1.0).normalized();
    const Eigen::Vector3d e = sensor + p.rmax * Eigen::Vector3d(d.z(), -d.x(), -d.y());
    octomap::KeyRay ray;
    map.octree().computeRayKeys(
        octomap::point3d(static_cast<float>(sensor.x()), static_cast<float>(sensor.y()),
                         static_cast<float>(sensor.z())),
        octomap::point3d(static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z())),
        ray);
    bool seen = false;
    for (const auto& k : ray) {
      const Eigen::Vector3d c = map.center_of(k);
      const double d2 = (c - sensor).squaredNorm();
      const bool in = d2 >= p.rmin * p.rmin && d2 <= p.rmax * p.rmax;
      const auto t = std::make_tuple(int{k[0]}, int{k[1]}, int{k[2]});
      if (!seen && state(k) != VoxelState::kFree) {
        seen = true;
        if (in) first_unknown.insert(t);
      } else if (seen && in) {
        behind_unknown.insert(t);
      }
    }
  }
  std::size_t crossings = 0;
  for (const auto& t : first_unknown) crossings += behind_unknown.count(t);
  ASSERT_GT(crossings, 0u) << "the map holds no voxel first for one ray and behind an unknown for another";
  const std::vector<float> none;
  const core::SensorConfiguration c{sensor.x(), sensor.y(), 0.0, 0.0};
  for (const auto kernel : kernels()) {
    rating::Rater rater(view, none, p);
    rater.use_kernel(kernel);
    const Terms t = rater.rate(c);
    EXPECT_EQ(t.i_min, first_unknown.size()) << kernel_name(kernel);
    expect_same(t, rating::rate_with_octomap(map.octree(), view, none, p, c), kernel_name(kernel));
  }
}

TEST(Rating, OutsideTheViewIsUnknown) {
  // An empty map: every voxel unknown, the sensor's own (out of range) the first of every ray.
  const auto map = map_at(0.1);
  const auto view = world::DenseView::of_known(map);
  RatingParams p;
  p.rmax = 1.5;
  const std::vector<float> none;
  const Terms t = rating::Rater(view, none, p).rate({0.3, 0.2, 0.4, -0.2});
  EXPECT_GT(t.n, 300u);  // 10 x 10 rays of ~10 voxels in range
  EXPECT_EQ(t.i_max, t.n);
  EXPECT_EQ(t.i_min, 0u);
  EXPECT_NEAR(t.ni, 0.5, 1e-12);
  expect_same(t, rating::rate_with_octomap(map.octree(), view, none, p, {0.3, 0.2, 0.4, -0.2}), "empty");
}

TEST(Rating, Rho) {
  RatingParams p;
  p.rmin = 0.5;
  EXPECT_NEAR(rating::rho(p, 1.0, 0.0), 0.25, 1e-15);
  EXPECT_NEAR(rating::rho(p, 1.0, kPi / 3), 0.125, 1e-15);
  EXPECT_NEAR(rating::rho(p, 0.5, kPi / 3), 0.5, 1e-15);
  EXPECT_NEAR(rating::rho(p, 2.0, 0.0), 1.0 / 16, 1e-15);
  EXPECT_EQ(rating::rho(p, 0.25, 0.0), 1.0);  // nearer than rmin: clamped
  EXPECT_EQ(rating::rho(p, 0.0, 0.0), 1.0);
  EXPECT_EQ(rating::rho(p, 1.0, kPi / 2 + 0.1), 0.0);  // behind the image plane
  p.rho_range = 2.0;  // the detector's r0: full up to 2 m, then (r0 / d)^2
  EXPECT_EQ(rating::rho(p, 1.0, 0.0), 1.0);
  EXPECT_NEAR(rating::rho(p, 4.0, 0.0), 0.25, 1e-15);
}

TEST(Rating, RayCounts) {
  RatingParams p;                      // 3 m, 33 x 33 degrees
  EXPECT_EQ(p.rays_across(0.05), 37);  // ceil(6 tan(16.5 deg) / 0.05) + 1 = ceil(35.5) + 1
  EXPECT_EQ(p.rays_down(0.05), 37);
  EXPECT_EQ(p.rays_across(), 37);
  EXPECT_EQ(p.rays_across(0.1), 19);
  p.hfov = 60 * kPi / 180;
  EXPECT_EQ(p.rays_across(0.05), static_cast<int>(std::ceil(6 * std::tan(kPi / 6) / 0.05)) + 1);
  p.rays_x = 5;
  EXPECT_EQ(p.rays_across(0.05), 5);
  // Rater holds the effective numbers of its view's resolution.
  const auto map = map_at(0.1);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  const rating::Rater r(view, none, RatingParams{});
  EXPECT_EQ(r.params().rays_x, 19);
  EXPECT_EQ(r.params().rays_y, 19);
}

void expect_bad(const std::function<void(RatingParams&)>& change, const std::string& name) {
  RatingParams p;
  change(p);
  try {
    p.validate();
    ADD_FAILURE() << name << ": no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
  const auto map = map_at(0.1);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  EXPECT_THROW(rating::Rater(view, none, p), std::invalid_argument) << name;
  EXPECT_THROW(rating::rate_with_octomap(map.octree(), view, none, p, {}), std::invalid_argument) << name;
}

TEST(Rating, BadParamsThrowNamingTheParameter) {
  EXPECT_NO_THROW(RatingParams{}.validate());
  expect_bad([](RatingParams& p) { p.rmin = -0.1; }, "rmin");
  expect_bad([](RatingParams& p) { p.rmin = NAN; }, "rmin");
  expect_bad([](RatingParams& p) { p.rmax = 0.4; }, "rmax");
  expect_bad([](RatingParams& p) { p.rmax = INFINITY; }, "rmax");
  expect_bad([](RatingParams& p) { p.hfov = 0; }, "hfov");
  expect_bad([](RatingParams& p) { p.hfov = kPi; }, "hfov");
  expect_bad([](RatingParams& p) { p.vfov = -1; }, "vfov");
  expect_bad([](RatingParams& p) { p.rays_x = -1; }, "rays_x");
  expect_bad([](RatingParams& p) { p.rays_y = 5000; }, "rays_y");
  expect_bad([](RatingParams& p) { p.z_head = NAN; }, "z_head");
  expect_bad([](RatingParams& p) { p.alpha_avg = INFINITY; }, "alpha_avg");
  expect_bad([](RatingParams& p) { p.alpha_err = NAN; }, "alpha_err");
  // A probability that is not one value per voxel of the view.
  const auto map = corridor(corridor_state);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> short_p(3, 0.0f);
  EXPECT_THROW(rating::Rater(view, short_p, RatingParams{}), std::invalid_argument);
  EXPECT_THROW(rating::rate_with_octomap(map.octree(), view, short_p, RatingParams{}, {}),
               std::invalid_argument);
}

// A random map (seeded): a box of voxels half free, a tenth occupied, the rest unknown, and a
// random probability field; Rater must give the baseline's terms exactly.
void random_case(double resolution, int nx, int ny, int nz, bool prune, const RatingParams& p,
                 unsigned seed) {
  auto map = map_at(resolution);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Voxel> v;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const double r = u(rng);
        // coherent blocks too (pruned leaves): every voxel of an 8-block of one kind
        const bool block_free = ((x / 2) + (y / 2) + (z / 2)) % 7 == 0;
        if (block_free || r < 0.5)
          v.push_back({x, y, z, VoxelState::kFree});
        else if (r < 0.6)
          v.push_back({x, y, z, VoxelState::kOccupied});
      }
  set_voxels(map, v);
  if (prune) map.prune();
  const auto view = world::DenseView::of_known(map);
  std::vector<float> prob(view.cells().size());
  for (auto& q : prob) q = u(rng) < 0.3 ? 0.0f : static_cast<float>(u(rng));
  std::vector<rating::Rater> raters;
  for (const auto kernel : kernels()) {
    raters.emplace_back(view, prob, p);
    raters.back().use_kernel(kernel);
  }
  const double sx = nx * resolution, sy = ny * resolution;
  std::vector<core::SensorConfiguration> cs = {
      {sx / 2, sy / 2, 0.0, 0.0},        {sx / 2, sy / 2, kPi / 2, 0.0},    // axis-aligned: ties
      {sx / 2, sy / 2, kPi, kPi / 3},    {sx / 2, sy / 2, -kPi, -kPi / 3},  // pan at +-180, tilt +-60
      {sx / 3, sy / 4, kPi - 1e-9, 0.7}, {sx / 3, sy / 4, -kPi + 1e-9, -0.7},
      {sx / 4, sy / 3, 3.1, kPi / 3},    {sx / 4, sy / 3, -3.1, -kPi / 3},
      {0.5, 0.5, kPi / 4, kPi / 4},      {resolution * 3, resolution * 3, kPi / 4, 0.0},  // on borders
      {-1.0, -1.0, kPi / 4, -0.2},       {sx + 0.5, sy / 2, kPi, 0.1},                    // outside the view
  };
  for (int k = 0; k < 20; ++k)
    cs.push_back({u(rng) * sx, u(rng) * sy, (u(rng) * 2 - 1) * kPi, (u(rng) * 2 - 1) * kPi / 3});
  for (const auto& c : cs) {
    const Terms b = rating::rate_with_octomap(map.octree(), view, prob, p, c);
    for (const auto& rater : raters) {
      const Terms a = rater.rate(c);
      const std::string what = kernel_name(rater.kernel()) + ", seed " + std::to_string(seed) + " at (" +
                               std::to_string(c.x) + ", " + std::to_string(c.y) + ", " +
                               std::to_string(c.pan) + ", " + std::to_string(c.tilt) + ")";
      expect_same(a, b, what);
      EXPECT_LE(a.i_min, a.i_max) << what;
      EXPECT_LE(a.i_max, a.n) << what;
    }
  }
}

// DP with the detector's elevation factor (the target belief's eta): level voxels count in full,
// none counts when every elevation is too steep, and on random maps (voxels at every elevation)
// every kernel equals the OctoMap baseline; NI never changes.
TEST(Rating, DpWithTheElevationFactor) {
  const auto map = corridor(corridor_state);
  const auto view = world::DenseView::of_known(map);
  const auto prob = probability_on(view, {{1, 1.0f}, {5, 1.0f}, {6, 1.0f}, {7, 0.5f}, {9, 1.0f}});
  const RatingParams flat = corridor_params(1);
  const Terms t0 = rating::Rater(view, prob, flat).rate(kAlongX);
  ASSERT_GT(t0.dp, 0.0);
  for (const auto kernel : kernels()) {
    SCOPED_TRACE(kernel_name(kernel));
    RatingParams p = flat;
    p.elevation_full = 0.0;
    p.elevation_zero = 0.5;  // the corridor is level with the sensor: eta 1
    rating::Rater level(view, prob, p);
    level.use_kernel(kernel);
    EXPECT_NEAR(level.rate(kAlongX).dp, t0.dp, 1e-12);
    p.elevation_zero = 0.0;  // nothing detected at any elevation
    rating::Rater none(view, prob, p);
    none.use_kernel(kernel);
    const Terms t = none.rate(kAlongX);
    EXPECT_EQ(t.dp, 0.0);
    EXPECT_EQ(t.ni, t0.ni);
  }
  RatingParams q;
  q.rmax = 2.0;
  q.z_head = 1.0;
  q.elevation_full = 0.4;
  q.elevation_zero = 0.9;
  random_case(0.1, 40, 36, 22, true, q, 7);
  q.elevation_full = q.elevation_zero = 0.6;  // a step
  random_case(0.1, 40, 36, 22, true, q, 8);
  RatingParams bad;
  bad.elevation_full = 1.0;
  bad.elevation_zero = 0.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad.elevation_zero = 2.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Rating, Kernels) {
  const auto ks = kernels();
  ASSERT_FALSE(ks.empty());
  EXPECT_EQ(ks.front(), rating::RayKernel::kScalar);
  const auto map = map_at(0.1);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  const rating::Rater r(view, none, RatingParams{});
  EXPECT_NE(r.kernel(), rating::RayKernel::kAuto);  // the best one there is
  EXPECT_EQ(r.kernel(), ks.back());
}

TEST(Rating, EqualsOctomapBaselineOnRandomMaps) {
  RatingParams p;
  p.rmax = 2.0;
  p.z_head = 1.0;
  random_case(0.1, 40, 36, 22, false, p, 1);
  random_case(0.1, 40, 36, 22, true, p, 2);
  p.rays_x = 9;
  p.rays_y = 31;
  p.hfov = 1.2;
  p.z_head = 0.93;
  random_case(0.1, 30, 30, 20, true, p, 3);
  RatingParams q;  // the defaults at 5 cm (37 x 37 rays)
  q.z_head = 0.8;
  random_case(0.05, 64, 60, 32, true, q, 4);
  q.rmin = 0.0;  // every voxel from the sensor's on in range
  q.rmax = 1.2;
  q.z_head = 0.525;  // on a voxel border
  random_case(0.05, 40, 40, 24, false, q, 5);
  q.rmin = 0.3;
  q.rmax = 0.35;  // a thin shell: every key decided exactly
  q.rays_x = q.rays_y = 21;
  random_case(0.05, 40, 40, 24, false, q, 6);
}

// Candidates as the visibility map makes them (column centres, orientation bins' centres) are
// rated with ray templates: equal to the baseline, exactly, near the origin and 150 m from it
// (coarser float rounding: more rays re-walked, and some whose keys are not the template's),
// with and without the elevation factor; and equal to the DDA alone.
void column_case(int offset, const RatingParams& p, unsigned seed, rating::RateCounts& counts) {
  auto map = map_at(0.05);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int nx = 64, ny = 60, nz = 32;
  std::vector<Voxel> v;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const double r = u(rng);
        if (r < 0.55)
          v.push_back({offset + x, offset + y, z, VoxelState::kFree});
        else if (r < 0.6)
          v.push_back({offset + x, offset + y, z, VoxelState::kOccupied});
      }
  set_voxels(map, v);
  const auto view = world::DenseView::of_known(map);
  std::vector<float> prob(view.cells().size());
  for (auto& q : prob) q = u(rng) < 0.3 ? 0.0f : static_cast<float>(u(rng) * 1e-3);
  auto templates = std::make_shared<rating::RayTemplateCache>();
  rating::Rater with(view, prob, p, templates), without(view, prob, p), scalar(view, prob, p, templates);
  without.use_templates(false);
  scalar.use_kernel(rating::RayKernel::kScalar);  // the templates' scalar DP and re-walks
  for (int i = 0; i < 24; ++i) {
    // The first at the map's corners: rays and whole rows of voxels outside the view.
    const int kx = offset + (i < 4 ? (i % 2) * (nx - 1) : static_cast<int>(u(rng) * nx)),
              ky = offset + (i < 4 ? (i / 2) * (ny - 1) : static_cast<int>(u(rng) * ny));
    const int k = i < 4 ? (i % 2 == 0 ? 10 : 0) : static_cast<int>(u(rng) * 20) % 20,  // corners: outwards
        j = static_cast<int>(u(rng) * 10) % 10;
    const core::SensorConfiguration c{(kx + 0.5) * 0.05, (ky + 0.5) * 0.05,
                                      core::wrap_angle(k * (2 * kPi / 20)),
                                      -kPi / 2 + (j + 0.5) * (kPi / 10)};
    const Terms b = rating::rate_with_octomap(map.octree(), view, prob, p, c);
    const std::string what = "offset " + std::to_string(offset) + " at (" + std::to_string(c.x) + ", " +
                             std::to_string(c.y) + ", bins " + std::to_string(k) + ", " + std::to_string(j) +
                             ")";
    expect_same(with.rate(c), b, "templates, " + what);
    expect_same(without.rate(c), b, "DDA, " + what);
    expect_same(scalar.rate(c), b, "templates, scalar, " + what);
  }
  EXPECT_EQ(with.counts().templated, 24u);
  EXPECT_EQ(with.counts().dda, 0u);
  EXPECT_EQ(without.counts().templated, 0u);
  EXPECT_GE(templates->stats().built, 1u);
  counts.templated += with.counts().templated;
  counts.rays_checked += with.counts().rays_checked;
  counts.rays_different += with.counts().rays_different;
}

TEST(Rating, TemplatesEqualTheBaselineAtColumnCentres) {
  RatingParams p;  // the defaults at 5 cm: 37 x 37 rays
  p.z_head = 0.8;
  rating::RateCounts near, far;
  column_case(0, p, 11, near);
  column_case(3000, p, 12, far);  // 150 m from the origin
  p.elevation_full = 0.4;
  p.elevation_zero = 0.9;
  p.z_head = 0.525;  // on a voxel border
  column_case(0, p, 13, near);
  EXPECT_GT(near.rays_checked, 0u);
  EXPECT_GT(far.rays_checked, near.rays_checked);
  EXPECT_GT(far.rays_different, 0u);  // the path for rays off their template ran
}

// A cache that does not build on demand: an orientation's ratings are the DDA's and want its
// template; wanted twice at the plane asked for, prepare_wanted builds it, and the next rating
// uses it, with the same terms.
TEST(Rating, TemplatesWantedAreBuiltLater) {
  auto map = map_at(0.05);
  std::vector<Voxel> v;
  for (int x = 0; x < 80; ++x)  // a floor 4 x 2 m
    for (int y = 0; y < 40; ++y) v.push_back({x, y, 0, VoxelState::kOccupied});
  set_voxels(map, v);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> prob(view.cells().size(), 1e-3f);
  RatingParams p;
  p.z_head = 1.0;
  auto templates = std::make_shared<rating::RayTemplateCache>(std::size_t{64} << 20, false);
  rating::Rater r(view, prob, p, templates);
  const core::SensorConfiguration c{(10 + 0.5) * 0.05, (19 + 0.5) * 0.05, 0.0, -kPi / 2 + 3.5 * kPi / 10};
  const Terms first = r.rate(c);
  EXPECT_EQ(r.counts().dda, 1u);
  EXPECT_FALSE(templates->prepare_wanted(p.z_head));  // wanted once: not yet
  r.rate(c);
  EXPECT_FALSE(templates->prepare_wanted(p.z_head + 0.1));  // another plane's: forgotten
  r.rate(c);
  r.rate(c);  // wanted again
  EXPECT_TRUE(templates->prepare_wanted(p.z_head));
  EXPECT_FALSE(templates->prepare_wanted(p.z_head));
  EXPECT_EQ(r.counts().dda, 4u);
  EXPECT_EQ(templates->stats().built, 1u);
  const Terms second = r.rate(c);
  EXPECT_EQ(r.counts().templated, 1u);
  expect_same(second, first, "the template's terms against the DDA's");
  EXPECT_GT(first.n, 0u);
  EXPECT_GT(first.dp, 0.0);
}

// A configuration off the column centres is the DDA's.
TEST(Rating, OffTheColumnCentresTheDda) {
  const auto map = map_at(0.05);
  const auto view = world::DenseView::of_known(map);
  const std::vector<float> none;
  rating::Rater r(view, none, RatingParams{});
  r.rate({0.025, 0.025, 0.0, 0.0});
  r.rate({0.03, 0.025, 0.0, 0.0});
  r.rate({0.025, 0.0251, 0.0, 0.0});
  EXPECT_EQ(r.counts().templated, 1u);
  EXPECT_EQ(r.counts().dda, 2u);
}

// NI with other weights than the Rater's (a rating job carries the planner's): eq. 4 on the counts.
TEST(NewInformation, WeightsOfTheJob) {
  Terms t;
  t.i_min = 1;
  t.i_max = 2;
  t.n = 4;
  EXPECT_DOUBLE_EQ(new_information(t, 1.0, 1.0), 3.0 / 8.0 + 0.5);
  EXPECT_DOUBLE_EQ(new_information(t, 1.0, 0.0), 3.0 / 8.0);
  EXPECT_DOUBLE_EQ(new_information(t, 0.0, 2.0), 1.0);
  t.i_max = 0;
  t.i_min = 0;
  EXPECT_DOUBLE_EQ(new_information(t, 1.0, 1.0), 0.0);
}

}  // namespace
