// The client side of the robot's driver topics (robot/command, robot/command_result,
// robot/state): send a command and wait for its result, know the latest state. Used by the
// launcher's look-around and by tests; the HRP-2 gateway will be its main user.
#pragma once

#include "vsearch/bus/participant.hpp"

#include <vsearch/msg/robotPubSubTypes.h>

#include <condition_variable>
#include <map>
#include <optional>
#include <vector>

namespace vsearch::bus {

class RobotClient {
 public:
  explicit RobotClient(Participant& p);
  // Waits until the driver's endpoints matched and its state arrived.
  bool wait_ready(std::chrono::milliseconds timeout);
  std::optional<msg::RobotState> state() const;
  // Sends the command and waits for its result; nullopt when none came within timeout. A driver
  // that restarts meanwhile (its state's sequence numbers start again) gets the command again.
  std::optional<msg::CommandResult> execute(const msg::RobotCommand& c, std::chrono::milliseconds timeout);

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint64_t, msg::CommandResult> results_;
  std::optional<msg::RobotState> state_;
  std::uint64_t driver_restarts_ = 0;
  std::unique_ptr<Writer<msg::RobotCommandPubSubType>> out_;
  std::unique_ptr<Reader<msg::CommandResultPubSubType>> result_in_;
  std::unique_ptr<Reader<msg::RobotStatePubSubType>> state_in_;
};

// The look-around on the spot: for each of `azimuths` body orientations spread over 360 deg
// from start's yaw, one command per head tilt (radians), head pan 0, capture on arrival.
std::vector<msg::RobotCommand> look_around_commands(const msg::Pose2D& start, int azimuths,
                                                    const std::vector<double>& tilts,
                                                    std::uint64_t first_id = 1);

}  // namespace vsearch::bus
