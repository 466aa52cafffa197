// sim_plant node: DDS wiring around common/sim and common/robot (see sim_plant_node.hpp).
#include "sim_plant_node.hpp"

#include "vsearch/sim/start.hpp"

#include "vsearch/recognition/object_model.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_robot.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/sim/collision.hpp"

#include <cmath>
#include <filesystem>
#include <thread>

namespace vsearch::sim_plant {

using namespace std::chrono_literals;

namespace {

// A camera's pinhole as a message; baseline 0 for the left camera alone.
msg::CameraIntrinsics intrinsics_msg(const sim::Pinhole& c, double baseline) {
  msg::CameraIntrinsics k;
  k.fx(c.fx);
  k.fy(c.fy);
  k.cx(c.cx);
  k.cy(c.cy);
  k.baseline(baseline);
  return k;
}
constexpr double kStep = 0.05;                // metres between checked poses

// The key a view's noise is drawn with: where the camera is (x, y to 1 mm, pan and tilt to
// 0.1 mrad), not the view's number, so that a view taken again where it was (a lost view, see
// the planner's view_recovery.cpp) renders as it did and the views after it as they would have.
std::uint64_t noise_key(const core::SensorConfiguration& c) {
  std::uint64_t h = 0x243F6A8885A308D3ULL;
  for (double v : {c.x * 1e3, c.y * 1e3, core::wrap_angle(c.pan) * 1e4, c.tilt * 1e4}) {
    h ^= static_cast<std::uint64_t>(std::llround(v)) + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
    h *= 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 31;
  }
  return h;
}
constexpr double kAngleStep = 5 * M_PI / 180;  // radians of body turn between checked poses
}  // namespace

SimPlantNode::SimPlantNode(const SimPlantConfig& config)
    : config_(config),
      scene_(sim::Scene::load(config.scene_path)),
      participant_(bus::BusOptions::from(config.domain, "sim_plant")),
      status_(participant_, "sim_plant", counters_) {
  config_.robot.validate();
  config_.camera.width = config_.robot.image_width;
  config_.camera.height = config_.robot.image_height;
  config_.camera.h_fov_deg = config_.robot.hfov * 180 / M_PI;
  config_.camera.v_fov_deg = config_.robot.vfov * 180 / M_PI;
  config_.camera.max_range = config_.robot.max_range;
  if (config_.target) {
    target_solid_ = sim::add_target(scene_, *config_.target);
    if (!config_.target_texture.empty()) {
      const recognition::Image img = recognition::load_image(config_.target_texture);
      texture_.width = img.width;
      texture_.height = img.height;
      texture_.grey = img.data;
    }
    const auto& t = *config_.target;
    core::log_info("target at (", t.center.x(), ", ", t.center.y(), ", ", t.center.z(), ") yaw ", t.yaw, " on '",
                   t.support, "', textured with ", config_.target_texture.empty() ? "(none)" : config_.target_texture);
  }
  if (config_.images && target_solid_ && texture_.grey.empty())
    throw std::invalid_argument("sim_plant: a target needs its texture for camera images (--target-texture)");
  image_params_.width = config_.camera.width * config_.image_scale;
  image_params_.height = config_.camera.height * config_.image_scale;
  image_params_.h_fov_deg = config_.camera.h_fov_deg;
  image_params_.v_fov_deg = config_.camera.v_fov_deg;
  image_params_.max_range = config_.camera.max_range;
  image_params_.min_range = config_.camera.min_range;
  image_params_.depth_noise_k = config_.camera.noise_k;
  image_params_.seed = config_.camera.seed;
  scene_.set_walking(config_.robot.step_max, config_.robot.footprint_area());
  if (config_.bounds) scene_.restrict_to(config_.bounds->first, config_.bounds->second);
  scene_.set_robot_start(config_.start ? *config_.start : sim::choose_start(scene_, config_.robot).start);
  pose_.body = {scene_.robot_start().x, scene_.robot_start().y, core::wrap_angle(scene_.robot_start().yaw)};
  if (!restore_state()) {
    if (auto c = sim::body_contact(scene_, config_.robot, pose_.body.x, pose_.body.y, pose_.body.yaw, config_.body_z_min))
      throw std::runtime_error("the start (" + std::to_string(pose_.body.x) + ", " + std::to_string(pose_.body.y) +
                               ", yaw " + std::to_string(pose_.body.yaw) + ") puts the body in contact with " +
                               (c->solid.empty() ? std::string("the map") : "'" + c->solid + "'") + " at (" +
                               std::to_string(c->point.x()) + ", " + std::to_string(c->point.y()) + ", " +
                               std::to_string(c->point.z()) + ")");
  }
  state_out_ = participant_.writer<msg::RobotStatePubSubType>(bus::kRobotState);
  if (config_.stereo) {
    stereo_out_ = participant_.writer<msg::StereoPairPubSubType>(bus::kSensorStereo);
  } else {
    cloud_out_ = participant_.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
    if (config_.images) image_out_ = participant_.writer<msg::CameraImagePubSubType>(bus::kSensorImage);
  }
  result_out_ = participant_.writer<msg::CommandResultPubSubType>(bus::kCommandResult);
  command_in_ = participant_.reader<msg::RobotCommandPubSubType>(bus::kRobotCommand, [this](const msg::RobotCommand& c) {
    if (!queue_.push(c)) counters_.add("rejected.queue_full");
  });
  capture_in_ = participant_.reader<msg::CaptureRequestPubSubType>(bus::kCaptureRequest, [this](const msg::CaptureRequest& r) {
    if (!queue_.push(r)) counters_.add("rejected.queue_full");
  });
  status_.track(*command_in_, bus::kRobotCommand.name);
  status_.track(*capture_in_, bus::kCaptureRequest.name);
  if (cloud_out_)
    status_.track(*cloud_out_, bus::kSensorCloud.name);  // its writer: a map server reads the views
  if (stereo_out_) status_.track(*stereo_out_, bus::kSensorStereo.name);  // a stereo service reads them
  if (auto c = sim::body_contact(scene_, config_.robot, pose_.body.x, pose_.body.y, pose_.body.yaw, config_.body_z_min))
    core::log_warn("the robot goes on in contact with '", c->solid, "' at (", c->point.x(), ", ", c->point.y(), ")");
  core::log_info("scene '", scene_.name(), "' from ", config.scene_path, ", ", scene_.solids().size(),
                 " solids; robot '", config_.robot.name, "' at (", pose_.body.x, ", ", pose_.body.y, ", yaw ",
                 pose_.body.yaw, ")", config_.realtime ? ", real-time pacing" : "");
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

void SimPlantNode::advance_idle() {
  const auto now = Clock::now();
  sim_time_ += std::chrono::duration<double>(now - idle_since_).count();
  idle_since_ = now;
}

bool SimPlantNode::inside_scene(double x, double y, std::string& counter, std::string& why) const {
  const auto &lo = scene_.bounds_min(), &hi = scene_.bounds_max();
  if (x >= lo.x() && x <= hi.x() && y >= lo.y() && y <= hi.y()) return true;
  counter = "rejected.outside_scene";
  why = "the body at (" + std::to_string(x) + ", " + std::to_string(y) + ") would be outside the scene's box (" +
        std::to_string(lo.x()) + ".." + std::to_string(hi.x()) + ", " + std::to_string(lo.y()) + ".." +
        std::to_string(hi.y()) + ")";
  return false;
}

bool SimPlantNode::trajectory_of(const msg::RobotCommand& c, robot::Trajectory& t, std::string& counter,
                                 std::string& why) const {
  const auto& r = config_.robot;
  if (!c.trajectory().empty()) {
    try {
      t = bus::from_msg(c.trajectory());
    } catch (const std::invalid_argument& e) {
      counter = "rejected.bad_trajectory";
      why = e.what();
      return false;
    }
    const auto& s = t.points.front().pose;
    if (std::hypot(s.body.x - pose_.body.x, s.body.y - pose_.body.y) > 0.05 ||
        std::abs(core::wrap_angle(s.body.yaw - pose_.body.yaw)) > 0.1) {
      counter = "rejected.trajectory_start";
      why = "the trajectory starts at (" + std::to_string(s.body.x) + ", " + std::to_string(s.body.y) +
            "), the robot is at (" + std::to_string(pose_.body.x) + ", " + std::to_string(pose_.body.y) + ")";
      return false;
    }
    for (const auto& w : t.points)
      if (!inside_scene(w.pose.body.x, w.pose.body.y, counter, why)) return false;
    for (const auto& w : t.points)
      if (!r.head_within_limits(w.pose.head_pan, w.pose.head_tilt)) {
        counter = "rejected.head_limits";
        why = "head at pan " + std::to_string(w.pose.head_pan * 180 / M_PI) + ", tilt " +
              std::to_string(w.pose.head_tilt * 180 / M_PI) + " deg is outside the head's limits (" + r.head_limits_text() + ")";
        return false;
      }
    // Feet on the ground: a trajectory may not jump faster than the robot walks or turns.
    for (std::size_t i = 1; i < t.points.size(); ++i) {
      const auto &a = t.points[i - 1], &b = t.points[i];
      const double dt = b.t - a.t, d = std::hypot(b.pose.body.x - a.pose.body.x, b.pose.body.y - a.pose.body.y);
      const double turn = std::abs(core::wrap_angle(b.pose.body.yaw - a.pose.body.yaw));
      const double head = std::max(std::abs(b.pose.head_pan - a.pose.head_pan), std::abs(b.pose.head_tilt - a.pose.head_tilt));
      if (d > r.walking_speed * dt * 1.01 + 1e-6 || turn > r.turning_speed * dt * 1.01 + 1e-6 ||
          head > r.head_speed * dt * 1.01 + 1e-6) {
        counter = "rejected.too_fast";
        why = "trajectory point " + std::to_string(i) + " moves faster than the robot's walking, turning or head speed";
        return false;
      }
    }
    return true;
  }
  for (const auto& p : c.body_path()) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.yaw())) {
      counter = "rejected.nonfinite_pose";
      why = "body_path has a non-finite pose";
      return false;
    }
    if (!inside_scene(p.x(), p.y(), counter, why)) return false;
  }
  if (!std::isfinite(c.head_pan()) || !std::isfinite(c.head_tilt())) {
    counter = "rejected.nonfinite_head";
    why = "head_pan/head_tilt not finite";
    return false;
  }
  if (!r.head_within_limits(c.head_pan(), c.head_tilt())) {
    counter = "rejected.head_limits";
    why = "head target pan " + std::to_string(c.head_pan() * 180 / M_PI) + ", tilt " +
          std::to_string(c.head_tilt() * 180 / M_PI) + " deg is outside the head's limits (" + r.head_limits_text() + ")";
    return false;
  }
  std::vector<Eigen::Vector2d> path;
  for (const auto& p : c.body_path()) path.emplace_back(p.x(), p.y());
  const double yaw = c.body_path().empty() ? pose_.body.yaw : c.body_path().back().yaw();
  t = robot::time_parametrise(pose_, path, core::wrap_angle(yaw), c.head_pan(), c.head_tilt(), r);
  return true;
}

