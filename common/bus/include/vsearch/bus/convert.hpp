// Adapters between the generated IDL types and the libraries' plain types (Eigen, world
// model), so that algorithms never see generated code.
#pragma once

#include "vsearch/core/geometry.hpp"

#include <vsearch/msg/common.h>
#include <vsearch/msg/world_map.h>

#include <Eigen/Geometry>

namespace vsearch::bus {

msg::Pose3D to_msg(const Eigen::Isometry3d& t);
msg::SensorConfiguration to_msg(const core::SensorConfiguration& c);
Eigen::Isometry3d from_msg(const msg::Pose3D& p);
// True when every field is finite and the quaternion has unit norm (to 1e-3).
bool valid_pose(const msg::Pose3D& p);
// Wall-clock time as a message stamp.
msg::Time now_stamp();

}  // namespace vsearch::bus
