// The mission's state machine without DDS: the budget, the repeat rule (tilt counts searching),
// oscillations, the second pass with repeats, low-information options, wide / deep / sweep and
// their weights, the confirm view, the oracle, looks first, refusals, stuck and nothing new; and
// its ways on a small 2D map (GridWays: a walk, a look first where the walk ends, a ring view).
#include "vsearch/planning/mission.hpp"
#include "vsearch/planning/ways.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace vsearch::planning {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Ways where every goal has a straight walk except those whose x is in `unpathed`; a look first
// stands 1 m short of its goal; a view of a position stands 1.5 m west of it; no look around
// unless `around` is set.
class FakeWays : public Ways {
 public:
  std::set<double> unpathed;
  std::optional<core::SensorConfiguration> around;
  std::optional<std::vector<Eigen::Vector2d>> path_to(const core::SensorConfiguration& g) override {
    if (unpathed.count(g.x)) return std::nullopt;
    return std::vector<Eigen::Vector2d>{{0, 0}, {g.x, g.y}};
  }
  std::optional<Walk> look_first(const core::SensorConfiguration& g, const Fresh& fresh) override {
    (void)fresh;  // as GridWays: the last tilt tried, fresh or not
    const core::SensorConfiguration v{g.x - 1, g.y, 0, -60 * kDeg};
    return Walk{v, {{0, 0}, {v.x, v.y}}};
  }
  std::optional<Walk> view_of(const Eigen::Vector3d& p, const Fresh& fresh) override {
    const core::SensorConfiguration v{p.x() - 1.5, p.y(), 0, -20 * kDeg};
    if (!fresh(v)) return std::nullopt;
    return Walk{v, {{0, 0}, {v.x, v.y}}};
  }
  std::optional<core::SensorConfiguration> look_around(const Fresh& fresh) override {
    if (around && fresh(*around)) return around;
    return std::nullopt;
  }
};

Option option(double x, double y, double pan_deg, double tilt_deg, double rf, std::uint32_t i_max = 1000) {
  return {0, {x, y, pan_deg * kDeg, tilt_deg * kDeg}, rf, i_max, true};
}

MissionRules rules(bool search, std::uint32_t budget = 10) {
  MissionRules r;
  r.budget = budget;
  r.search = search;
  r.max_refusals = 3;
  return r;
}

struct Fixture {
  std::unique_ptr<Strategy> strategy = make_strategy("visibility");
  Mission m;
  FakeWays ways;
  core::Counters counters;
  explicit Fixture(bool search, std::uint32_t budget = 10) { m.begin(rules(search, budget), *strategy); }
  std::optional<Goal> next(std::vector<Option> list,
                           std::optional<Eigen::Vector3d> detection = std::nullopt) {
    EXPECT_FALSE(m.decided(std::move(list)));
    return m.next_goal(ways, detection, counters);
  }
};

TEST(Mission, TheBudgetEndsIt) {
  Fixture f(false, 2);
  f.m.reached({0, 0, 0, 0});
  EXPECT_FALSE(f.m.after_view(std::nullopt));
  f.m.reached({1, 0, 0, 0});
  const auto end = f.m.after_view(std::nullopt);
  ASSERT_TRUE(end);
  EXPECT_EQ(end->state, "done");
  EXPECT_EQ(end->reason, "view budget spent (2 views)");
  EXPECT_EQ(f.m.views, 2u);
  EXPECT_EQ(f.m.taken.size(), 2u);
}

TEST(Mission, RepeatsAreStallsAndTiltCountsSearching) {
  // The same place and pan, 29 degrees apart in tilt: a repeat exploring, another view searching
  // (a table top and the floor below it).
  for (bool search : {false, true}) {
    Fixture f(search);
    f.m.reached({1, 1, 0, -20 * kDeg});
    const auto g = f.next({option(1.1, 1, 5, -49, 10), option(4, 1, 0, -20, 5)});
    ASSERT_TRUE(g);
    EXPECT_EQ(g->kind, GoalKind::kOption);
    EXPECT_DOUBLE_EQ(g->walk.view.x, search ? 1.1 : 4.0) << "search " << search;
    EXPECT_EQ(f.m.stalls, search ? 0u : 1u);
    EXPECT_EQ(f.m.stall_reasons["repeated_goal"], search ? 0u : 1u);
  }
}

