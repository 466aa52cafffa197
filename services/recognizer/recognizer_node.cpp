// recognizer node: DDS wiring around common/recognition (see recognizer_node.hpp).
#include "recognizer_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <chrono>
#include <cmath>

namespace vsearch::recognizer {

using namespace std::chrono_literals;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}

void RecognizerConfig::validate() const {
  const std::string c = "recognizer";
  core::require(!model.empty(), c, "model", 0, "an object model file is required (--object)");
  core::require(std::isfinite(rmin) && rmin >= 0, c, "rmin", rmin, "must be >= 0 metres");
  core::require(std::isfinite(rmax) && rmax > rmin, c, "rmax", rmax, "must be finite and > rmin");
  core::require(hfov_deg > 0 && hfov_deg < 180 && vfov_deg > 0 && vfov_deg < 180, c, "hfov_deg", hfov_deg,
                "hfov_deg and vfov_deg must be in (0, 180)");
  core::require(min_inliers >= 4 && min_inliers <= 1000, c, "min_inliers", min_inliers, "must be in [4, 1000]");
  core::require(ratio > 0 && ratio <= 1, c, "ratio", ratio, "must be in (0, 1]");
}

void RecognizerConfig::apply_robot(const core::RobotDescription& robot) {
  hfov_deg = robot.hfov / kDeg;
  vfov_deg = robot.vfov / kDeg;
}

RecognizerConfig RecognizerConfig::from_json(const nlohmann::json& j) {
  RecognizerConfig cfg;
  core::ConfigReader r(j, "recognizer");
  r.get("model", cfg.model);
  r.get("rmin", cfg.rmin);
  r.get("rmax", cfg.rmax);
  r.get("min_inliers", cfg.min_inliers);
  r.get("ratio", cfg.ratio);
  r.finish();
  return cfg;
}

nlohmann::json RecognizerConfig::to_json() const {
  return {{"model", model}, {"rmin", rmin}, {"rmax", rmax}, {"min_inliers", min_inliers}, {"ratio", ratio},
          {"hfov_deg", hfov_deg}, {"vfov_deg", vfov_deg}};
}

RecognizerNode::RecognizerNode(const RecognizerConfig& config)
    : config_(config),
      model_(recognition::load_model(config.model)),  // a corrupt model at start: the service cannot work
      participant_(bus::BusOptions::from(config.domain, "recognizer")),
      status_(participant_, "recognizer", counters_) {
  config_.validate();
  core::log_info("model '", model_.name, "' from ", config_.model, ": ", model_.features.size(), " features, size ",
                 model_.size.x(), " x ", model_.size.y(), " x ", model_.size.z(), " m");
  detections_out_ = participant_.writer<msg::DetectionsPubSubType>(bus::kDetections);
  image_in_ = participant_.reader<msg::CameraImagePubSubType>(bus::kSensorImage, [this](const msg::CameraImage& m) {
    if (!queue_.push(m)) {
      counters_.add("rejected.queue_full");
      core::log_warn("sensor/image view ", m.view_id(), " dropped: the queue is full");
    }
  });
  status_.track(*image_in_, bus::kSensorImage.name);
  status_.track(*detections_out_, bus::kDetections.name);
  replier_ = std::make_unique<bus::Replier>(participant_, "recognizer", [this](const std::string& op, const std::string& body) {
    return on_request(op, body);
  });
}

void RecognizerNode::run() {
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id);
  while (!core::stop_requested()) {
    if (auto m = queue_.pop(20ms)) process(*m);
    status_.tick("running");
  }
  status_.publish("stopping");
}

bool RecognizerNode::check(const msg::CameraImage& m, std::string& why, std::string& counter) const {
  const std::string& e = m.encoding();
  const std::size_t channels = e == "mono8" ? 1 : (e == "bgr8" || e == "rgb8") ? 3 : 0;
  if (!channels) {
    counter = "rejected.bad_encoding";
    why = "encoding '" + e + "' is not mono8, bgr8 or rgb8";
    return false;
  }
  if (m.width() == 0 || m.height() == 0 || m.width() > recognition::kMaxImageSide ||
      m.height() > recognition::kMaxImageSide) {
    counter = "rejected.bad_image_size";
    why = "image size " + std::to_string(m.width()) + " x " + std::to_string(m.height()) + " is not in 1.." +
          std::to_string(recognition::kMaxImageSide);
    return false;
  }
  const std::size_t px = static_cast<std::size_t>(m.width()) * m.height();
  if (m.left().size() != px * channels) {
    counter = "rejected.bad_image_size";
    why = "left image has " + std::to_string(m.left().size()) + " bytes, " + std::to_string(m.width()) + " x " +
          std::to_string(m.height()) + " " + e + " needs " + std::to_string(px * channels);
    return false;
  }
  if (m.depth().size() != px) {
    counter = "rejected.bad_depth_size";
    why = "depth has " + std::to_string(m.depth().size()) + " values for " + std::to_string(px) + " pixels";
    return false;
  }
  const auto& k = m.intrinsics();
  if (!std::isfinite(k.fx()) || !std::isfinite(k.fy()) || !std::isfinite(k.cx()) || !std::isfinite(k.cy()) ||
      !(k.fx() > 0) || !(k.fy() > 0)) {
    counter = "rejected.bad_intrinsics";
    why = "intrinsics are not finite or fx, fy are not > 0";
    return false;
  }
  if (!bus::valid_pose(m.sensor_pose())) {
    counter = "rejected.bad_sensor_pose";
    why = "sensor_pose is not finite or its quaternion is not unit";
    return false;
  }
  return true;
}

