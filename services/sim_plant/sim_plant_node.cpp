// sim_plant node: DDS wiring around common/sim (see sim_plant_node.hpp).
#include "sim_plant_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <cmath>

namespace vsearch::sim_plant {

using namespace std::chrono_literals;

SimPlantNode::SimPlantNode(const SimPlantConfig& config)
    : config_(config),
      scene_(sim::Scene::load(config.scene_path)),
      x_(scene_.robot_start().x),
      y_(scene_.robot_start().y),
      yaw_(scene_.robot_start().yaw),
      participant_(bus::BusOptions::from(config.domain, "sim_plant")),
      status_(participant_, "sim_plant", counters_) {
  state_out_ = participant_.writer<msg::RobotStatePubSubType>(bus::kRobotState);
  cloud_out_ = participant_.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  result_out_ = participant_.writer<msg::CommandResultPubSubType>(bus::kCommandResult);
  command_in_ = participant_.reader<msg::RobotCommandPubSubType>(bus::kRobotCommand, [this](const msg::RobotCommand& c) {
    if (!queue_.push(c)) counters_.add("rejected.queue_full");
  });
  capture_in_ = participant_.reader<msg::CaptureRequestPubSubType>(bus::kCaptureRequest, [this](const msg::CaptureRequest& r) {
    if (!queue_.push(r)) counters_.add("rejected.queue_full");
  });
  status_.track(*command_in_, bus::kRobotCommand.name);
  status_.track(*capture_in_, bus::kCaptureRequest.name);
  status_.track(*cloud_out_, bus::kSensorCloud.name);  // its writer: a map server reads the views
  core::log_info("scene '", scene_.name(), "' from ", config.scene_path, ", ", scene_.solids().size(),
                 " solids; robot at (", x_, ", ", y_, ", yaw ", yaw_, ")");
}

void SimPlantNode::run() {
  publish_state();
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id);
  while (!core::stop_requested()) {
    if (auto w = queue_.pop(50ms)) {
      if (auto* c = std::get_if<msg::RobotCommand>(&*w)) handle(*c);
      if (std::get_if<msg::CaptureRequest>(&*w)) capture(0);
      status_.publish("running");
    }
    status_.tick("running");
  }
  status_.publish("stopping");
}

void SimPlantNode::handle(const msg::RobotCommand& c) {
  counters_.add("commands");
  auto refuse = [&](const std::string& counter, const std::string& why) {
    counters_.add(counter);
    core::log_warn("robot/command ", c.command_id(), " refused: ", why);
    msg::CommandResult r;
    r.header().stamp(bus::now_stamp());
    r.command_id(c.command_id());
    r.reached(false);
    r.reason(why);
    result_out_->write(r);
  };
  for (const auto& p : c.body_path()) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.yaw()))
      return refuse("rejected.nonfinite_pose", "body_path has a non-finite pose");
  }
  if (!std::isfinite(c.head_pan()) || !std::isfinite(c.head_tilt()))
    return refuse("rejected.nonfinite_head", "head_pan/head_tilt not finite");
  if (std::abs(c.head_tilt()) > M_PI / 2 || std::abs(c.head_pan()) > M_PI / 2)
    return refuse("rejected.head_limits", "head target outside +-90 deg");
  for (const auto& p : c.body_path()) {
    const Eigen::Vector3d head(p.x(), p.y(), config_.head_height);
    const Eigen::Vector3d waist(p.x(), p.y(), config_.head_height / 2);
    if (scene_.occupied(head) || scene_.occupied(waist)) {
      counters_.add("collisions");
      return refuse("rejected.collision", "body path collides with the scene at (" + std::to_string(p.x()) +
                                              ", " + std::to_string(p.y()) + ")");
    }
  }
  if (!c.body_path().empty()) {
    x_ = c.body_path().back().x();
    y_ = c.body_path().back().y();
    yaw_ = c.body_path().back().yaw();
  }
  pan_ = c.head_pan();
  tilt_ = c.head_tilt();
  publish_state();
  std::uint64_t view = 0;
  if (c.capture_on_arrival()) {
    capture(c.command_id());
    view = view_id_;
  }
  msg::CommandResult r;
  r.header().stamp(bus::now_stamp());
  r.command_id(c.command_id());
  r.reached(true);
  r.view_id(view);
  result_out_->write(r);
}

void SimPlantNode::capture(std::uint64_t command_id) {
  ++view_id_;
  const core::SensorConfiguration sc{x_, y_, core::wrap_angle(yaw_ + pan_), tilt_};
  const Eigen::Isometry3d pose = core::sensor_pose(sc, config_.head_height);
  const sim::DepthFrame f = sim::render_depth(scene_, pose, config_.camera, view_id_);
  msg::DepthCloud cloud;
  cloud.header().stamp(bus::now_stamp());
  cloud.header().seq(++seq_);
  cloud.header().frame_id("world");
  cloud.view_id(view_id_);
  cloud.sensor_pose(bus::to_msg(pose));
  cloud.max_range(static_cast<float>(config_.camera.max_range));
  std::vector<float> xyz;
  xyz.reserve(f.points.size() * 3);
  for (const auto& p : f.points) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  cloud.xyz(std::move(xyz));
  std::vector<float> free_xyz;
  free_xyz.reserve(f.free_ends.size() * 3);
  for (const auto& p : f.free_ends) free_xyz.insert(free_xyz.end(), {p.x(), p.y(), p.z()});
  cloud.free_xyz(std::move(free_xyz));
  cloud_out_->write(cloud);
  counters_.add("processed");
  core::log_info("view ", view_id_, " (command ", command_id, "): ", f.points.size(), " points at pan ",
                 sc.pan, " tilt ", sc.tilt);
}

void SimPlantNode::publish_state() {
  msg::RobotState s;
  s.header().stamp(bus::now_stamp());
  s.header().seq(++seq_);
  s.header().frame_id("world");
  msg::Pose2D body;
  body.x(x_);
  body.y(y_);
  body.yaw(yaw_);
  s.body(body);
  s.head_pan(pan_);
  s.head_tilt(tilt_);
  s.head_height(config_.head_height);
  s.collisions(static_cast<uint32_t>(counters_.get("collisions")));
  state_out_->write(s);
}

}  // namespace vsearch::sim_plant
