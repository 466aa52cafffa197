// The planning library: each strategy's score on hand-computed cases, the factory's errors, the
// repeat rule (pan wraps, tilt counts), ring views aimed at their position in preference order,
// look-around views in their order.
#include "vsearch/planning/strategy.hpp"
#include "vsearch/planning/views.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace vsearch::planning {
namespace {

RatedView view(double dp, double ni, std::uint32_t i_max, double nf, double mc) {
  RatedView v;
  v.x = 1;
  v.y = 2;
  v.dp = dp;
  v.ni = ni;
  v.i_max = i_max;
  v.nf = nf;
  v.mc = mc;
  return v;
}

TEST(Strategy, OursIsEq2AndTheGainPerMotionInTheWideSearch) {
  auto s = make_strategy("visibility");
  Weights w;
  w.lambda_dp = 1e6;
  w.lambda_ni = 1000;
  w.lambda_mc = 0.1;
  const RatedView v = view(0.002, 0.5, 300, 4.0, 80.0);
  EXPECT_DOUBLE_EQ(s->rate(v, w), 1e6 * 0.002 + 1000 * 0.5 - 0.1 * 80.0);  // eq. 2 (deep search)
  w.wide = true;
  EXPECT_DOUBLE_EQ(s->rate(v, w), 1e6 * 0.002 + 1000 * 0.5 - 0.1 * 80.0);  // no cost length: eq. 2
  w.cost_length_m = 5;
  EXPECT_DOUBLE_EQ(s->rate(v, w), (2000.0 + 500.0) / (1.0 + 4.0 / 5.0));
  // The same gain twice as far scores less.
  EXPECT_GT(s->rate(v, w), s->rate(view(0.002, 0.5, 300, 8.0, 160.0), w));
  EXPECT_EQ(s->wide_lambda_dp(1e6), 1e6);
  EXPECT_FALSE(s->known_target());
  // The chance of detection's part of the gain: lambda_dp DP.
  EXPECT_DOUBLE_EQ(s->detection_gain(v, w), 2000.0);
  EXPECT_DOUBLE_EQ(s->gain(v, w), 2500.0);
  EXPECT_DOUBLE_EQ(make_strategy("random")->detection_gain(v, w), 0.0);
  EXPECT_DOUBLE_EQ(make_strategy("imax")->detection_gain(v, w), 0.0);
}

TEST(Strategy, ExploreDropsDpInTheWideSearchOnly) {
  auto s = make_strategy("explore");
  EXPECT_EQ(s->wide_lambda_dp(1e6), 0.0);
  Weights w;
  w.lambda_dp = 1e6;
  EXPECT_DOUBLE_EQ(s->rate(view(0.01, 0.5, 0, 1, 10), w), make_strategy("visibility")->rate(view(0.01, 0.5, 0, 1, 10), w));
}

TEST(Strategy, BaselinesAndOracle) {
  Weights w;
  w.lambda_ni = 10;  // the deep search's: imax keeps the exploration's
  w.lambda_ni_explore = 1000;
  w.lambda_mc = 0.1;
  EXPECT_DOUBLE_EQ(make_strategy("nearest_frontier")->rate(view(1, 1, 1, 3.5, 9), w), -3.5);
  EXPECT_DOUBLE_EQ(make_strategy("imax")->rate(view(1, 1, 250, 3.5, 9), w), 1000.0 * 250 - 0.9);
  StrategyParams p;
  p.target = Eigen::Vector3d(4, 6, 0.5);
  auto o = make_strategy("oracle", p);
  EXPECT_DOUBLE_EQ(o->rate(view(0, 0, 0, 0, 0), w), -5.0);  // (1, 2) to (4, 6)
  EXPECT_TRUE(o->worth_looking_first(-2.0, -3.0, 2.0));   // 1 m nearer the target
  EXPECT_FALSE(o->worth_looking_first(-2.8, -3.0, 2.0));  // 0.2 m nearer
  auto ours = make_strategy("visibility");
  EXPECT_TRUE(ours->worth_looking_first(300, 100, 2.0));
  EXPECT_FALSE(ours->worth_looking_first(150, 100, 2.0));
  EXPECT_FALSE(ours->worth_looking_first(-1, -5, 2.0));  // negative scores: never
  ASSERT_TRUE(o->known_target());
  EXPECT_EQ(*o->known_target(), *p.target);
}

TEST(Strategy, RandomIsSeededAndInUnitInterval) {
  StrategyParams p;
  p.seed = 7;
  auto a = make_strategy("random", p), b = make_strategy("random", p);
  p.seed = 8;
  auto c = make_strategy("random", p);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a->rate({}, {}), y = b->rate({}, {}), z = c->rate({}, {});
    EXPECT_EQ(x, y);
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
    differs = differs || x != z;
  }
  EXPECT_TRUE(differs);
}