void SimPlantNode::handle(const msg::RobotCommand& c) {
  counters_.add("commands");
  msg::CommandResult result;
  result.command_id(c.command_id());
  auto answer = [&]() {
    result.header().stamp(bus::now_stamp());
    result.stopped_at(bus::to_msg(pose_.body));
    result_out_->write(result);
  };
  robot::Trajectory t;
  std::string counter, why;
  if (!trajectory_of(c, t, counter, why)) {
    counters_.add(counter);
    core::log_warn("robot/command ", c.command_id(), " refused: ", why);
    result.reached(false);
    result.reason(why);
    return answer();
  }
  // Play the motion back, every pose checked against the ground truth.
  advance_idle();
  const auto& r = config_.robot;
  const double duration = t.duration();
  const double dt = std::min(kStep / r.walking_speed, kAngleStep / r.turning_speed);
  const int steps = std::max(1, static_cast<int>(std::ceil(duration / dt)));
  const auto wall_start = Clock::now();
  robot::RobotPose last = pose_;
  double t_stop = duration;
  double walked = 0;
  std::optional<sim::Contact> contact;
  bool halted = false;
  auto last_state = Clock::now();
  for (int k = 1; k <= steps && duration > 0; ++k) {
    const double tk = std::min(duration, k * duration / steps);
    const robot::RobotPose p = t.at(tk);
    contact = sim::body_contact(scene_, r, p.body.x, p.body.y, p.body.yaw, config_.body_z_min);
    if (contact) {
      t_stop = (k - 1) * duration / steps;
      break;
    }
    walked += std::hypot(p.body.x - last.body.x, p.body.y - last.body.y);
    head_rotation_ += std::abs(p.head_pan - last.head_pan) + std::abs(p.head_tilt - last.head_tilt);
    last = p;
    pose_ = p;
    if (config_.realtime) {
      if (core::stop_requested()) {  // asked to stop mid-motion (SIGTERM): the robot halts where it is
        t_stop = tk;
        halted = true;
        break;
      }
      std::this_thread::sleep_until(wall_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(tk)));
      if (Clock::now() - last_state > 100ms) {
        publish_state(true);
        last_state = Clock::now();
      }
    }
  }
  pose_.body.yaw = core::wrap_angle(pose_.body.yaw);
  distance_ += walked;
  sim_time_ += t_stop;
  motion_time_ += t_stop;
  idle_since_ = Clock::now();  // real-time pacing: the wall time of the motion is its own time
  result.duration(t_stop);
  result.distance(walked);
  if (contact) {
    counters_.add("collisions");
    result.collision(true);
    result.reached(false);
    msg::Pose2D where;
    where.x(contact->point.x());
    where.y(contact->point.y());
    result.contact(where);
    result.reason("collision with '" + contact->solid + "' at (" + std::to_string(contact->point.x()) + ", " +
                  std::to_string(contact->point.y()) + ", " + std::to_string(contact->point.z()) +
                  "): stopped at (" + std::to_string(pose_.body.x) + ", " + std::to_string(pose_.body.y) + ")");
    core::log_error("robot/command ", c.command_id(), ": ", result.reason());
    publish_state();
    return answer();
  }
  publish_state();
  if (halted) {
    result.reached(false);
    result.reason("halted: sim_plant is stopping");
    return answer();
  }
  if (c.capture_on_arrival()) {
    capture(c.command_id(), !c.map_only());
    result.view_id(view_id_);
  }
  result.reached(true);
  answer();
}

