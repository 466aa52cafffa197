// The target probability grid against hand-computed values: uniform prior, detector model
// (range, frustum, resolution factor), a miss (Bayes, hand denominators), a detection (kernel
// values exp(-1/2) one voxel away), sum p = 1 through 20 seeded random updates, bad input.
#include "vsearch/probability/target_probability.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace vsearch::probability {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Runs f, expects it to throw E with `part` in its message.
template <typename E, typename F>
void expect_throw_with(F&& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one mentioning '" << part << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

ProbabilityGrid line_grid(std::vector<double> p, double res, Eigen::Vector3d origin) {
  ProbabilityGrid g;
  g.origin = origin;
  g.resolution = res;
  g.nx = static_cast<int>(p.size());
  g.ny = 1;
  g.nz = 1;
  g.p = std::move(p);
  return g;
}

// 4 x 1 x 1, res 0.5, centres (0.5 + 0.5 i, 0, 1) exactly: seen by a camera at (0, 0, 1) with
// pan = tilt = 0 along its line of sight at d = 0.5, 1, 1.5, 2.
ProbabilityGrid four() { return line_grid({0.1, 0.2, 0.3, 0.4}, 0.5, {0.25, -0.25, 0.75}); }

TEST(Grid, UniformAndCentres) {
  const Eigen::Vector3d o(1.0, -2.0, 0.5);
  const ProbabilityGrid g = uniform(o, 0.25, 2, 2, 2, [](std::size_t i) { return i != 2 && i != 5; });
  ASSERT_EQ(g.size(), 8u);
  ASSERT_EQ(g.p.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(g.p[i], i == 2 || i == 5 ? 0.0 : 1.0 / 6.0) << i;
  EXPECT_NEAR(g.sum(), 1.0, 1e-15);
  EXPECT_TRUE(g.centre(0).isApprox(o + Eigen::Vector3d(0.125, 0.125, 0.125)));
  // i = 6: ix = 0, iy = 1, iz = 1 (x fastest).
  EXPECT_TRUE(g.centre(6).isApprox(o + Eigen::Vector3d(0.125, 0.375, 0.375)));
  EXPECT_THROW(g.centre(8), std::out_of_range);
}

TEST(Grid, UniformBadInput) {
  const auto all = [](std::size_t) { return true; };
  expect_throw_with<std::invalid_argument>(
      [] { uniform(Eigen::Vector3d::Zero(), 0.1, 3, 1, 1, [](std::size_t) { return false; }); }, "no voxel");
  expect_throw_with<std::invalid_argument>([&] { uniform(Eigen::Vector3d::Zero(), 0.0, 3, 1, 1, all); },
                                           "resolution");
  expect_throw_with<std::invalid_argument>([&] { uniform(Eigen::Vector3d::Zero(), 0.1, 3, 0, 1, all); }, "ny");
  expect_throw_with<std::invalid_argument>([&] { uniform(Eigen::Vector3d(kNaN, 0, 0), 0.1, 3, 1, 1, all); },
                                           "origin");
}

TEST(Detector, RangeFrustumAndResolutionFactor) {
  DetectorModel m;  // rmin 0.5, rmax 3, hfov 33 deg, vfov 25.1 deg, p_max 0.9, z_head 1.4
  const core::SensorConfiguration c;  // at (0, 0), looking along +x
  const auto b = [&](double x, double y, double z) { return detection_probability(m, c, {x, y, z}); };
  // On the line of sight: p_max at rmin, (rmin / d)^2 p_max farther, 0 outside [rmin, rmax].
  EXPECT_DOUBLE_EQ(b(0.5, 0, 1.4), 0.9);
  EXPECT_DOUBLE_EQ(b(1.0, 0, 1.4), 0.9 * 0.25);
  EXPECT_DOUBLE_EQ(b(2.0, 0, 1.4), 0.9 / 16.0);
  EXPECT_DOUBLE_EQ(b(3.0, 0, 1.4), 0.9 / 36.0);
  EXPECT_EQ(b(0.49, 0, 1.4), 0.0);
  EXPECT_EQ(b(3.01, 0, 1.4), 0.0);
  EXPECT_EQ(b(-1.0, 0, 1.4), 0.0);  // behind
  // Frustum at d = 2 ahead: half-width 2 tan(16.5 deg) = 0.5924, half-height 2 tan(12.55 deg) = 0.4453.
  EXPECT_GT(b(2.0, 0.58, 1.4), 0.0);
  EXPECT_GT(b(2.0, -0.58, 1.4), 0.0);
  EXPECT_EQ(b(2.0, 0.60, 1.4), 0.0);
  EXPECT_EQ(b(2.0, -0.60, 1.4), 0.0);
  EXPECT_GT(b(2.0, 0, 1.4 + 0.44), 0.0);
  EXPECT_EQ(b(2.0, 0, 1.4 + 0.45), 0.0);
  EXPECT_EQ(b(2.0, 0, 1.4 - 0.45), 0.0);
  // Off axis: p_max (rmin / d)^2 cos(theta), d = sqrt(4.25), cos(theta) = 2 / d.
  const double d = std::sqrt(4.25);
  EXPECT_NEAR(b(2.0, 0.5, 1.4), 0.9 * (0.25 / 4.25) * (2.0 / d), 1e-15);
  // Near rmin off axis, rho < 1 by cos(theta) alone.
  EXPECT_NEAR(b(0.5, 0.1, 1.4), 0.9 * (0.25 / 0.26) * (0.5 / std::sqrt(0.26)), 1e-15);
}

TEST(Detector, PanTiltAndPosition) {
  DetectorModel m;
  m.z_head = 1.0;
  core::SensorConfiguration c{1.0, 2.0, kPi / 2.0, 0.0};  // at (1, 2) looking along +y
  EXPECT_NEAR(detection_probability(m, c, {1.0, 3.0, 1.0}), 0.9 * 0.25, 1e-15);
  EXPECT_EQ(detection_probability(m, c, {2.0, 2.0, 1.0}), 0.0);  // 90 deg off
  c.tilt = -0.4;  // looking down
  const Eigen::Vector3d on_axis = Eigen::Vector3d(1.0, 2.0, 1.0) + 2.0 * core::line_of_sight(c.pan, c.tilt);
  EXPECT_NEAR(detection_probability(m, c, on_axis), 0.9 / 16.0, 1e-14);
  EXPECT_EQ(detection_probability(m, c, {1.0, 4.0, 1.0}), 0.0);  // level: 0.4 rad above, out of vfov
}

TEST(Detector, SteepViewsDetectLess) {
  DetectorModel m;
  m.elevation_full = 35 * kPi / 180;
  m.elevation_zero = 62 * kPi / 180;
  m.vfov = 170 * kPi / 180;  // a tall frustum: only the elevation decides here
  core::SensorConfiguration c{0.0, 0.0, 0.0, -kPi / 4};  // at (0, 0, 1.4) looking 45 deg down along +x
  DetectorModel flat = m;
  flat.elevation_full = flat.elevation_zero = kPi / 2;
  const auto at = [](double phi_deg) {  // the voxel 1 m away, the camera phi above it
    const double phi = phi_deg * kPi / 180;
    return Eigen::Vector3d(std::cos(phi), 0.0, 1.4 - std::sin(phi));
  };
  for (double phi : {10.0, 35.0})  // up to elevation_full: as without the factor
    EXPECT_DOUBLE_EQ(detection_probability(m, c, at(phi)), detection_probability(flat, c, at(phi))) << phi;
  // In between: linear, (62 - phi) / 27.
  EXPECT_NEAR(detection_probability(m, c, at(50)), detection_probability(flat, c, at(50)) * 12.0 / 27.0, 1e-12);
  EXPECT_GT(detection_probability(flat, c, at(62)), 0.0);
  EXPECT_EQ(detection_probability(m, c, at(62)), 0.0);
  EXPECT_EQ(detection_probability(m, c, at(80)), 0.0);
  // Looking up at a voxel above the camera counts the same (|phi|).
  const core::SensorConfiguration up{0.0, 0.0, 0.0, kPi / 4};
  const Eigen::Vector3d above(std::cos(50 * kPi / 180), 0.0, 1.4 + std::sin(50 * kPi / 180));
  EXPECT_NEAR(detection_probability(m, up, above), detection_probability(flat, up, above) * 12.0 / 27.0, 1e-12);
}

TEST(Detector, BadInput) {
  DetectorModel m;
  expect_throw_with<std::invalid_argument>(
      [&] { detection_probability(m, core::SensorConfiguration{kNaN, 0, 0, 0}, {1, 0, 1.4}); }, "configuration");
  expect_throw_with<std::invalid_argument>(
      [&] { detection_probability(m, core::SensorConfiguration{}, {1, kNaN, 1.4}); }, "voxel_centre");
  m.rmax = 0.4;
  expect_throw_with<std::invalid_argument>(
      [&] { detection_probability(m, core::SensorConfiguration{}, {1, 0, 1.4}); }, "rmax");
  m = DetectorModel{};
  m.p_max = 1.5;
  expect_throw_with<std::invalid_argument>(
      [&] { detection_probability(m, core::SensorConfiguration{}, {1, 0, 1.4}); }, "p_max");
  m = DetectorModel{};
  m.elevation_full = 0.5;
  m.elevation_zero = 0.4;
  expect_throw_with<std::invalid_argument>(
      [&] { detection_probability(m, core::SensorConfiguration{}, {1, 0, 1.4}); }, "elevation_zero");
  m.elevation_full = -0.1;
  expect_throw_with<std::invalid_argument>(
      [&] { detection_probability(m, core::SensorConfiguration{}, {1, 0, 1.4}); }, "elevation_full");
}

TEST(Miss, HandComputedWithB) {
  ProbabilityGrid g = four();
  // P = 0.2 * 0.5 + 0.3 * 0.5 = 0.25; posterior p (1 - b) / 0.75.
  EXPECT_NEAR(update_miss_with(g, {0.0, 0.5, 0.5, 0.0}), 0.25, 1e-15);
  EXPECT_NEAR(g.p[0], 0.1 / 0.75, 1e-15);  // 0.1333..
  EXPECT_NEAR(g.p[1], 0.1 / 0.75, 1e-15);  // 0.1333..
  EXPECT_NEAR(g.p[2], 0.2, 1e-15);
  EXPECT_NEAR(g.p[3], 0.4 / 0.75, 1e-15);  // 0.5333..
  EXPECT_NEAR(g.sum(), 1.0, 1e-15);
}

TEST(Miss, HandComputedWithDetector) {
  DetectorModel m;
  m.z_head = 1.0;
  m.rmin = 0.5;
  m.rmax = 1.2;
  m.p_max = 0.5;
  const core::SensorConfiguration c;
  // b = (0.5, 0.5 * 0.25, 0, 0) (d = 0.5, 1; 1.5 and 2 beyond rmax): P = 0.05 + 0.025.
  ProbabilityGrid g = four();
  std::vector<std::size_t> asked;
  EXPECT_NEAR(update_miss(g, m, c, [&](std::size_t i) { asked.push_back(i); return true; }), 0.075, 1e-15);
  EXPECT_EQ(asked, (std::vector<std::size_t>{0, 1}));  // only where p > 0 and b > 0
  const double want[4] = {0.05 / 0.925, 0.175 / 0.925, 0.3 / 0.925, 0.4 / 0.925};  // 0.0541 0.1892 0.3243 0.4324
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g.p[i], want[i], 1e-15) << i;
  // Voxel 0 occluded: b = (0, 0.125, 0, 0), P = 0.025.
  g = four();
  EXPECT_NEAR(update_miss(g, m, c, [](std::size_t i) { return i != 0; }), 0.025, 1e-15);
  const double want2[4] = {0.1 / 0.975, 0.175 / 0.975, 0.3 / 0.975, 0.4 / 0.975};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g.p[i], want2[i], 1e-15) << i;
  // Nothing in view: unchanged, P = 0.
  g = four();
  const core::SensorConfiguration away{0, 0, kPi, 0};
  EXPECT_EQ(update_miss(g, m, away, [](std::size_t) { return true; }), 0.0);
  EXPECT_EQ(g.p, four().p);
}

