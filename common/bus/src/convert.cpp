// Message <-> library type adapters (see convert.hpp).
#include "vsearch/bus/convert.hpp"

#include <chrono>
#include <cmath>

namespace vsearch::bus {

msg::Pose3D to_msg(const Eigen::Isometry3d& t) {
  msg::Pose3D p;
  const Eigen::Quaterniond q(t.linear());
  p.x(t.translation().x());
  p.y(t.translation().y());
  p.z(t.translation().z());
  p.qw(q.w());
  p.qx(q.x());
  p.qy(q.y());
  p.qz(q.z());
  return p;
}

msg::SensorConfiguration to_msg(const core::SensorConfiguration& c) {
  msg::SensorConfiguration m;
  m.x(c.x);
  m.y(c.y);
  m.pan(c.pan);
  m.tilt(c.tilt);
  return m;
}

Eigen::Isometry3d from_msg(const msg::Pose3D& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.qw(), p.qx(), p.qy(), p.qz()).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.x(), p.y(), p.z());
  return t;
}

bool valid_pose(const msg::Pose3D& p) {
  const double v[] = {p.x(), p.y(), p.z(), p.qw(), p.qx(), p.qy(), p.qz()};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  const double n = std::sqrt(p.qw() * p.qw() + p.qx() * p.qx() + p.qy() * p.qy() + p.qz() * p.qz());
  return std::abs(n - 1.0) < 1e-3;
}

msg::Time now_stamp() {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch()).count();
  msg::Time t;
  t.sec(static_cast<int32_t>(ns / 1000000000));
  t.nanosec(static_cast<uint32_t>(ns % 1000000000));
  return t;
}

}  // namespace vsearch::bus
