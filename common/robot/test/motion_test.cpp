// The robot's motion library against hand-computed values for the HRP-2's defaults (walking
// 0.25 m/s, turning 30 deg/s, head 60 deg/s, head pan +-90 deg): durations of straight and
// turning motions, the distance of L-shaped and diagonal A* chains (collinear cell steps merged),
// turning the short way across +-pi, view goals clamped to the head's limits and the refusals
// (head limits, non-finite input), at() interpolation and clamping, samples() spacing, and the
// identity duration = distance / v + turning / w + head phase on random seeded paths.
#include "vsearch/robot/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace vsearch::robot {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kEps = 1e-9;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const core::RobotDescription kRobot{};

RobotPose pose(double x, double y, double yaw, double pan = 0.0, double tilt = 0.0) {
  RobotPose p;
  p.body = {x, y, yaw};
  p.head_pan = pan;
  p.head_tilt = tilt;
  return p;
}

// An A* chain of cell steps (res apart) from `from` in direction (dx, dy) (cells), n steps.
void append_steps(std::vector<Eigen::Vector2d>& path, int dx, int dy, int n, double res = 0.1) {
  for (int i = 0; i < n; ++i) path.push_back(path.back() + res * Eigen::Vector2d(dx, dy));
}

void expect_well_formed(const Trajectory& tr) {
  ASSERT_FALSE(tr.points.empty());
  EXPECT_EQ(tr.points.front().t, 0.0);
  for (std::size_t i = 0; i < tr.points.size(); ++i) {
    const double yaw = tr.points[i].pose.body.yaw;
    EXPECT_GT(yaw, -M_PI);
    EXPECT_LE(yaw, M_PI);
    if (i > 0) {
      EXPECT_GT(tr.points[i].t, tr.points[i - 1].t) << "waypoint " << i;
    }
  }
}

// --- time_parametrise: durations, distance, merging ------------------------------------------

