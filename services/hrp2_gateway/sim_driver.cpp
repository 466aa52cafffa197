// SimDriver: the driver interface over sim_plant's topics (see sim_driver.hpp).
#include "sim_driver.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_robot.hpp"

#include <unistd.h>

namespace vsearch::hrp2_gateway {

std::optional<DriverState> SimDriver::state() const {
  const auto s = client_.state();
  if (!s) return std::nullopt;
  DriverState d;
  d.pose = bus::pose_of(*s);
  d.distance_walked = s->distance_walked();
  d.head_rotation = s->head_rotation();
  d.clock = s->sim_time();
  d.collisions = s->collisions();
  return d;
}

DriverResult SimDriver::execute(const robot::Trajectory& trajectory, Capture capture, std::chrono::milliseconds timeout) {
  msg::RobotCommand c;
  c.header().stamp(bus::now_stamp());
  // Command ids unique across gateway restarts: the process id in the high bits.
  c.command_id((static_cast<std::uint64_t>(getpid()) << 32) | next_command_++);
  c.trajectory(bus::to_msg(trajectory));
  if (!trajectory.points.empty()) {
    c.head_pan(trajectory.points.back().pose.head_pan);
    c.head_tilt(trajectory.points.back().pose.head_tilt);
  }
  c.capture_on_arrival(capture != Capture::kNone);
  c.map_only(capture == Capture::kGlance);
  DriverResult out;
  const auto r = client_.execute(c, timeout);
  if (!r) return out;
  out.answered = true;
  out.reached = r->reached();
  out.collision = r->collision();
  if (out.collision) out.contact = Eigen::Vector2d(r->contact().x(), r->contact().y());
  out.reason = r->reason();
  out.view_id = r->view_id();
  out.stopped_at = {r->stopped_at().x(), r->stopped_at().y(), r->stopped_at().yaw()};
  out.duration = r->duration();
  out.distance = r->distance();
  return out;
}

}  // namespace vsearch::hrp2_gateway