TEST(Mission, GoingBackAndForthIsAStall) {
  Fixture f(false);
  f.m.reached({0, 0, 0, 0});          // A
  f.m.reached({3, 0, 0, 0});          // B
  f.m.reached({0, 0, 90 * kDeg, 0});  // A again, looking elsewhere
  // B again, looking elsewhere: A -> B -> A -> B.
  const auto g = f.next({option(3, 0, 180, 0, 10), option(0, 3, 0, 0, 1)});
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(g->walk.view.y, 3.0);
  EXPECT_EQ(f.m.stall_reasons["oscillation"], 1u);
}

TEST(Mission, ASearchGoesAgainWithRepeatsAllowed) {
  Fixture f(true);
  f.m.reached({1, 1, 0, 0});
  const auto g = f.next({option(1.05, 1, 0, 0, 10)});
  ASSERT_TRUE(g) << "searching, the budget ends the search, not the repeat rule";
  EXPECT_DOUBLE_EQ(g->walk.view.x, 1.05);
  EXPECT_FALSE(f.m.allow_repeats);
  Fixture e(false);  // exploring: a repeat is not a view
  e.m.reached({1, 1, 0, 0});
  EXPECT_FALSE(e.next({option(1.05, 1, 0, 0, 10)}));
  // A look around from where it stands comes first.
  e.ways.around = core::SensorConfiguration{1, 1, M_PI, -20 * kDeg};
  const auto around = e.next({option(1.05, 1, 0, 0, 10)});
  ASSERT_TRUE(around);
  EXPECT_EQ(around->kind, GoalKind::kLookAround);
}

TEST(Mission, ARefusedGoalIsNotSentAgain) {
  Fixture f(false);
  EXPECT_FALSE(f.m.refused_goal({2, 2, 0, 0}, "no way"));
  const auto g = f.next({option(2, 2, 0, 0, 10), option(5, 5, 0, 0, 1)});
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 5.0);
  EXPECT_EQ(f.m.stalls, 0u);
}

TEST(Mission, RefusalsInARowFailIt) {
  Fixture f(false);
  EXPECT_FALSE(f.m.refused_goal({2, 2, 0, 0}, "a"));
  EXPECT_FALSE(f.m.refused_goal({3, 2, 0, 0}, "b"));
  f.m.reached({0, 0, 0, 0});  // a view between: the count starts again
  EXPECT_FALSE(f.m.refused_goal({4, 2, 0, 0}, "c"));
  EXPECT_FALSE(f.m.refused_goal({5, 2, 0, 0}, "d"));
  const auto end = f.m.refused_goal({6, 2, 0, 0}, "e");
  ASSERT_TRUE(end);
  EXPECT_EQ(end->state, "failed");
  EXPECT_EQ(end->reason, "3 next views in a row refused by the gateway, the last: e");
  EXPECT_EQ(f.m.refused, 5u);
}

TEST(Mission, StuckBeforeHalfTheBudgetOrWithNoViewFails) {
  Fixture f(false, 10);
  EXPECT_EQ(f.m.end("done", "x").state, "failed");
  EXPECT_EQ(f.m.end("done", "x").reason, "no view taken: x");
  for (int k = 0; k < 4; ++k) f.m.reached({double(k), 0, 0, 0});
  EXPECT_EQ(f.m.stuck("none").state, "failed");
  EXPECT_EQ(f.m.stuck("none").reason, "stuck after 4 of 10 views (less than half the budget): none");
  f.m.reached({9, 0, 0, 0});
  EXPECT_EQ(f.m.stuck("none").state, "done");
  EXPECT_EQ(f.m.end("done", "x").state, "done");
}

TEST(Mission, NothingNewEndsAnExplorationNotASearch) {
  for (bool search : {false, true}) {
    Fixture f(search, 50);
    for (int k = 0; k < 3; ++k) {
      f.m.reached({double(k), 0, 0, 0});
      f.m.integrated(k == 1 ? 5000 : 10, true, f.counters);
      f.m.integrated(10, false, f.counters);  // taken again: not counted
    }
    EXPECT_EQ(f.m.nothing_new, 1u);
    f.m.reached({5, 0, 0, 0});
    f.m.integrated(10, true, f.counters);
    f.m.reached({6, 0, 0, 0});
    f.m.integrated(10, true, f.counters);
    const auto end = f.m.after_view(std::nullopt);
    EXPECT_EQ(bool(end), !search);
    if (end) {
      EXPECT_EQ(end->reason, "3 views in a row revealed nothing new");
    }
  }
}