void SimPlantNode::capture(std::uint64_t command_id, bool image) {
  ++view_id_;
  save_state();  // before the view goes out: a restart never reuses its id
  const core::SensorConfiguration sc{pose_.body.x, pose_.body.y, core::wrap_angle(pose_.body.yaw + pose_.head_pan),
                                     pose_.head_tilt};
  const Eigen::Isometry3d pose = core::sensor_pose(sc, head_height());
  // A view's noise is keyed by its pose (a view taken again renders the same); a glance's by its
  // view id as well: a sensor's outliers do not repeat where it looks again, and repeated glances
  // from one place would otherwise pile the same outliers into certain obstacles.
  const std::uint64_t key = image ? noise_key(sc) : noise_key(sc) ^ (view_id_ * 0x9E3779B97F4A7C15ULL);
  if (stereo_out_) {
    publish_pair(pose, key, image);
    return;
  }
  const sim::DepthFrame f = sim::render_depth(scene_, pose, config_.camera, key);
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
  if (image_out_ && image) {
    const auto t0 = std::chrono::steady_clock::now();
    const sim::ImageFrame im =
        sim::render_image(scene_, pose, image_params_, target_solid_, target_solid_ ? &texture_ : nullptr, noise_key(sc));
    msg::CameraImage m;
    m.header() = cloud.header();
    m.header().seq(++seq_);
    m.view_id(view_id_);
    m.sensor_pose(cloud.sensor_pose());
    m.intrinsics(intrinsics_msg(im.camera, 0.0));
    m.width(static_cast<std::uint32_t>(im.camera.width));
    m.height(static_cast<std::uint32_t>(im.camera.height));
    m.encoding("mono8");
    m.left(im.grey);
    m.depth(im.depth);
    image_out_->write(m);
    counters_.add("images");
    core::log_info("view ", view_id_, ": image ", im.camera.width, " x ", im.camera.height, " in ",
                   std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(), " ms");
  }
  counters_.add("processed");
  core::log_info("view ", view_id_, " (command ", command_id, "): ", f.points.size(), " points at (", sc.x, ", ", sc.y,
                 ") pan ", sc.pan, " tilt ", sc.tilt, image ? "" : " (a glance: no image)");
}

