// Sensor configuration to camera pose (conventions in geometry.hpp).
#include "vsearch/core/geometry.hpp"

#include <cmath>

namespace vsearch::core {

Eigen::Vector3d line_of_sight(double pan, double tilt) {
  return {std::cos(tilt) * std::cos(pan), std::cos(tilt) * std::sin(pan), std::sin(tilt)};
}

Eigen::Isometry3d sensor_pose(const SensorConfiguration& c, double z_head) {
  const Eigen::Vector3d forward = line_of_sight(c.pan, c.tilt);
  // Right is horizontal (zero roll); down completes a right-handed optical frame.
  const Eigen::Vector3d right(std::sin(c.pan), -std::cos(c.pan), 0.0);
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = forward;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = Eigen::Vector3d(c.x, c.y, z_head);
  return t;
}

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

}  // namespace vsearch::core