TEST(Mission, LowInformationEndsAnExplorationAndTurnsASearchToTheSweep) {
  Fixture e(false);
  const auto end = e.m.decided({option(1, 1, 0, 0, 10, 50)});
  ASSERT_TRUE(end);
  EXPECT_EQ(end->reason,
            "the unknown space reachable from the robot is exhausted: the best candidate would see 50 "
            "unknown voxels (< 200)");
  // One low-information option among others is skipped.
  const auto g = e.next({option(1, 1, 0, 0, 10, 50), option(2, 1, 0, 0, 1, 500)});
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 2.0);

  Fixture s(true);
  EXPECT_FALSE(s.m.decided({option(1, 1, 0, 0, 10, 50)}));
  EXPECT_TRUE(s.m.exhausted);
  EXPECT_FALSE(s.m.after_view(BeliefSummary{}));
  EXPECT_EQ(s.m.mode, "sweep");
  EXPECT_DOUBLE_EQ(s.m.lambda_ni, s.m.rules.lambda_ni_deep);
  const auto sweep = s.m.next_goal(s.ways, std::nullopt, s.counters);  // over what is known
  ASSERT_TRUE(sweep);
  EXPECT_DOUBLE_EQ(sweep->walk.view.x, 1.0);
}

TEST(Mission, ASearchWhoseRichOptionsAreRepeatsGoesOnByDp) {
  // Small room seed 3: the two options that could reveal min_expected_voxels were views taken
  // already; every other one was skipped as low in information, and the robot looked around
  // where it stood for the rest of the budget, never at the target's place (p 0.14 there).
  Fixture s(true);
  s.ways.around = core::SensorConfiguration{0, 0, M_PI, -20 * kDeg};
  s.m.reached({2, 3, 0, 0});
  s.m.refused_goal({4, 3, 0, 0}, "no way");
  const auto g = s.next({option(2, 3, 0, 0, 10, 2800), option(4, 3, 0, 0, 9, 900),
                         option(3, 1, 0, -50, 5, 40), option(1, 1, 0, 0, 1, 30)});
  ASSERT_TRUE(g);
  EXPECT_EQ(g->kind, GoalKind::kOption);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 3.0) << "the best option by RF not taken, low in information or not";
  EXPECT_TRUE(s.m.exhausted);
  EXPECT_FALSE(s.m.after_view(BeliefSummary{}));
  EXPECT_EQ(s.m.mode, "sweep");
  // A rich option not taken yet keeps the wide search and its rule.
  Fixture w(true);
  w.m.reached({2, 3, 0, 0});
  const auto h =
      w.next({option(2, 3, 0, 0, 10, 2800), option(3, 1, 0, -50, 5, 40), option(5, 1, 0, 0, 1, 300)});
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->walk.view.x, 5.0);
  EXPECT_FALSE(w.m.exhausted);
}

TEST(Mission, AViewWorthItsChanceOfDetectionIsTakenThoughItRevealsLittle) {
  // Small room seed 3: the view of a thing on the floor (p 0.46), its place seen already, was
  // skipped as low in information for 11 views while the robot looked at the ceiling.
  auto rated = [](double x, double rf, std::uint32_t i_max, double detection) {
    Option o = option(x, 1, 0, -30, rf, i_max);
    o.gain = rf;
    o.detection = detection;
    return o;
  };
  Fixture w(true);
  const auto g = w.next({rated(1, 10, 40, 9), rated(2, 5, 1000, 0)});
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 1.0) << "a view mostly worth its chance of detection was skipped";
  EXPECT_EQ(w.counters.get("mission.low_information"), 0u);
  // Worth mostly what it reveals, and revealing little: skipped, as before.
  Fixture n(true);
  const auto h = n.next({rated(1, 10, 40, 4), rated(2, 5, 1000, 0)});
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->walk.view.x, 2.0);
  EXPECT_EQ(n.counters.get("mission.low_information"), 1u);
  // Exploring, detection is no part of the worth.
  Fixture e(false);
  const auto x = e.next({rated(1, 10, 40, 9), rated(2, 5, 1000, 0)});
  ASSERT_TRUE(x);
  EXPECT_DOUBLE_EQ(x->walk.view.x, 2.0);
}

