// The robot's motion as the HRP-2 gateway plans it (paper §II-C, §III-F): for a chosen sensor
// configuration c = (x, y, pan, tilt), the body's final yaw and the head's angles within the
// head's limits (view_goal), and the time-parametrised motion that reaches it from the robot's
// pose along an A* path (time_parametrise): turn on the spot, walk each straight segment, turn to
// the final yaw, then move the head. The Trajectory gives the walked distance, the body's
// turning, the head's rotation and the duration, the pose at any time, and poses close enough
// together for collision checking. Plain data, no DDS.
//
// Conventions: the body pose (x, y, yaw) is in the world frame (metres, radians; yaw = the
// body's heading, counter-clockwise from +x). The head angles are relative to the body (joint
// angles, radians): the line of sight's world azimuth is yaw + head_pan (SensorConfiguration.pan),
// its elevation head_tilt. Body yaws in a Trajectory are kept wrapped to (-pi, pi] and the body
// always turns the short way (a turn of exactly pi is +pi, counter-clockwise); head angles are
// joint angles, never wrapped, and move linearly between their values.
#pragma once

#include "vsearch/core/geometry.hpp"
#include "vsearch/core/robot_description.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace vsearch::robot {

struct BodyPose {
  double x = 0, y = 0, yaw = 0;  // metres, metres, radians (world frame)
};

struct RobotPose {
  BodyPose body;
  double head_pan = 0, head_tilt = 0;  // radians, relative to the body
};

// One sample of a time-parametrised motion: at time t (seconds from the motion's start) the robot
// is at pose.
struct Waypoint {
  double t = 0;
  RobotPose pose;
};

// A time-parametrised motion: the waypoints, t non-decreasing, the first the start pose at t = 0.
// Between two waypoints the motion is linear in time: x, y, head_pan, head_tilt linearly, the body
// yaw linearly along the short way (wrap_angle(b.yaw - a.yaw)).
struct Trajectory {
  std::vector<Waypoint> points;

  double duration() const;       // the last waypoint's t, seconds (0 if empty)
  double distance() const;       // metres walked: sum of |(dx, dy)| between waypoints
  double turning() const;        // radians the body turned: sum of |wrap_angle(dyaw)|
  double head_rotation() const;  // radians the head moved: sum of |dpan| + |dtilt|

  // The interpolated pose at time t, t clamped to [0, duration] (a NaN t is taken as 0).
  // Empty trajectory: a default RobotPose. At a waypoint's t: that waypoint's pose (of several
  // waypoints with the same t, the last).
  RobotPose at(double t) const;

  // Poses along the motion for collision checking: every waypoint, in order, and between two
  // consecutive ones the fewest evenly spaced interpolated poses (linear as at()) such that
  // consecutive poses are no more than max_step metres of translation and max_angle radians of
  // body turn apart. Empty trajectory: empty. Throws std::invalid_argument unless max_step > 0
  // and max_angle > 0 (+inf allowed: no limit), and when more than 10^7 poses would result.
  std::vector<RobotPose> samples(double max_step, double max_angle) const;
};

// The view goal for a sensor configuration: where the body must face and the head's angles,
// within the head's limits.
struct ViewGoal {
  bool ok = false;
  std::string reason;   // why not (human-readable, names the value), empty if ok
  std::string counter;  // "rejected.nonfinite" or "rejected.head_limits" when !ok, empty if ok
  double body_yaw = 0, head_pan = 0, head_tilt = 0;  // radians; 0 when !ok
};

// The view goal of `goal` for a robot that arrives at (goal.x, goal.y) facing arrival_heading
// (the last path segment's heading, or its current yaw when it does not walk):
// - goal.x/y/pan/tilt or arrival_heading non-finite -> !ok, counter "rejected.nonfinite" (the
//   reason names the field and its value);
// - goal.tilt outside [tilt_min, tilt_max] (tolerance 1e-9 rad, as
//   RobotDescription::head_within_limits) -> !ok, counter "rejected.head_limits" (the reason gives
//   the tilt and the limits in degrees);
// - else ok, head_tilt = goal.tilt clamped to the limits (moves it by at most the tolerance), and
//   the body turns as little as possible from arrival_heading:
//     head_pan = clamp(wrap_angle(goal.pan - arrival_heading), pan_min, pan_max),
//     body_yaw = wrap_angle(goal.pan - head_pan),
//   so body_yaw + head_pan = goal.pan (mod 2 pi) always.
ViewGoal view_goal(const core::SensorConfiguration& goal, double arrival_heading,
                   const core::RobotDescription& robot);

// The time-parametrised motion from `start` along `path` (cell centres from A*, metres) to the
// body yaw final_yaw, then the head angles (head_pan, head_tilt):
// - the walk's vertices: start.body's (x, y), then path[0] unless it is within 1 mm of start.body
//   (then the walk begins at start.body; an empty path or one holding only the start position is
//   no walk), then the rest of the path; a point closer than 1e-6 m to the previous kept one is
//   merged into it, and an interior vertex where the path goes on in the same direction
//   (collinear, |sin| of the bend < 1e-9) is dropped, so an A* chain of cell steps becomes its
//   straight segments (a reversal, going back the way it came, is kept: the robot turns round);
// - for each straight segment: turn on the spot to face it (turning_speed, the short way), then
//   walk it (walking_speed), the yaw constant while walking;
// - at the end turn on the spot to final_yaw, then move the head to (head_pan, head_tilt), pan
//   and tilt together in one linear phase lasting max(|dpan|, |dtilt|) / head_speed (so each
//   moves at most at head_speed);
// - the head keeps start's angles until that last phase; a phase of zero length (a turn or head
//   motion below 1e-9 rad) adds no waypoint, so no two waypoints have the same t; no motion at
//   all gives the single start waypoint.
// The result: points[0] = {0, start} (its yaw wrapped), then one waypoint at the end of each
// phase; duration = distance / walking_speed + turning / turning_speed + head phase.
// Head angles are taken as given (view_goal keeps them within the limits).
// Throws std::invalid_argument on non-finite input (a pose field, a path point, final_yaw, the
// head angles) or robot speeds that are not finite and > 0.
// The gait: turn to face each segment and walk it forwards (kTurnAndWalk, above), or keep the
// start's yaw and walk every segment as it lies, sideways or backwards too (kHoldYaw: HRP-2 steps
// in any direction; at walking_speed * max(0.5, cos(angle off the heading)), so half the speed
// sideways and backwards), then turn to final_yaw at the end: the body sweeps no turn on the way.
enum class Gait { kTurnAndWalk, kHoldYaw };
Trajectory time_parametrise(const RobotPose& start, const std::vector<Eigen::Vector2d>& path, double final_yaw,
                            double head_pan, double head_tilt, const core::RobotDescription& robot,
                            Gait gait = Gait::kTurnAndWalk);

}  // namespace vsearch::robot
