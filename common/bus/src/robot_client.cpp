// RobotClient and the look-around commands (see robot_client.hpp).
#include "vsearch/bus/robot_client.hpp"

#include "vsearch/bus/convert_robot.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <cmath>
#include <thread>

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
    // A driver that starts again numbers its states from 1 again.
    if (state_ && s.header().seq() < state_->header().seq()) {
      ++driver_restarts_;
      cv_.notify_all();
    }
    state_ = s;
    cv_.notify_all();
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
  // Waits in slices so that a service asked to stop (SIGTERM) does not sit out a long walk.
  auto wait = [&](std::chrono::steady_clock::time_point deadline, const auto& pred) {
    while (!pred()) {
      if (core::stop_requested() || std::chrono::steady_clock::now() >= deadline) return false;
      cv_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(100)));
    }
    return true;
  };
  auto deadline = std::chrono::steady_clock::now() + timeout;
  std::uint64_t restarts = driver_restarts_;
  while (wait(deadline, [&] { return results_.count(c.command_id()) > 0 || driver_restarts_ != restarts; })) {
    if (results_.count(c.command_id())) {
      // The driver publishes the robot standing where the command ended before its result; on a
      // lossy network that state may come later (a repair): wait for it (up to 5 s), so that the
      // next command is planned from where the robot is, not from where it was.
      const auto sent = std::make_pair(c.header().stamp().sec(), c.header().stamp().nanosec());
      wait(std::chrono::steady_clock::now() + std::chrono::seconds(5), [&] {
        return state_ && !state_->moving() &&
               std::make_pair(state_->header().stamp().sec(), state_->header().stamp().nanosec()) >= sent;
      });
      return results_[c.command_id()];
    }
    // The driver started again (from its persisted pose) and lost the command: once its readers
    // had time to match, the command goes again, with the whole timeout.
    restarts = driver_restarts_;
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    core::log_warn("robot/command ", c.command_id(), ": the driver restarted, the command goes again");
    out_->write(c);
    lock.lock();
    deadline = std::chrono::steady_clock::now() + timeout;
  }
  return std::nullopt;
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