TEST(Miss, BadInputLeavesGridUnchanged) {
  ProbabilityGrid g = four();
  const std::vector<double> before = g.p;
  expect_throw_with<std::domain_error>([&] { update_miss_with(g, {1.0, 1.0, 1.0, 1.0}); }, "certain");
  expect_throw_with<std::invalid_argument>([&] { update_miss_with(g, {0.0, 0.5}); }, "b.size()");
  expect_throw_with<std::invalid_argument>([&] { update_miss_with(g, {0.0, 1.5, 0.0, 0.0}); }, "b[1]");
  expect_throw_with<std::invalid_argument>(
      [&] { update_miss(g, DetectorModel{}, core::SensorConfiguration{0, 0, kNaN, 0}, [](std::size_t) { return true; }); },
      "configuration");
  EXPECT_EQ(g.p, before);
  ProbabilityGrid broken = four();
  broken.p.pop_back();
  expect_throw_with<std::invalid_argument>([&] { update_miss_with(broken, {0, 0, 0}); }, "p.size()");
  broken = four();
  broken.p[2] = -0.1;
  expect_throw_with<std::invalid_argument>([&] { update_miss_with(broken, {0, 0, 0, 0}); }, "p must be");
}

// 3 x 1 x 1, res 0.1: centres 0.05, 0.15, 0.25 on x; a detection at the middle centre with
// sigma 0.1 gives k = (exp(-1/2), 1, exp(-1/2)) = (0.60653.., 1, 0.60653..).
ProbabilityGrid three() { return line_grid({0.2, 0.3, 0.5}, 0.1, Eigen::Vector3d::Zero()); }

