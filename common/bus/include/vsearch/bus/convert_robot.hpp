// Adapters between the robot's motion types (common/robot) and the robot topics' messages:
// a time-parametrised trajectory travels in RobotCommand.trajectory.
#pragma once

#include "vsearch/robot/motion.hpp"

#include <vsearch/msg/robot.h>

#include <string>
#include <vector>

namespace vsearch::bus {

std::vector<msg::TrajectoryPoint> to_msg(const robot::Trajectory& t);
// Throws std::invalid_argument naming the point when a value is not finite or time runs back.
robot::Trajectory from_msg(const std::vector<msg::TrajectoryPoint>& points);
msg::Pose2D to_msg(const robot::BodyPose& p);
robot::RobotPose pose_of(const msg::RobotState& s);
// False, with why naming the field, unless every value a reader uses is finite and physical:
// the body and head, a head height in (0, 10] m, and walked distance, head rotation and clocks
// finite and >= 0. The gateway, the planner and the visibility map refuse a state that fails.
bool check_state(const msg::RobotState& s, std::string& why);

}  // namespace vsearch::bus