void RecognizerNode::process(const msg::CameraImage& m) {
  std::string why, counter;
  if (!check(m, why, counter)) {
    counters_.add(counter);
    core::log_warn("sensor/image view ", m.view_id(), " rejected: ", why);
    status_.publish("running", "sensor/image view " + std::to_string(m.view_id()) + ": " + why);
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  recognition::Image img;
  img.width = static_cast<int>(m.width());
  img.height = static_cast<int>(m.height());
  img.encoding = m.encoding();
  img.data.assign(m.left().begin(), m.left().end());
  const std::vector<float> depth(m.depth().begin(), m.depth().end());
  recognition::CameraIntrinsics k{m.intrinsics().fx(), m.intrinsics().fy(), m.intrinsics().cx(), m.intrinsics().cy()};
  recognition::PoseParams params;
  params.match.min_inliers = config_.min_inliers;
  params.match.ratio = config_.ratio;
  recognition::ObjectPose pose;
  Eigen::Vector3f half;
  {
    std::lock_guard<std::mutex> lock(model_mutex_);
    pose = recognition::estimate_pose(model_, img, depth, k, params);
    half = model_.size / 2;
  }
  const Eigen::Isometry3d camera = bus::from_msg(m.sensor_pose());
  msg::Detections d;
  d.header().stamp(bus::now_stamp());
  d.header().seq(++seq_);
  d.header().frame_id("world");
  d.view_id(m.view_id());
  d.object_id(model_.name);
  msg::Frustum f;
  f.sensor_pose(m.sensor_pose());
  f.h_fov(config_.hfov_deg * kDeg);
  f.v_fov(config_.vfov_deg * kDeg);
  f.min_range(config_.rmin);
  f.max_range(config_.rmax);
  d.seen(f);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (pose.found) {
    const Eigen::Isometry3d object = camera * pose.object_in_camera;
    centre = object * half.cast<double>();
    if (!centre.allFinite() || !object.linear().allFinite()) {
      counters_.add("rejected.nonfinite_pose");
      core::log_warn("view ", m.view_id(), ": the pose came out non-finite: dropped");
      pose.found = false;
    } else {
      Eigen::Isometry3d at = object;
      at.translation() = centre;
      msg::ObjectPose p;
      p.pose(bus::to_msg(at));
      p.likelihood(pose.likelihood);
      p.inliers(static_cast<std::uint32_t>(pose.inliers));
      d.poses().push_back(p);
    }
  }
  detections_out_->write(d);
  counters_.add("processed");
  counters_.add(pose.found ? "detections" : "misses");
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  {
    std::lock_guard<std::mutex> lock(last_mutex_);
    last_ = {{"view_id", m.view_id()}, {"found", pose.found}, {"matches", pose.matches}, {"positioned", pose.positioned},
             {"inliers", pose.inliers}, {"likelihood", pose.likelihood}, {"ms", ms}};
    if (pose.found) last_["position"] = {centre.x(), centre.y(), centre.z()};
  }
  core::log_info("view ", m.view_id(), ": ", pose.matches, " matches, ", pose.positioned, " with depth, ", pose.inliers,
                 " inliers: ",
                 pose.found ? "found at (" + std::to_string(centre.x()) + ", " + std::to_string(centre.y()) + ", " +
                                  std::to_string(centre.z()) + "), likelihood " + std::to_string(pose.likelihood)
                            : std::string("not found"),
                 " in ", ms, " ms");
}

bus::Reply RecognizerNode::on_request(const std::string& op, const std::string& body) {
  if (op == "stats") {
    std::lock_guard<std::mutex> lock(last_mutex_);
    return {0, "ok", nlohmann::json{{"model", model_.name}, {"last", last_}, {"counters", counters_.snapshot()}}.dump()};
  }
  if (op == "load") {
    std::string path;
    try {
      path = nlohmann::json::parse(body).at("path").get<std::string>();
      recognition::ObjectModel m = recognition::load_model(path);
      std::lock_guard<std::mutex> lock(model_mutex_);
      model_ = std::move(m);
    } catch (const std::exception& e) {
      counters_.add("rejected.bad_model");
      core::log_warn("load ", path, " refused: ", e.what());
      status_.publish("running", std::string("load: ") + e.what());
      return {2, std::string("cannot load model '") + path + "': " + e.what(), ""};
    }
    return {0, "loaded", nlohmann::json{{"model", model_.name}, {"features", model_.features.size()}}.dump()};
  }
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::recognizer
