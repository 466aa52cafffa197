// The HRP-2 gateway's driver side: what the gateway needs from whatever moves the robot. The
// simulator (sim_plant over DDS, sim_driver.hpp) is one implementation; a real robot's
// controller is another, written against this interface:
//
// - state(): the robot's latest pose (body on the floor plane, head joint angles relative to the
//   body), its odometry (distance walked, head rotation) and clock. The gateway plans every motion
//   from it, so it must be the pose the robot is at, not where it was told to go.
// - execute(trajectory, capture, timeout): follow a time-parametrised trajectory (waypoints
//   (t, body x, y, yaw, head pan, tilt), linear between them; the body turns on the spot or walks
//   straight, never faster than the robot description's speeds, then the head moves), and on
//   arrival, when capture is kView, take a view (publish the stereo head's depth cloud and images
//   on sensor/cloud and sensor/image, tagged with a new view id); kGlance: the depth cloud only. Blocks until the robot stands
//   still again or the timeout passes. A controller that cannot follow the trajectory (a
//   contact, a fall risk, an obstacle its own sensors see) stops, and says so: reached = false,
//   collision when the body touched something, reason in words, and where it stopped.
// Implementations are called from one thread (the gateway's).
#pragma once

#include "vsearch/robot/motion.hpp"

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace vsearch::hrp2_gateway {

// What to take on arrival: nothing, a view (depth cloud and images), or a glance (the depth
// cloud alone, for the map).
enum class Capture { kNone, kView, kGlance };

struct DriverState {
  robot::RobotPose pose;
  double distance_walked = 0;  // metres since start (odometry)
  double head_rotation = 0;    // radians since start
  double clock = 0;            // seconds of the robot's clock
  std::uint32_t collisions = 0;
};

struct DriverResult {
  bool answered = false;  // false: no answer within the timeout (the robot's state is unknown)
  bool reached = false;
  bool collision = false;
  std::optional<Eigen::Vector2d> contact;  // with collision, where it touched (if the driver knows)
  std::string reason;
  std::uint64_t view_id = 0;  // the view taken on arrival, 0 if none
  robot::BodyPose stopped_at;
  double duration = 0;  // seconds the motion took
  double distance = 0;  // metres walked
};

class RobotDriver {
 public:
  virtual ~RobotDriver() = default;
  virtual bool wait_ready(std::chrono::milliseconds timeout) = 0;
  virtual std::optional<DriverState> state() const = 0;
  virtual DriverResult execute(const robot::Trajectory& trajectory, Capture capture, std::chrono::milliseconds timeout) = 0;
};

}  // namespace vsearch::hrp2_gateway