TEST(Strategy, FactoryNamesAndErrors) {
  for (const auto& n : strategy_names()) {
    StrategyParams p;
    p.target = Eigen::Vector3d(0, 0, 0);
    EXPECT_EQ(make_strategy(n, p)->name(), n);
  }
  try {
    make_strategy("greedy");
    FAIL() << "an unknown strategy was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("visibility, random, nearest_frontier, imax, oracle, explore"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(make_strategy("oracle"), std::invalid_argument);
  StrategyParams nan;
  nan.target = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_THROW(make_strategy("oracle", nan), std::invalid_argument);
}

TEST(Views, RepeatRuleWrapsPanAndCountsTilt) {
  const RepeatRule rule{0.3, 20 * M_PI / 180};
  const core::SensorConfiguration a{1, 1, M_PI - 0.1, -0.3};
  EXPECT_TRUE(same_view(a, {1.1, 1.1, -M_PI + 0.1, -0.3}, rule));  // 0.2 rad apart across the wrap
  EXPECT_FALSE(same_view(a, {1.1, 1.1, M_PI - 0.1, -0.3 + 0.46}, rule));  // 26 degrees more tilt
  RepeatRule pan_only = rule;
  pan_only.tilt = false;
  EXPECT_TRUE(same_view(a, {1.1, 1.1, M_PI - 0.1, -0.3 + 0.46}, pan_only));
  EXPECT_FALSE(same_view(a, {1.4, 1.0, M_PI - 0.1, -0.3}, rule));  // 0.4 m away
  EXPECT_TRUE(seen_before(a, {{5, 5, 0, 0}, {1, 1.2, M_PI, -0.25}}, rule));
  EXPECT_FALSE(seen_before(a, {}, rule));
}

TEST(Views, RingViewsAimAtThePositionPreferredDistanceFirst) {
  const Eigen::Vector3d t(3, 2, 0.8);
  const auto rings = ring_views(t, 1.4, -M_PI / 2, M_PI / 2);
  ASSERT_EQ(rings.size(), 64u);
  EXPECT_EQ(rings.front().ring, 0);
  EXPECT_DOUBLE_EQ(rings.front().distance, 1.5);
  EXPECT_EQ(rings.back().ring, 3);
  for (const auto& r : rings) {
    const core::SensorConfiguration& v = r.view;
    EXPECT_NEAR(std::hypot(v.x - t.x(), v.y - t.y()), r.distance, 1e-12);
    // The line of sight passes through the position.
    const Eigen::Vector3d los(std::cos(v.tilt) * std::cos(v.pan), std::cos(v.tilt) * std::sin(v.pan), std::sin(v.tilt));
    const Eigen::Vector3d to = t - Eigen::Vector3d(v.x, v.y, 1.4);
    EXPECT_NEAR(los.dot(to.normalized()), 1.0, 1e-12);
  }
  // A head that cannot look down that far gets none of the views that need it.
  EXPECT_TRUE(ring_views({3, 2, -2.0}, 1.4, -0.5, 0.5).empty());
}

// Where the detector is sure of a place: a floor place below the 1.4 m head from 1.9 m (35 degrees)
// to 2.69 m (3.0 m away); a table top from 0.83 m; nothing for a place 3 m below.
TEST(Views, SureDistancesAndRingsAtThem) {
  const double full = 35 * M_PI / 180;
  const auto floor = planning::sure_distances(1.33, 0.6, 3.0, full);
  ASSERT_EQ(floor.size(), 3u);
  const double near = 1.33 / std::tan(full), far = std::sqrt(9.0 - 1.33 * 1.33);
  EXPECT_NEAR(floor[0], near + 0.1 * (far - near), 1e-9);
  EXPECT_NEAR(floor[1], 0.5 * (near + far), 1e-9);
  EXPECT_NEAR(floor[2], far - 0.1 * (far - near), 1e-9);
  const auto table = planning::sure_distances(0.58, 0.6, 3.0, full);
  ASSERT_EQ(table.size(), 3u);
  EXPECT_GT(table[0], 0.58 / std::tan(full));
  EXPECT_TRUE(planning::sure_distances(3.0, 0.6, 3.0, full).empty());
  // Without the elevation limit, rmin bounds the near end.
  EXPECT_NEAR(planning::sure_distances(0.0, 0.6, 3.0, M_PI / 2)[0], 0.6 + 0.24, 1e-9);
  // Rings at those distances, 12 bearings each, aimed at the place.
  const Eigen::Vector3d at(2.0, 3.0, 0.07);
  const auto rings = planning::ring_views(at, 1.4, -M_PI / 2, M_PI / 2, floor, 12);
  ASSERT_EQ(rings.size(), 36u);
  for (const auto& r : rings) {
    EXPECT_NEAR(std::hypot(r.view.x - at.x(), r.view.y - at.y()), floor[r.ring], 1e-9);
    EXPECT_NEAR(r.view.tilt, std::atan2(at.z() - 1.4, floor[r.ring]), 1e-12);
    EXPECT_NEAR(std::cos(r.view.pan), (at.x() - r.view.x) / floor[r.ring], 1e-9);
  }
}

TEST(Views, LookAroundOrder) {
  const auto v = look_around_views({1, 2, 0.5, 0}, {-0.3, -0.8});
  ASSERT_EQ(v.size(), 16u);
  EXPECT_DOUBLE_EQ(v[0].pan, 0.5);
  EXPECT_NEAR(v[1].pan, 0.5 + M_PI / 4, 1e-12);
  EXPECT_NEAR(v[2].pan, 0.5 - M_PI / 4, 1e-12);
  EXPECT_EQ(v[0].tilt, -0.3);
  EXPECT_EQ(v[8].tilt, -0.8);
  for (const auto& c : v) {
    EXPECT_EQ(c.x, 1);
    EXPECT_EQ(c.y, 2);
  }
}

}  // namespace
}  // namespace vsearch::planning
