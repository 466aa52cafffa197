// RobotClient and the look-around commands (see robot_client.hpp).
#include "vsearch/bus/robot_client.hpp"

#include "vsearch/bus/convert_robot.hpp"
#include "vsearch/core/log.hpp"

#include <cmath>

namespace vsearch::bus {

RobotClient::RobotClient(Participant& p) {
  out_ = p.writer<msg::RobotCommandPubSubType>(kRobotCommand);
  result_in_ = p.reader<msg::CommandResultPubSubType>(kCommandResult, [this](const msg::CommandResult& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    results_[r.command_id()] = r;
    cv_.notify_all();
  });
  state_in_ = p.reader<msg::RobotStatePubSubType>(kRobotState, [this, &p](const msg::RobotState& s) {
    std::string why;
    if (!check_state(s, why)) {  // keep the last good state
      p.counters().add("rejected.bad_robot_state");
      core::log_warn("robot/state seq ", s.header().seq(), " rejected: ", why);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = s;
  });
}

bool RobotClient::wait_ready(std::chrono::milliseconds timeout) {
  return out_->wait_for_matched(1, timeout) && result_in_->wait_for_matched(1, timeout) &&
         detail::wait_for([&] { return state().has_value(); }, timeout);
}

std::optional<msg::RobotState> RobotClient::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

std::optional<msg::CommandResult> RobotClient::execute(const msg::RobotCommand& c, std::chrono::milliseconds timeout) {
  out_->write(c);
  std::unique_lock<std::mutex> lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return results_.count(c.command_id()) > 0; })) return std::nullopt;
  return results_[c.command_id()];
}

std::vector<msg::RobotCommand> look_around_commands(const msg::Pose2D& start, int azimuths,
                                                    const std::vector<double>& tilts, std::uint64_t first_id) {
  std::vector<msg::RobotCommand> out;
  for (int a = 0; a < azimuths; ++a) {
    for (double tilt : tilts) {
      msg::RobotCommand c;
      c.command_id(first_id++);
      msg::Pose2D p = start;
      p.yaw(start.yaw() + 2 * M_PI * a / azimuths);
      c.body_path({p});
      c.head_pan(0.0);
      c.head_tilt(tilt);
      c.capture_on_arrival(true);
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace vsearch::bus
