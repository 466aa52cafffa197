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

}  // namespace vsearch::bus