TEST(Mission, ADetectionIsConfirmedFirstThenFound) {
  Fixture f(true);
  f.m.reached({0, 0, 0, 0});
  BeliefSummary b;
  b.detected = b.has_position = true;
  b.confidence = 0.5;
  b.best = {4, 2, 0.7};
  EXPECT_FALSE(f.m.after_view(b));
  EXPECT_EQ(f.m.mode, "deep");
  EXPECT_DOUBLE_EQ(f.m.lambda_dp, f.m.rules.lambda_dp_deep);
  EXPECT_DOUBLE_EQ(f.m.lambda_ni, f.m.rules.lambda_ni_deep);
  Weights exploring;
  EXPECT_FALSE(f.m.weights(exploring).wide);
  const auto g = f.next({option(8, 8, 0, 0, 10)}, b.best);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->kind, GoalKind::kConfirm);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 2.5);
  EXPECT_EQ(f.counters.get("mission.confirm_view"), 1u);
  f.m.reached(g->walk.view);
  b.confidence = 0.95;
  const auto end = f.m.after_view(b);
  ASSERT_TRUE(end);
  EXPECT_EQ(end->state, "done");
  EXPECT_TRUE(f.m.found);
  EXPECT_EQ(end->reason.rfind("found: confidence 0.95", 0), 0u) << end->reason;
  // The detection refuted: wide again, with the strategy's wide weights.
  Fixture r(true);
  EXPECT_FALSE(r.m.after_view(b = BeliefSummary{true, true, 0.5, {4, 2, 0.7}}));
  EXPECT_FALSE(r.m.after_view(BeliefSummary{}));
  EXPECT_EQ(r.m.mode, "wide");
  EXPECT_DOUBLE_EQ(r.m.lambda_dp, r.m.rules.lambda_dp_wide);
  EXPECT_TRUE(r.m.weights(exploring).wide);
}

TEST(Mission, TheOracleWalksToTheTruthAndExploreHasNoDp) {
  StrategyParams p;
  p.target = Eigen::Vector3d(6, 3, 0.4);
  auto oracle = make_strategy("oracle", p);
  Mission m;
  m.begin(rules(true), *oracle);
  FakeWays ways;
  core::Counters counters;
  EXPECT_FALSE(m.decided({option(1, 1, 0, 0, 10)}));
  const auto g = m.next_goal(ways, std::nullopt, counters);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->kind, GoalKind::kOracle);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 4.5);
  auto explore = make_strategy("explore");
  m.begin(rules(true), *explore);
  EXPECT_DOUBLE_EQ(m.lambda_dp, 0.0);
}

TEST(Mission, AMuchBetterGoalBeyondUnseenFloorIsLookedAtFirst) {
  Fixture f(false);
  f.ways.unpathed = {7.0};
  auto g = f.next({option(7, 1, 0, 0, 10), option(2, 1, 0, 0, 1)});
  ASSERT_TRUE(g);
  EXPECT_EQ(g->kind, GoalKind::kLookFirst);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 6.0);
  EXPECT_DOUBLE_EQ(g->rating, 10.0);
  g = f.next({option(7, 1, 0, 0, 1.5), option(2, 1, 0, 0, 1)});  // not worth it: the reachable one
  ASSERT_TRUE(g);
  EXPECT_EQ(g->kind, GoalKind::kOption);
  EXPECT_DOUBLE_EQ(g->walk.view.x, 2.0);
  g = f.next({option(7, 1, 0, 0, 1.5)});  // nothing else has a walk
  ASSERT_TRUE(g);
  EXPECT_EQ(g->kind, GoalKind::kLookFirst);
  f.m.reached(g->walk.view);  // that look taken: the same look again is a stall, not a view
  EXPECT_FALSE(f.next({option(7, 1, 0, 0, 1.5)}));
  EXPECT_EQ(f.m.stall_reasons["look_first_repeat"], 1u);
}

