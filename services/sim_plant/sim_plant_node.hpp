// sim_plant: the simulated robot and its stereo head over DDS. Holds the robot's pose and head
// angles, takes robot commands (moves there, refusing poses that collide with the ground
// truth) and capture requests, and publishes the view's depth cloud with its sensor pose and
// the robot state. Algorithms (scene, depth rendering) live in common/sim.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"

#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>

#include <variant>

namespace vsearch::sim_plant {

struct SimPlantConfig {
  std::string scene_path;              // JSON scene or .bt truth
  double head_height = 1.4;            // visual plane z, metres (HRP-2's eyes)
  sim::DepthCameraParams camera;       // 320 x 240, 33 deg, noise sigma = k d^2
  int domain = -1;                     // DDS domain (-1: $VSEARCH_DOMAIN_ID or 0)
};

class SimPlantNode {
 public:
  explicit SimPlantNode(const SimPlantConfig& config);
  void run();  // until core::stop_requested()

 private:
  using Work = std::variant<msg::RobotCommand, msg::CaptureRequest>;
  void handle(const msg::RobotCommand& c);
  void capture(std::uint64_t command_id);
  void publish_state();

  SimPlantConfig config_;
  sim::Scene scene_;
  core::Counters counters_;
  core::WorkQueue<Work> queue_;
  double x_, y_, yaw_, pan_ = 0.0, tilt_ = 0.0;
  std::uint64_t view_id_ = 0, seq_ = 0;
  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::RobotStatePubSubType>> state_out_;
  std::unique_ptr<bus::Writer<msg::DepthCloudPubSubType>> cloud_out_;
  std::unique_ptr<bus::Writer<msg::CommandResultPubSubType>> result_out_;
  std::unique_ptr<bus::Reader<msg::RobotCommandPubSubType>> command_in_;
  std::unique_ptr<bus::Reader<msg::CaptureRequestPubSubType>> capture_in_;
};

}  // namespace vsearch::sim_plant