// The view's rectified pair: the left camera at pose, the right one robot.baseline along its x
// axis, both the head's image camera (textured, the target's faces, noise: the right one's drawn
// apart from the left one's).
void SimPlantNode::publish_pair(const Eigen::Isometry3d& pose, std::uint64_t key, bool image) {
  const auto t0 = std::chrono::steady_clock::now();
  const sim::GreyTexture* tex = target_solid_ ? &texture_ : nullptr;
  const Eigen::Isometry3d right = pose * Eigen::Translation3d(config_.robot.baseline, 0, 0);
  const sim::ImageFrame l = sim::render_image(scene_, pose, image_params_, target_solid_, tex, key);
  const sim::ImageFrame r =
      sim::render_image(scene_, right, image_params_, target_solid_, tex, key ^ 0x5EED5EED5EEDULL);
  msg::StereoPair m;
  m.header().stamp(bus::now_stamp());
  m.header().seq(++seq_);
  m.header().frame_id("world");
  m.view_id(view_id_);
  m.sensor_pose(bus::to_msg(pose));
  m.intrinsics(intrinsics_msg(l.camera, config_.robot.baseline));
  m.width(static_cast<std::uint32_t>(l.camera.width));
  m.height(static_cast<std::uint32_t>(l.camera.height));
  m.encoding("mono8");
  m.left(l.grey);
  m.right(r.grey);
  m.max_range(static_cast<float>(config_.camera.max_range));
  m.recognize(image && config_.images);
  stereo_out_->write(m);
  counters_.add("pairs");
  counters_.add("processed");
  core::log_info("view ", view_id_, ": stereo pair ", l.camera.width, " x ", l.camera.height, " in ",
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
                 " ms", image ? "" : " (a glance)");
}