TEST(Detection, HandComputed) {
  ProbabilityGrid g = three();
  const Eigen::Vector3d x = g.centre(1);
  update_detection(g, x, 1.0);
  // (0.2 e, 0.3, 0.5 e) / (0.7 e + 0.3), e = exp(-1/2).
  EXPECT_NEAR(g.p[0], 0.16741776117067644, 1e-14);
  EXPECT_NEAR(g.p[1], 0.4140378359026323, 1e-14);
  EXPECT_NEAR(g.p[2], 0.4185444029266911, 1e-14);
  EXPECT_NEAR(g.sum(), 1.0, 1e-15);

  g = three();
  update_detection(g, x, 0.5);
  // factors 1 - L + L k = (0.5 + 0.5 e, 1, 0.5 + 0.5 e); sum 0.86228573..
  EXPECT_NEAR(g.p[0], 0.18631070910067302, 1e-14);
  EXPECT_NEAR(g.p[1], 0.34791251814764457, 1e-14);
  EXPECT_NEAR(g.p[2], 0.4657767727516825, 1e-14);
  EXPECT_NEAR(g.sum(), 1.0, 1e-15);

  g = three();
  update_detection(g, x, 0.0);  // nothing changes (the prior already sums to 1)
  EXPECT_EQ(g.p, three().p);

  g = three();
  update_detection(g, x, 1.0, 0.05);  // sigma 0.05: k one voxel away = exp(-2)
  const double e2 = std::exp(-2.0);
  const double n = 0.7 * e2 + 0.3;
  EXPECT_NEAR(g.p[0], 0.2 * e2 / n, 1e-15);
  EXPECT_NEAR(g.p[1], 0.3 / n, 1e-15);
}