// A 4 x 2 m map at 0.1 m: the body may walk x < 2 m (seen floor), the way goes on beyond (open).
struct SmallMap {
  world::Grid2D grid;
  std::vector<std::uint8_t> walk, open;
  SmallMap() {
    grid.resolution = 0.1;
    grid.width = 40;
    grid.height = 20;
    grid.cells.assign(800, static_cast<std::uint8_t>(world::Cell2D::kFree));
    open.assign(800, 0);
    walk.assign(800, 0);
    for (int y = 0; y < 20; ++y)
      for (int x = 20; x < 40; ++x) walk[y * 40 + x] = 1;
  }
};

TEST(GridWays, WalksLooksFirstWhereTheWalkEndsAndViewsAPositionFromItsRing) {
  SmallMap map;
  WaysParams p;
  p.robot.tilt_min = -M_PI / 2;
  p.robot.tilt_max = M_PI / 2;
  p.robot.vfov = 30 * kDeg;
  GridWays ways(map.grid, map.walk, map.open, {0.57, 1.04, 0, 0}, 1.4, p);  // off its cell's centre
  const Fresh any = [](const core::SensorConfiguration&) { return true; };
  const auto path = ways.path_to({1.55, 1.05, 0, 0});
  ASSERT_TRUE(path);
  EXPECT_NEAR(path->front().x(), 0.57, 1e-9);  // from where the robot stands, not its cell's centre
  EXPECT_NEAR(path->front().y(), 1.04, 1e-9);
  EXPECT_NEAR(path->back().x(), 1.55, 1e-9);
  EXPECT_FALSE(ways.path_to({3.05, 1.05, 0, 0})) << "beyond the walk";
  // Looking first at the way to 3.05: from the last walkable cell, along the way, at -60 degrees;
  // that view taken, one field of view higher.
  const auto look = ways.look_first({3.05, 1.05, 0, 0}, any);
  ASSERT_TRUE(look);
  EXPECT_NEAR(look->view.x, 1.95, 1e-9);
  EXPECT_NEAR(look->view.pan, 0.0, 1e-9);
  EXPECT_NEAR(look->view.tilt, -60 * kDeg, 1e-9);
  EXPECT_NEAR(look->path.back().x(), 1.95, 1e-9);
  EXPECT_NEAR(look->path.front().x(), 0.57, 1e-9);
  const auto higher = ways.look_first({3.05, 1.05, 0, 0}, [&](const core::SensorConfiguration& v) {
    return std::abs(v.tilt - look->view.tilt) > 1e-6;
  });
  ASSERT_TRUE(higher);
  EXPECT_NEAR(higher->view.tilt, -30 * kDeg, 1e-9);
  EXPECT_FALSE(ways.look_first({1.55, 1.05, 0, 0}, any)) << "a way seen all along needs no look";
  // A view of a position at 1.8 m: from its preferred ring (1.5 m), on the walk, aimed at it.
  const Eigen::Vector3d at(1.85, 1.05, 0.5);
  const auto view = ways.view_of(at, any);
  ASSERT_TRUE(view);
  EXPECT_NEAR(std::hypot(view->view.x - at.x(), view->view.y - at.y()), 1.5, 1e-6);
  EXPECT_LT(view->view.x, 2.0);
  EXPECT_NEAR(view->view.pan, std::atan2(at.y() - view->view.y, at.x() - view->view.x), 1e-6);
  EXPECT_NEAR(view->view.tilt, std::atan2(0.5 - 1.4, 1.5), 1e-6);
  ASSERT_FALSE(view->path.empty());
  EXPECT_NEAR(view->path.back().x(), view->view.x, 1e-9);  // the walk ends at the view itself
  EXPECT_NEAR(view->path.back().y(), view->view.y, 1e-9);
  // Nothing fresh: none.
  EXPECT_FALSE(ways.view_of(at, [](const core::SensorConfiguration&) { return false; }));
  const auto around = ways.look_around(any);
  ASSERT_TRUE(around);
  EXPECT_NEAR(around->x, 0.57, 1e-9);
}

}  // namespace
}  // namespace vsearch::planning