double SimPlantNode::head_height() const {
  return scene_.floor_at(pose_.body.x, pose_.body.y) + config_.robot.visual_plane_height;
}

void SimPlantNode::publish_state(bool moving) {
  if (!moving) advance_idle();
  msg::RobotState s;
  s.header().stamp(bus::now_stamp());
  s.header().seq(++seq_);
  s.header().frame_id("world");
  s.body(bus::to_msg(pose_.body));
  s.head_pan(pose_.head_pan);
  s.head_tilt(pose_.head_tilt);
  s.head_height(head_height());
  s.moving(moving);
  s.distance_walked(distance_);
  s.head_rotation(head_rotation_);
  s.collisions(static_cast<uint32_t>(counters_.get("collisions")));
  s.sim_time(sim_time_);
  s.motion_time(motion_time_);
  state_out_->write(s);
  if (!moving) save_state();
}

void SimPlantNode::save_state() const {
  if (config_.state_dir.empty()) return;
  try {
    core::write_json_file_atomic(
        (std::filesystem::path(config_.state_dir) / "sim_plant.json").string(),
        {{"x", pose_.body.x}, {"y", pose_.body.y}, {"yaw", pose_.body.yaw}, {"head_pan", pose_.head_pan},
         {"head_tilt", pose_.head_tilt}, {"distance", distance_}, {"head_rotation", head_rotation_},
         {"sim_time", sim_time_}, {"motion_time", motion_time_}, {"view_id", view_id_},
         {"collisions", counters_.get("collisions")}, {"scene", config_.scene_path}});
  } catch (const std::exception& e) {
    core::log_error("cannot persist the robot: ", e.what());
  }
}

bool SimPlantNode::restore_state() {
  if (config_.state_dir.empty()) return false;
  const auto file = std::filesystem::path(config_.state_dir) / "sim_plant.json";
  std::filesystem::create_directories(config_.state_dir);
  if (!std::filesystem::exists(file)) return false;
  try {
    const auto j = core::read_json_file(file.string());
    if (j.at("scene").get<std::string>() != config_.scene_path)
      throw std::runtime_error("it is of scene '" + j.at("scene").get<std::string>() + "'");
    const robot::RobotPose p{{j.at("x").get<double>(), j.at("y").get<double>(), j.at("yaw").get<double>()},
                             j.at("head_pan").get<double>(), j.at("head_tilt").get<double>()};
    const double d = j.at("distance").get<double>(), hr = j.at("head_rotation").get<double>(),
                 st = j.at("sim_time").get<double>(), mt = j.at("motion_time").get<double>();
    for (double v : {p.body.x, p.body.y, p.body.yaw, p.head_pan, p.head_tilt, d, hr, st, mt})
      if (!std::isfinite(v)) throw std::runtime_error("a value is not finite");
    std::string counter, why;
    if (!inside_scene(p.body.x, p.body.y, counter, why)) throw std::runtime_error(why);
    pose_ = p;
    distance_ = d;
    head_rotation_ = hr;
    sim_time_ = st;
    motion_time_ = mt;
    view_id_ = j.at("view_id").get<std::uint64_t>();
    counters_.add("collisions", j.at("collisions").get<std::uint64_t>());
    counters_.add("restored");
    core::log_info("restored the robot from ", file.string(), ": at (", p.body.x, ", ", p.body.y, ", yaw ", p.body.yaw,
                   "), robot time ", st, " s, last view ", view_id_);
    return true;
  } catch (const std::exception& e) {
    counters_.add("rejected.corrupt_state");
    core::log_error("cannot restore the robot from ", file.string(), ": ", e.what(), "; starting at the scene's start");
    return false;
  }
}

}  // namespace vsearch::sim_plant