TEST(Detection, BadInputLeavesGridUnchanged) {
  ProbabilityGrid g = three();
  expect_throw_with<std::invalid_argument>([&] { update_detection(g, {0.1, 0.0, 0.0}, 1.5); }, "likelihood");
  expect_throw_with<std::invalid_argument>([&] { update_detection(g, {0.1, 0.0, 0.0}, -0.1); }, "likelihood");
  expect_throw_with<std::invalid_argument>([&] { update_detection(g, {0.1, 0.0, 0.0}, kNaN); }, "likelihood");
  expect_throw_with<std::invalid_argument>([&] { update_detection(g, {kNaN, 0.0, 0.0}, 0.5); }, "position x");
  expect_throw_with<std::invalid_argument>(
      [&] { update_detection(g, {std::numeric_limits<double>::infinity(), 0.0, 0.0}, 0.5); }, "position x");
  expect_throw_with<std::invalid_argument>([&] { update_detection(g, {0.1, 0.0, 0.0}, 0.5, 0.0); }, "sigma");
  // L = 1 far away: the kernel underflows to 0 everywhere.
  expect_throw_with<std::domain_error>([&] { update_detection(g, {100.0, 0.0, 0.0}, 1.0); }, "0 everywhere");
  EXPECT_EQ(g.p, three().p);
}

