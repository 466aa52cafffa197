// The robot's motion: view goals within the head's limits and the time-parametrised
// turn-walk-turn-head motion along an A* path (contracts in vsearch/robot/motion.hpp).
#include "vsearch/robot/motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace vsearch::robot {
namespace {

using core::wrap_angle;

constexpr double kDeg = M_PI / 180.0;
constexpr double kMergeDistance = 1e-6;   // metres: consecutive path points closer are one
constexpr double kStartTolerance = 1e-3;  // metres: path[0] this near the start is the start
constexpr double kCollinearSin = 1e-9;    // |sin| of a bend below this: no bend
constexpr double kAngleEps = 1e-9;        // radians: a turn or head motion below this is none
constexpr double kLimitEps = 1e-9;        // radians: as RobotDescription::head_within_limits
constexpr double kMaxSamples = 1e7;

RobotPose lerp(const RobotPose& a, const RobotPose& b, double f) {
  RobotPose p;
  p.body.x = a.body.x + f * (b.body.x - a.body.x);
  p.body.y = a.body.y + f * (b.body.y - a.body.y);
  p.body.yaw = wrap_angle(a.body.yaw + f * wrap_angle(b.body.yaw - a.body.yaw));
  p.head_pan = a.head_pan + f * (b.head_pan - a.head_pan);
  p.head_tilt = a.head_tilt + f * (b.head_tilt - a.head_tilt);
  return p;
}

double translation(const RobotPose& a, const RobotPose& b) {
  return std::hypot(b.body.x - a.body.x, b.body.y - a.body.y);
}

double body_turn(const RobotPose& a, const RobotPose& b) { return std::abs(wrap_angle(b.body.yaw - a.body.yaw)); }

std::string format_value(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string format_deg(double rad) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", rad / kDeg);
  return buf;
}

void require_finite(double v, const char* what) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("time_parametrise: ") + what + " is not finite (" + format_value(v) +
                                ")");
  }
}

void require_speed(double v, const char* what) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw std::invalid_argument(std::string("time_parametrise: robot ") + what + " must be finite and > 0 (" +
                                format_value(v) + ")");
  }
}

// The walk's vertices (see time_parametrise): start, then the path merged and with its collinear
// interior vertices dropped.
std::vector<Eigen::Vector2d> walk_vertices(const Eigen::Vector2d& start, const std::vector<Eigen::Vector2d>& path) {
  std::vector<Eigen::Vector2d> v{start};
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Eigen::Vector2d& p = path[i];
    if (i == 0 && (p - start).norm() <= kStartTolerance) continue;
    if ((p - v.back()).norm() < kMergeDistance) continue;
    // Drop the previous vertex while it is an interior one on a straight run to p.
    while (v.size() >= 2) {
      const Eigen::Vector2d a = v[v.size() - 1] - v[v.size() - 2];
      const Eigen::Vector2d b = p - v[v.size() - 1];
      const double cross = a.x() * b.y() - a.y() * b.x();
      const double dot = a.dot(b);
      if (dot > 0.0 && std::abs(cross) < kCollinearSin * a.norm() * b.norm()) {
        v.pop_back();
      } else {
        break;
      }
    }
    v.push_back(p);
  }
  return v;
}

}  // namespace

// --- Trajectory -------------------------------------------------------------------------------

double Trajectory::duration() const { return points.empty() ? 0.0 : points.back().t; }

double Trajectory::distance() const {
  double d = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) d += translation(points[i - 1].pose, points[i].pose);
  return d;
}

double Trajectory::turning() const {
  double d = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) d += body_turn(points[i - 1].pose, points[i].pose);
  return d;
}

double Trajectory::head_rotation() const {
  double d = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) {
    const RobotPose& a = points[i - 1].pose;
    const RobotPose& b = points[i].pose;
    d += std::abs(b.head_pan - a.head_pan) + std::abs(b.head_tilt - a.head_tilt);
  }
  return d;
}

RobotPose Trajectory::at(double t) const {
  if (points.empty()) return RobotPose{};
  if (std::isnan(t)) t = 0.0;
  t = std::clamp(t, 0.0, std::max(0.0, duration()));
  // The first waypoint strictly after t: the motion is between it and the one before.
  const auto it =
      std::upper_bound(points.begin(), points.end(), t, [](double tq, const Waypoint& w) { return tq < w.t; });
  if (it == points.end()) return points.back().pose;
  if (it == points.begin()) return points.front().pose;
  const Waypoint& a = *(it - 1);
  const Waypoint& b = *it;
  const double f = (t - a.t) / (b.t - a.t);  // b.t > t >= a.t
  return lerp(a.pose, b.pose, f);
}

