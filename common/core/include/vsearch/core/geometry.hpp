// Geometry shared by every library: the sensor configuration c = (x, y, pan, tilt) of the
// paper (§II-C) and the camera pose it gives on the visual plane.
//
// Conventions: world frame x, y on the floor, z up. The camera's optical frame has z forward
// (line of sight), x right, y down. pan is the azimuth of the line of sight in the world frame
// (body yaw + head pan); tilt its elevation (+ up). Roll is always zero (paper §II-C).
#pragma once

#include <Eigen/Geometry>

namespace vsearch::core {

struct SensorConfiguration {
  double x = 0.0;
  double y = 0.0;
  double pan = 0.0;   // radians, azimuth of the line of sight in the world frame
  double tilt = 0.0;  // radians, elevation, + up
};

// World-from-optical transform of a camera at (x, y, z_head) looking along (pan, tilt).
Eigen::Isometry3d sensor_pose(const SensorConfiguration& c, double z_head);

// The line of sight (unit vector, world frame) of pan, tilt.
Eigen::Vector3d line_of_sight(double pan, double tilt);

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace vsearch::core