TEST(Sequence, TwentyRandomUpdatesKeepSumOne) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const ProbabilityGrid g0 =
      uniform({-0.5, -0.5, 0.2}, 0.2, 6, 5, 4, [&](std::size_t) { return u(rng) < 0.7; });
  ProbabilityGrid g = g0;
  DetectorModel m;
  m.rmin = 0.3;
  m.rmax = 2.5;
  m.hfov = 1.5;
  m.vfov = 1.2;
  m.z_head = 1.0;
  int misses_with_effect = 0;
  for (int step = 0; step < 20; ++step) {
    const std::vector<double> prior = g.p;
    if (step % 2 == 0) {
      const core::SensorConfiguration c{-1.0 + 2.0 * u(rng), -1.0 + 2.0 * u(rng), kPi * (2.0 * u(rng) - 1.0),
                                        -0.6 * u(rng)};
      std::vector<bool> vis(g.size());
      for (std::size_t i = 0; i < vis.size(); ++i) vis[i] = u(rng) < 0.8;
      const double pd = update_miss(g, m, c, [&](std::size_t i) { return static_cast<bool>(vis[i]); });
      // Independent check of the posterior: p (1 - b) / (1 - P).
      double want_pd = 0.0;
      std::vector<double> b(g.size(), 0.0);
      for (std::size_t i = 0; i < b.size(); ++i) {
        b[i] = vis[i] ? detection_probability(m, c, g.centre(i)) : 0.0;
        want_pd += prior[i] * b[i];
      }
      EXPECT_NEAR(pd, want_pd, 1e-14) << step;
      for (std::size_t i = 0; i < b.size(); ++i) EXPECT_NEAR(g.p[i], prior[i] * (1.0 - b[i]) / (1.0 - pd), 1e-14);
      if (pd > 0.0) ++misses_with_effect;
    } else {
      const Eigen::Vector3d x(-0.5 + 1.2 * u(rng), -0.5 + 1.0 * u(rng), 0.2 + 0.8 * u(rng));
      update_detection(g, x, u(rng), 0.1 + 0.2 * u(rng));
    }
    EXPECT_NEAR(g.sum(), 1.0, 1e-12) << "step " << step;
    for (std::size_t i = 0; i < g.p.size(); ++i) {
      EXPECT_GE(g.p[i], 0.0);
      if (g0.p[i] == 0.0) {
        EXPECT_EQ(g.p[i], 0.0);  // a voxel that cannot hold the target never does
      }
    }
  }
  EXPECT_GT(misses_with_effect, 3);  // the views did see part of the grid
}

// The most probable places: windows of most mass, at their centroid, spaced, the first first.
TEST(MassPlaces, WindowsOfMostMassSpacedApart) {
  ProbabilityGrid g;
  g.resolution = 0.1;
  g.nx = 40;
  g.ny = 20;
  g.nz = 10;
  g.p.assign(g.size(), 0.0);
  auto put = [&](double x, double y, double z, double v) { g.p[*g.voxel_at({x, y, z})] += v; };
  put(1.05, 1.05, 0.75, 0.3);  // a table top's pair of voxels: 0.5 in all
  put(1.15, 1.05, 0.75, 0.2);
  put(3.05, 0.55, 0.05, 0.3);  // on the floor
  put(1.45, 1.05, 0.05, 0.15);  // 0.4 m from the first: inside its spacing
  put(0.05, 1.95, 0.95, 0.05);  // a corner
  const auto places = mass_places(g, 0.25, 8, 1.0, 0.02);
  ASSERT_EQ(places.size(), 3u);
  EXPECT_NEAR(places[0].mass, 0.65, 1e-12);  // the table pair and the voxel 0.3 m from it (window 5 x 5)
  EXPECT_NEAR(places[0].position.z(), (0.5 * 0.75 + 0.15 * 0.05) / 0.65, 1e-9);
  EXPECT_NEAR(places[1].mass, 0.3, 1e-12);
  EXPECT_NEAR(places[1].position.x(), 3.05, 1e-9);
  EXPECT_NEAR(places[1].position.y(), 0.55, 1e-9);
  EXPECT_NEAR(places[2].mass, 0.05, 1e-12);
  // 5 columns hold mass (total 1), a window is 25 columns: an even spread would fill one window.
  EXPECT_NEAR(places[0].concentration, 0.65, 1e-12);
  ProbabilityGrid flat = g;
  std::fill(flat.p.begin(), flat.p.end(), 1.0 / static_cast<double>(flat.size()));
  const auto even = mass_places(flat, 0.25, 1);
  ASSERT_EQ(even.size(), 1u);
  EXPECT_NEAR(even[0].concentration, 1.0, 1e-9);  // flat: as an even spread
  EXPECT_EQ(mass_places(g, 0.25, 2).size(), 2u);  // at most k
  EXPECT_EQ(mass_places(g, 0.25, 8, 1.0, 0.1).size(), 2u);  // the corner holds less than a tenth of the first
  ProbabilityGrid empty = g;
  std::fill(empty.p.begin(), empty.p.end(), 0.0);
  EXPECT_TRUE(mass_places(empty, 0.25).empty());
}

}  // namespace
}  // namespace vsearch::probability