TEST(TimeParametrise, StraightAheadOneMetre) {
  std::vector<Eigen::Vector2d> path{{0.0, 0.0}};
  append_steps(path, 1, 0, 10);  // (0, 0) .. (1, 0)
  const Trajectory tr = time_parametrise(pose(0, 0, 0), path, 0.0, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  ASSERT_EQ(tr.points.size(), 2u);  // start, end of the one straight segment
  EXPECT_NEAR(tr.duration(), 4.0, kEps);
  EXPECT_NEAR(tr.distance(), 1.0, kEps);
  EXPECT_NEAR(tr.turning(), 0.0, kEps);
  EXPECT_NEAR(tr.head_rotation(), 0.0, kEps);
  EXPECT_NEAR(tr.points.back().pose.body.x, 1.0, kEps);
}

TEST(TimeParametrise, TurnWalkTurnHead) {
  // Face north (90 deg at 30 deg/s: 3 s), walk 1 m (4 s), turn back to 0 (3 s), head pan
  // 0 -> 60 deg (1 s at 60 deg/s) and tilt 0 -> -30 deg (0.5 s) together: 1 s. Total 11 s.
  std::vector<Eigen::Vector2d> path{{0.0, 0.0}};
  append_steps(path, 0, 1, 10);
  const Trajectory tr = time_parametrise(pose(0, 0, 0), path, 0.0, 60 * kDeg, -30 * kDeg, kRobot);
  expect_well_formed(tr);
  ASSERT_EQ(tr.points.size(), 5u);
  EXPECT_NEAR(tr.points[1].t, 3.0, kEps);
  EXPECT_NEAR(tr.points[1].pose.body.yaw, M_PI / 2, kEps);
  EXPECT_NEAR(tr.points[2].t, 7.0, kEps);
  EXPECT_NEAR(tr.points[2].pose.body.y, 1.0, kEps);
  EXPECT_NEAR(tr.points[3].t, 10.0, kEps);
  EXPECT_NEAR(tr.points[3].pose.body.yaw, 0.0, kEps);
  EXPECT_NEAR(tr.duration(), 11.0, kEps);
  EXPECT_NEAR(tr.turning(), M_PI, kEps);
  EXPECT_NEAR(tr.head_rotation(), 90 * kDeg, kEps);
  // The head keeps its start angles until the last phase.
  for (std::size_t i = 0; i + 1 < tr.points.size(); ++i) {
    EXPECT_EQ(tr.points[i].pose.head_pan, 0.0);
    EXPECT_EQ(tr.points[i].pose.head_tilt, 0.0);
  }
  EXPECT_NEAR(tr.points.back().pose.head_pan, 60 * kDeg, kEps);
  EXPECT_NEAR(tr.points.back().pose.head_tilt, -30 * kDeg, kEps);
}

// Holding the yaw: the same path (north 1 m, facing east) walked sideways at half the speed (8 s),
// no turn on the way, then the turn to the final yaw (90 deg: 3 s), then the head.
TEST(TimeParametrise, HoldingTheYawWalksSideways) {
  std::vector<Eigen::Vector2d> path{{0.0, 0.0}};
  append_steps(path, 0, 1, 10);
  const Trajectory tr = time_parametrise(pose(0, 0, 0), path, M_PI / 2, 0.0, 0.0, kRobot, Gait::kHoldYaw);
  expect_well_formed(tr);
  ASSERT_EQ(tr.points.size(), 3u);  // start, end of the walk, end of the turn
  EXPECT_NEAR(tr.points[1].t, 8.0, kEps);
  EXPECT_NEAR(tr.points[1].pose.body.yaw, 0.0, kEps);
  EXPECT_NEAR(tr.points[1].pose.body.y, 1.0, kEps);
  EXPECT_NEAR(tr.duration(), 11.0, kEps);
  EXPECT_NEAR(tr.turning(), M_PI / 2, kEps);
  // Straight ahead it is the usual walk; at 45 degrees off the heading cos(45) of the speed.
  std::vector<Eigen::Vector2d> ahead{{0.0, 0.0}};
  append_steps(ahead, 1, 0, 10);
  EXPECT_NEAR(time_parametrise(pose(0, 0, 0), ahead, 0.0, 0.0, 0.0, kRobot, Gait::kHoldYaw).duration(), 4.0, kEps);
  std::vector<Eigen::Vector2d> diagonal{{0.0, 0.0}, {1.0, 1.0}};
  EXPECT_NEAR(time_parametrise(pose(0, 0, 0), diagonal, 0.0, 0.0, 0.0, kRobot, Gait::kHoldYaw).duration(),
              std::sqrt(2.0) / (0.25 * std::cos(M_PI / 4)), 1e-9);
  // Every sample keeps the start's yaw until the walk ends.
  for (const auto& p : tr.samples(0.05, 5 * kDeg))
    if (p.body.y < 1.0 - 1e-9) {
      EXPECT_NEAR(p.body.yaw, 0.0, kEps);
    }
}

TEST(TimeParametrise, LShapedAStarPath) {
  // 1 m east then 0.5 m north, in cell steps, from (0.05, 0.05) (a cell centre).
  std::vector<Eigen::Vector2d> path{{0.05, 0.05}};
  append_steps(path, 1, 0, 10);
  append_steps(path, 0, 1, 5);
  const Trajectory tr = time_parametrise(pose(0.05, 0.05, 0), path, M_PI / 2, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  ASSERT_EQ(tr.points.size(), 4u);  // start, corner, turn at the corner, end
  EXPECT_NEAR(tr.points[1].pose.body.x, 1.05, kEps);
  EXPECT_NEAR(tr.points[1].pose.body.y, 0.05, kEps);
  EXPECT_NEAR(tr.distance(), 1.5, kEps);
  EXPECT_NEAR(tr.turning(), M_PI / 2, kEps);
  EXPECT_NEAR(tr.duration(), 1.5 / 0.25 + 3.0, kEps);
  EXPECT_NEAR(tr.points.back().pose.body.x, 1.05, kEps);
  EXPECT_NEAR(tr.points.back().pose.body.y, 0.55, kEps);
}

TEST(TimeParametrise, DiagonalAndDuplicatePointsMerge) {
  // A diagonal chain with duplicated points (closer than 1e-6) is one segment.
  std::vector<Eigen::Vector2d> path{{0.0, 0.0}};
  for (int i = 1; i <= 4; ++i) {
    path.emplace_back(0.1 * i, 0.1 * i);
    path.emplace_back(0.1 * i + 1e-8, 0.1 * i - 1e-8);
  }
  const Trajectory tr = time_parametrise(pose(0, 0, M_PI / 4), path, M_PI / 4, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  ASSERT_EQ(tr.points.size(), 2u);
  EXPECT_NEAR(tr.distance(), 0.4 * std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(tr.turning(), 0.0, 1e-7);
}

TEST(TimeParametrise, ReversalIsKept) {
  // East 1 m then back west 0.5 m: collinear but not the same direction, so the robot turns
  // round (pi, 6 s) at the far end.
  std::vector<Eigen::Vector2d> path{{0.0, 0.0}};
  append_steps(path, 1, 0, 10);
  append_steps(path, -1, 0, 5);
  const Trajectory tr = time_parametrise(pose(0, 0, 0), path, M_PI, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  ASSERT_EQ(tr.points.size(), 4u);
  EXPECT_NEAR(tr.distance(), 1.5, kEps);
  EXPECT_NEAR(tr.turning(), M_PI, kEps);
  EXPECT_NEAR(tr.duration(), 6.0 + 6.0, kEps);
  EXPECT_NEAR(tr.points.back().pose.body.x, 0.5, kEps);
}

TEST(TimeParametrise, StartOffPathWalksThereFirst) {
  // path[0] 5 cm behind the robot (yaw 0): turn round, walk there, turn back east along the path.
  std::vector<Eigen::Vector2d> path{{-0.05, 0.0}};
  append_steps(path, 1, 0, 5);
  const Trajectory tr = time_parametrise(pose(0, 0, 0), path, 0.0, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  EXPECT_NEAR(tr.distance(), 0.05 + 0.5, kEps);
  EXPECT_NEAR(tr.turning(), 2 * M_PI, kEps);
  EXPECT_NEAR(tr.points.back().pose.body.x, 0.45, kEps);
}

TEST(TimeParametrise, StartWithinOneMillimetreIsTheStart) {
  std::vector<Eigen::Vector2d> path{{0.0005, -0.0005}};
  append_steps(path, 1, 0, 4);
  const Trajectory tr = time_parametrise(pose(0, 0, 0), path, 0.0, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  // From the start itself to path[1] (a bearing 0.005 rad off east), then east along the rest:
  // start, tiny turn, walk, tiny turn back, walk.
  ASSERT_EQ(tr.points.size(), 5u);
  EXPECT_NEAR(tr.points[2].pose.body.x, 0.1005, kEps);
  EXPECT_NEAR(tr.distance(), std::hypot(0.1005, 0.0005) + 0.3, kEps);
  EXPECT_NEAR(tr.turning(), 2 * std::atan2(0.0005, 0.1005), kEps);
  EXPECT_NEAR(tr.points.back().pose.body.x, 0.4005, kEps);
}

TEST(TimeParametrise, NoWalk) {
  // Empty path, or only the start: a turn on the spot and the head.
  for (const auto& path : {std::vector<Eigen::Vector2d>{}, std::vector<Eigen::Vector2d>{{1.0, 2.0}}}) {
    const Trajectory tr = time_parametrise(pose(1.0, 2.0, 0.0, 0.5, 0.1), path, -M_PI / 2, 0.5, 0.1, kRobot);
    expect_well_formed(tr);
    ASSERT_EQ(tr.points.size(), 2u);
    EXPECT_NEAR(tr.duration(), 3.0, kEps);
    EXPECT_EQ(tr.distance(), 0.0);
    EXPECT_EQ(tr.head_rotation(), 0.0);
  }
  // Nothing to do at all: the single start waypoint.
  const Trajectory none = time_parametrise(pose(1.0, 2.0, 0.3), {}, 0.3 + 2 * M_PI, 0.0, 0.0, kRobot);
  ASSERT_EQ(none.points.size(), 1u);
  EXPECT_EQ(none.duration(), 0.0);
  EXPECT_NEAR(none.at(5.0).body.yaw, 0.3, kEps);
}

TEST(TimeParametrise, TurnsTheShortWayAcrossPi) {
  // 170 deg -> -170 deg: 20 deg through +-180, not 340 deg the long way round.
  const Trajectory tr = time_parametrise(pose(0, 0, 170 * kDeg), {}, -170 * kDeg, 0.0, 0.0, kRobot);
  expect_well_formed(tr);
  EXPECT_NEAR(tr.turning(), 20 * kDeg, kEps);
  EXPECT_NEAR(tr.duration(), 20.0 / 30.0, kEps);
  EXPECT_NEAR(std::abs(tr.at(tr.duration() / 2).body.yaw), M_PI, 1e-9);
  EXPECT_NEAR(tr.at(tr.duration() / 4).body.yaw, 175 * kDeg, 1e-9);
  EXPECT_NEAR(tr.at(3 * tr.duration() / 4).body.yaw, -175 * kDeg, 1e-9);

  // Walking: facing 179 deg, a segment heading -179 deg is a 2 deg turn; a start yaw given
  // unwrapped (179 + 360 deg) is stored wrapped.
  const double h = -179 * kDeg;
  const Trajectory walk = time_parametrise(pose(0, 0, 179 * kDeg + 2 * M_PI),
                                           {{0.0, 0.0}, {std::cos(h), std::sin(h)}}, h, 0.0, 0.0, kRobot);
  expect_well_formed(walk);
  EXPECT_NEAR(walk.points.front().pose.body.yaw, 179 * kDeg, kEps);
  EXPECT_NEAR(walk.turning(), 2 * kDeg, 1e-9);
  EXPECT_NEAR(walk.duration(), 2.0 / 30.0 + 4.0, 1e-9);
}

TEST(TimeParametrise, RejectsNonFiniteInput) {
  const std::vector<Eigen::Vector2d> ok_path{{0.0, 0.0}, {1.0, 0.0}};
  EXPECT_NO_THROW(time_parametrise(pose(0, 0, 0), ok_path, 0.0, 0.0, 0.0, kRobot));
  EXPECT_THROW(time_parametrise(pose(kNaN, 0, 0), ok_path, 0.0, 0.0, 0.0, kRobot), std::invalid_argument);
  EXPECT_THROW(time_parametrise(pose(0, 0, kInf), ok_path, 0.0, 0.0, 0.0, kRobot), std::invalid_argument);
  EXPECT_THROW(time_parametrise(pose(0, 0, 0, kNaN), ok_path, 0.0, 0.0, 0.0, kRobot), std::invalid_argument);
  EXPECT_THROW(time_parametrise(pose(0, 0, 0), {{0.0, 0.0}, {kNaN, 1.0}}, 0.0, 0.0, 0.0, kRobot),
               std::invalid_argument);
  EXPECT_THROW(time_parametrise(pose(0, 0, 0), ok_path, kInf, 0.0, 0.0, kRobot), std::invalid_argument);
  EXPECT_THROW(time_parametrise(pose(0, 0, 0), ok_path, 0.0, kNaN, 0.0, kRobot), std::invalid_argument);
  EXPECT_THROW(time_parametrise(pose(0, 0, 0), ok_path, 0.0, 0.0, -kInf, kRobot), std::invalid_argument);
  core::RobotDescription still = kRobot;
  still.walking_speed = 0.0;
  EXPECT_THROW(time_parametrise(pose(0, 0, 0), ok_path, 0.0, 0.0, 0.0, still), std::invalid_argument);
}

TEST(TimeParametrise, DurationIdentityOnRandomPaths) {
  // duration = distance / walking_speed + turning / turning_speed + max(|dpan|, |dtilt|) / head_speed
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> step(-1, 1), len(0, 6);
  std::uniform_real_distribution<double> ang(-M_PI, M_PI), head(-M_PI / 2, M_PI / 2);
  for (int c = 0; c < 200; ++c) {
    std::vector<Eigen::Vector2d> path{{0.05, 0.05}};
    for (int s = 0; s < 5; ++s) {
      const int dx = step(rng), dy = step(rng);
      if (dx == 0 && dy == 0) continue;
      append_steps(path, dx, dy, len(rng));
    }
    const RobotPose start = pose(0.05, 0.05, ang(rng), head(rng), head(rng));
    const double pan = head(rng), tilt = head(rng);
    const Trajectory tr = time_parametrise(start, path, ang(rng), pan, tilt, kRobot);
    expect_well_formed(tr);
    const double head_t = std::max(std::abs(pan - start.head_pan), std::abs(tilt - start.head_tilt)) / kRobot.head_speed;
    EXPECT_NEAR(tr.duration(), tr.distance() / kRobot.walking_speed + tr.turning() / kRobot.turning_speed + head_t,
                1e-9);
    EXPECT_NEAR(tr.points.back().pose.body.x, path.back().x(), kEps);
    EXPECT_NEAR(tr.points.back().pose.body.y, path.back().y(), kEps);
    // The walked distance is the path's length (cell steps, collinear ones merged).
    double len_path = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) len_path += (path[i] - path[i - 1]).norm();
    EXPECT_NEAR(tr.distance(), len_path, 1e-9);
  }
}

// --- view_goal -------------------------------------------------------------------------------

TEST(ViewGoal, WithinLimitsTheBodyDoesNotTurn) {
  const ViewGoal g = view_goal({1.0, 2.0, 45 * kDeg, -20 * kDeg}, 0.0, kRobot);
  ASSERT_TRUE(g.ok) << g.reason;
  EXPECT_TRUE(g.reason.empty());
  EXPECT_TRUE(g.counter.empty());
  EXPECT_NEAR(g.head_pan, 45 * kDeg, kEps);
  EXPECT_NEAR(g.body_yaw, 0.0, kEps);
  EXPECT_NEAR(g.head_tilt, -20 * kDeg, kEps);
}

TEST(ViewGoal, PanBeyondTheHeadsLimitTurnsTheBody) {
  // 120 deg off the heading: head pan 90 (its limit), the body turns the remaining 30.
  ViewGoal g = view_goal({0.0, 0.0, 120 * kDeg, 0.0}, 0.0, kRobot);
  ASSERT_TRUE(g.ok);
  EXPECT_NEAR(g.head_pan, 90 * kDeg, kEps);
  EXPECT_NEAR(g.body_yaw, 30 * kDeg, kEps);
  g = view_goal({0.0, 0.0, -120 * kDeg, 0.0}, 0.0, kRobot);
  ASSERT_TRUE(g.ok);
  EXPECT_NEAR(g.head_pan, -90 * kDeg, kEps);
  EXPECT_NEAR(g.body_yaw, -30 * kDeg, kEps);
  // Across +-pi: heading 170, goal pan -170 is 20 deg to the left.
  g = view_goal({0.0, 0.0, -170 * kDeg, 0.0}, 170 * kDeg, kRobot);
  ASSERT_TRUE(g.ok);
  EXPECT_NEAR(g.head_pan, 20 * kDeg, kEps);
  EXPECT_NEAR(g.body_yaw, 170 * kDeg, kEps);
  // Straight behind: the head turns fully left, the body the other 90 deg.
  g = view_goal({0.0, 0.0, M_PI, 0.0}, 0.0, kRobot);
  ASSERT_TRUE(g.ok);
  EXPECT_NEAR(g.head_pan, 90 * kDeg, kEps);
  EXPECT_NEAR(g.body_yaw, 90 * kDeg, kEps);
  // body_yaw + head_pan is the goal's pan (mod 2 pi) always.
  for (double pan = -3.0; pan <= 3.0; pan += 0.25) {
    for (double heading = -3.0; heading <= 3.0; heading += 0.5) {
      g = view_goal({0.0, 0.0, pan, 0.0}, heading, kRobot);
      ASSERT_TRUE(g.ok);
      EXPECT_NEAR(core::wrap_angle(g.body_yaw + g.head_pan - pan), 0.0, 1e-9);
      EXPECT_TRUE(kRobot.head_within_limits(g.head_pan, g.head_tilt));
    }
  }
}

TEST(ViewGoal, RefusesTiltOutsideTheHeadLimits) {
  core::RobotDescription r = kRobot;
  r.tilt_min = -60 * kDeg;
  r.tilt_max = 30 * kDeg;
  const ViewGoal g = view_goal({0.0, 0.0, 0.0, 45 * kDeg}, 0.0, r);
  EXPECT_FALSE(g.ok);
  EXPECT_EQ(g.counter, "rejected.head_limits");
  EXPECT_NE(g.reason.find("45.0"), std::string::npos) << g.reason;
  EXPECT_NE(g.reason.find("-60.0"), std::string::npos) << g.reason;
  EXPECT_NE(g.reason.find("30.0"), std::string::npos) << g.reason;
  EXPECT_FALSE(view_goal({0.0, 0.0, 0.0, -61 * kDeg}, 0.0, r).ok);
  // At the limit: accepted.
  const ViewGoal at_limit = view_goal({0.0, 0.0, 0.0, 30 * kDeg}, 0.0, r);
  EXPECT_TRUE(at_limit.ok);
  EXPECT_NEAR(at_limit.head_tilt, 30 * kDeg, kEps);
}

TEST(ViewGoal, RefusesNonFinite) {
  const core::SensorConfiguration bad[] = {
      {kNaN, 0.0, 0.0, 0.0}, {0.0, kInf, 0.0, 0.0}, {0.0, 0.0, kNaN, 0.0}, {0.0, 0.0, 0.0, kInf}};
  for (const auto& c : bad) {
    const ViewGoal g = view_goal(c, 0.0, kRobot);
    EXPECT_FALSE(g.ok);
    EXPECT_EQ(g.counter, "rejected.nonfinite");
    EXPECT_FALSE(g.reason.empty());
  }
  const ViewGoal g = view_goal({0.0, 0.0, 0.0, 0.0}, kNaN, kRobot);
  EXPECT_FALSE(g.ok);
  EXPECT_EQ(g.counter, "rejected.nonfinite");
  EXPECT_NE(g.reason.find("arrival heading"), std::string::npos) << g.reason;
}

// --- Trajectory: at(), samples() -------------------------------------------------------------

TEST(Trajectory, AtInterpolatesAndClamps) {
  std::vector<Eigen::Vector2d> path{{0.0, 0.0}};
  append_steps(path, 0, 1, 10);  // face north (3 s), walk 1 m (4 s)
  const Trajectory tr = time_parametrise(pose(0, 0, 0, 0.2, 0.1), path, M_PI / 2, -0.4, 0.3, kRobot);
  ASSERT_EQ(tr.points.size(), 4u);  // start, turn, walk, head (0.6 rad at pi/3 rad/s)
  EXPECT_NEAR(tr.duration(), 7.0 + 0.6 / (M_PI / 3), kEps);

  const RobotPose mid_turn = tr.at(1.5);
  EXPECT_NEAR(mid_turn.body.yaw, M_PI / 4, kEps);
  EXPECT_NEAR(mid_turn.body.x, 0.0, kEps);
  const RobotPose mid_walk = tr.at(5.0);
  EXPECT_NEAR(mid_walk.body.y, 0.5, kEps);
  EXPECT_NEAR(mid_walk.body.yaw, M_PI / 2, kEps);
  EXPECT_NEAR(mid_walk.head_pan, 0.2, kEps);  // the head keeps its angles while walking
  EXPECT_NEAR(mid_walk.head_tilt, 0.1, kEps);
  const RobotPose mid_head = tr.at(7.0 + 0.3 / (M_PI / 3));
  EXPECT_NEAR(mid_head.head_pan, -0.1, kEps);
  EXPECT_NEAR(mid_head.head_tilt, 0.2, kEps);
  EXPECT_NEAR(mid_head.body.y, 1.0, kEps);

  // At a waypoint: its pose. Clamped outside [0, duration]; NaN is 0.
  EXPECT_NEAR(tr.at(3.0).body.yaw, M_PI / 2, kEps);
  EXPECT_NEAR(tr.at(-1.0).body.yaw, 0.0, kEps);
  EXPECT_NEAR(tr.at(kNaN).body.yaw, 0.0, kEps);
  EXPECT_NEAR(tr.at(-1.0).head_pan, 0.2, kEps);
  EXPECT_NEAR(tr.at(1e9).body.y, 1.0, kEps);
  EXPECT_NEAR(tr.at(1e9).head_pan, -0.4, kEps);
  EXPECT_NEAR(tr.at(kInf).head_tilt, 0.3, kEps);

  const Trajectory empty;
  EXPECT_EQ(empty.duration(), 0.0);
  EXPECT_EQ(empty.distance(), 0.0);
  EXPECT_EQ(empty.at(1.0).body.x, 0.0);
  EXPECT_TRUE(empty.samples(0.1, 0.1).empty());
}

TEST(Trajectory, SamplesAreCloseEnough) {
  std::vector<Eigen::Vector2d> path{{0.05, 0.05}};
  append_steps(path, 1, 0, 10);
  append_steps(path, 1, 1, 3);
  append_steps(path, 0, -1, 7);
  const Trajectory tr = time_parametrise(pose(0.05, 0.05, 2.5), path, -2.5, 0.0, 0.0, kRobot);
  const double max_step = 0.07, max_angle = 0.1;
  const std::vector<RobotPose> s = tr.samples(max_step, max_angle);
  ASSERT_GE(s.size(), tr.points.size());
  // Every waypoint is among the samples, in order.
  std::size_t next = 0;
  for (const RobotPose& p : s) {
    if (next == tr.points.size()) break;
    const RobotPose& w = tr.points[next].pose;
    if (p.body.x == w.body.x && p.body.y == w.body.y && p.body.yaw == w.body.yaw) ++next;
  }
  EXPECT_EQ(next, tr.points.size());
  double walked = 0.0, turned = 0.0;
  for (std::size_t i = 1; i < s.size(); ++i) {
    const double d = std::hypot(s[i].body.x - s[i - 1].body.x, s[i].body.y - s[i - 1].body.y);
    const double a = std::abs(core::wrap_angle(s[i].body.yaw - s[i - 1].body.yaw));
    EXPECT_LE(d, max_step + 1e-12);
    EXPECT_LE(a, max_angle + 1e-12);
    walked += d;
    turned += a;
  }
  EXPECT_NEAR(walked, tr.distance(), 1e-9);
  EXPECT_NEAR(turned, tr.turning(), 1e-9);
  // The fewest: a 1 m segment at 0.07 m is ceil(14.3) = 15 steps.
  const Trajectory straight = time_parametrise(pose(0, 0, 0), {{0.0, 0.0}, {1.0, 0.0}}, 0.0, 0.0, 0.0, kRobot);
  EXPECT_EQ(straight.samples(max_step, max_angle).size(), 16u);
  EXPECT_EQ(straight.samples(kInf, kInf).size(), 2u);
  EXPECT_THROW(straight.samples(0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(straight.samples(0.1, -1.0), std::invalid_argument);
  EXPECT_THROW(straight.samples(kNaN, 0.1), std::invalid_argument);
  EXPECT_THROW(straight.samples(1e-9, 0.1), std::invalid_argument);  // 1e9 poses
}

}  // namespace
}  // namespace vsearch::robot