std::vector<RobotPose> Trajectory::samples(double max_step, double max_angle) const {
  if (!(max_step > 0.0) || !(max_angle > 0.0)) {
    throw std::invalid_argument("Trajectory::samples: max_step and max_angle must be > 0 (got " +
                                format_value(max_step) + ", " + format_value(max_angle) + ")");
  }
  std::vector<RobotPose> out;
  if (points.empty()) return out;
  // Sub-steps per segment, counted first so that a tiny step cannot exhaust memory.
  std::vector<double> steps(points.size(), 1.0);
  double total = 1.0;
  for (std::size_t i = 1; i < points.size(); ++i) {
    const RobotPose& a = points[i - 1].pose;
    const RobotPose& b = points[i].pose;
    const double n = std::max({1.0, std::ceil(translation(a, b) / max_step), std::ceil(body_turn(a, b) / max_angle)});
    steps[i] = n;
    total += n;
    if (!(total <= kMaxSamples)) {
      throw std::invalid_argument("Trajectory::samples: more than 1e7 poses (max_step " + format_value(max_step) +
                                  ", max_angle " + format_value(max_angle) + ")");
    }
  }
  out.reserve(static_cast<std::size_t>(total));
  out.push_back(points.front().pose);
  for (std::size_t i = 1; i < points.size(); ++i) {
    const auto n = static_cast<long>(steps[i]);
    for (long k = 1; k < n; ++k) {
      out.push_back(lerp(points[i - 1].pose, points[i].pose, static_cast<double>(k) / static_cast<double>(n)));
    }
    out.push_back(points[i].pose);
  }
  return out;
}

// --- view_goal --------------------------------------------------------------------------------

ViewGoal view_goal(const core::SensorConfiguration& goal, double arrival_heading,
                   const core::RobotDescription& robot) {
  ViewGoal g;
  const std::pair<const char*, double> fields[] = {
      {"goal x", goal.x}, {"goal y", goal.y}, {"goal pan", goal.pan}, {"goal tilt", goal.tilt},
      {"arrival heading", arrival_heading}};
  for (const auto& [name, v] : fields) {
    if (!std::isfinite(v)) {
      g.counter = "rejected.nonfinite";
      g.reason = std::string(name) + " is not finite (" + format_value(v) + ")";
      return g;
    }
  }
  if (goal.tilt < robot.tilt_min - kLimitEps || goal.tilt > robot.tilt_max + kLimitEps) {
    g.counter = "rejected.head_limits";
    g.reason = "goal tilt " + format_deg(goal.tilt) + " deg is outside the head's tilt limits [" +
               format_deg(robot.tilt_min) + ", " + format_deg(robot.tilt_max) + "] deg";
    return g;
  }
  g.ok = true;
  g.head_tilt = std::clamp(goal.tilt, robot.tilt_min, robot.tilt_max);
  g.head_pan = std::clamp(wrap_angle(goal.pan - arrival_heading), robot.pan_min, robot.pan_max);
  g.body_yaw = wrap_angle(goal.pan - g.head_pan);
  return g;
}

// --- time_parametrise -------------------------------------------------------------------------

Trajectory time_parametrise(const RobotPose& start, const std::vector<Eigen::Vector2d>& path, double final_yaw,
                            double head_pan, double head_tilt, const core::RobotDescription& robot, Gait gait) {
  require_finite(start.body.x, "start.body.x");
  require_finite(start.body.y, "start.body.y");
  require_finite(start.body.yaw, "start.body.yaw");
  require_finite(start.head_pan, "start.head_pan");
  require_finite(start.head_tilt, "start.head_tilt");
  for (const Eigen::Vector2d& p : path) {
    if (!p.allFinite()) {
      throw std::invalid_argument("time_parametrise: a path point is not finite (" + format_value(p.x()) + ", " +
                                  format_value(p.y()) + ")");
    }
  }
  require_finite(final_yaw, "final_yaw");
  require_finite(head_pan, "head_pan");
  require_finite(head_tilt, "head_tilt");
  require_speed(robot.walking_speed, "walking_speed");
  require_speed(robot.turning_speed, "turning_speed");
  require_speed(robot.head_speed, "head_speed");

  Trajectory traj;
  Waypoint cur{0.0, start};
  cur.pose.body.yaw = wrap_angle(start.body.yaw);
  traj.points.push_back(cur);

  // Turn on the spot to `yaw` (wrapped), the short way; nothing if below kAngleEps.
  auto turn_to = [&](double yaw) {
    const double target = wrap_angle(yaw);
    const double dyaw = std::abs(wrap_angle(target - cur.pose.body.yaw));
    if (dyaw < kAngleEps) return;
    cur.t += dyaw / robot.turning_speed;
    cur.pose.body.yaw = target;
    traj.points.push_back(cur);
  };

  const std::vector<Eigen::Vector2d> v = walk_vertices(Eigen::Vector2d(start.body.x, start.body.y), path);
  for (std::size_t i = 1; i < v.size(); ++i) {
    const Eigen::Vector2d d = v[i] - v[i - 1];
    double speed = robot.walking_speed;
    if (gait == Gait::kHoldYaw) {  // sideways or backwards: at most half the speed
      const double off = std::abs(wrap_angle(std::atan2(d.y(), d.x()) - cur.pose.body.yaw));
      speed *= std::max(0.5, std::cos(off));
    } else {
      turn_to(std::atan2(d.y(), d.x()));
    }
    cur.t += d.norm() / speed;  // > 0: the vertices are at least 1e-6 m apart
    cur.pose.body.x = v[i].x();
    cur.pose.body.y = v[i].y();
    traj.points.push_back(cur);
  }
  turn_to(final_yaw);

  const double dhead = std::max(std::abs(head_pan - cur.pose.head_pan), std::abs(head_tilt - cur.pose.head_tilt));
  if (dhead >= kAngleEps) {
    cur.t += dhead / robot.head_speed;
    cur.pose.head_pan = head_pan;
    cur.pose.head_tilt = head_tilt;
    traj.points.push_back(cur);
  }
  return traj;
}

}  // namespace vsearch::robot
