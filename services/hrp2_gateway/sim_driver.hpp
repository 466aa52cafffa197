// The gateway's driver for the simulator: sim_plant over DDS (robot/command with the trajectory,
// robot/command_result, robot/state), through bus::RobotClient.
#pragma once

#include "robot_driver.hpp"

#include "vsearch/bus/robot_client.hpp"

namespace vsearch::hrp2_gateway {

class SimDriver : public RobotDriver {
 public:
  explicit SimDriver(bus::Participant& p) : client_(p) {}
  bool wait_ready(std::chrono::milliseconds timeout) override { return client_.wait_ready(timeout); }
  std::optional<DriverState> state() const override;
  DriverResult execute(const robot::Trajectory& trajectory, Capture capture, std::chrono::milliseconds timeout) override;

 private:
  bus::RobotClient client_;
  std::uint64_t next_command_ = 1;
};

}  // namespace vsearch::hrp2_gateway
