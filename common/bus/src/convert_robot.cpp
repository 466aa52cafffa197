// Robot motion <-> messages (see convert_robot.hpp).
#include "vsearch/bus/convert_robot.hpp"

#include <cmath>
#include <stdexcept>

namespace vsearch::bus {

msg::Pose2D to_msg(const robot::BodyPose& p) {
  msg::Pose2D m;
  m.x(p.x);
  m.y(p.y);
  m.yaw(p.yaw);
  return m;
}

std::vector<msg::TrajectoryPoint> to_msg(const robot::Trajectory& t) {
  std::vector<msg::TrajectoryPoint> out;
  out.reserve(t.points.size());
  for (const auto& w : t.points) {
    msg::TrajectoryPoint p;
    p.t(w.t);
    p.body(to_msg(w.pose.body));
    p.head_pan(w.pose.head_pan);
    p.head_tilt(w.pose.head_tilt);
    out.push_back(p);
  }
  return out;
}

robot::Trajectory from_msg(const std::vector<msg::TrajectoryPoint>& points) {
  robot::Trajectory t;
  double last = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    for (double v : {p.t(), p.body().x(), p.body().y(), p.body().yaw(), p.head_pan(), p.head_tilt()})
      if (!std::isfinite(v)) throw std::invalid_argument("trajectory point " + std::to_string(i) + " is not finite");
    if (p.t() < last || (i == 0 && p.t() != 0))
      throw std::invalid_argument("trajectory point " + std::to_string(i) + ": time " + std::to_string(p.t()) +
                                  " s runs back (or the first is not at 0)");
    last = p.t();
    t.points.push_back({p.t(), {{p.body().x(), p.body().y(), p.body().yaw()}, p.head_pan(), p.head_tilt()}});
  }
  return t;
}

robot::RobotPose pose_of(const msg::RobotState& s) {
  return {{s.body().x(), s.body().y(), s.body().yaw()}, s.head_pan(), s.head_tilt()};
}

bool check_state(const msg::RobotState& s, std::string& why) {
  const auto& b = s.body();
  const std::pair<const char*, double> finite[] = {{"body.x", b.x()},         {"body.y", b.y()},
                                                   {"body.yaw", b.yaw()},     {"head_pan", s.head_pan()},
                                                   {"head_tilt", s.head_tilt()}};
  for (const auto& [name, v] : finite)
    if (!std::isfinite(v)) {
      why = std::string(name) + " = " + std::to_string(v) + " is not finite";
      return false;
    }
  if (!(std::abs(s.head_height()) <= 1e4)) {  // a world z: the floor is anywhere (below z = 0 too)
    why = "head_height = " + std::to_string(s.head_height()) + " m is not in [-10000, 10000]";
    return false;
  }
  const std::pair<const char*, double> non_negative[] = {{"distance_walked", s.distance_walked()},
                                                         {"head_rotation", s.head_rotation()},
                                                         {"sim_time", s.sim_time()},
                                                         {"motion_time", s.motion_time()}};
  for (const auto& [name, v] : non_negative)
    if (!(std::isfinite(v) && v >= 0)) {
      why = std::string(name) + " = " + std::to_string(v) + " is not finite and >= 0";
      return false;
    }
  return true;
}

}  // namespace vsearch::bus
