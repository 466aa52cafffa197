// stereo node: DDS wiring around common/stereo (see stereo_node.hpp).
#include "stereo_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

#include <chrono>
#include <cmath>

namespace vsearch::stereo_service {

using namespace std::chrono_literals;

StereoConfig StereoConfig::from_json(const nlohmann::json& j) {
  StereoConfig cfg;
  nlohmann::json params = j;
  if (params.contains("images")) {
    if (!params.at("images").is_boolean())
      throw core::ConfigError("stereo: key 'images': must be true or false");
    cfg.images = params.at("images").get<bool>();
    params.erase("images");
  }
  cfg.params = stereo::StereoParams::from_json(params);
  return cfg;
}

nlohmann::json StereoConfig::to_json() const {
  nlohmann::json j = params.to_json();
  j["images"] = images;
  return j;
}

StereoNode::StereoNode(const StereoConfig& config)
    : config_(config),
      participant_(bus::BusOptions::from(config.domain, "stereo")),
      status_(participant_, "stereo", counters_) {
  config_.validate();
  cloud_out_ = participant_.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  if (config_.images) image_out_ = participant_.writer<msg::CameraImagePubSubType>(bus::kSensorImage);
  pair_in_ =
      participant_.reader<msg::StereoPairPubSubType>(bus::kSensorStereo, [this](const msg::StereoPair& m) {
        if (!queue_.push(m)) {
          counters_.add("rejected.queue_full");
          core::log_warn("sensor/stereo view ", m.view_id(), " dropped: the queue is full");
        }
      });
  status_.track(*pair_in_, bus::kSensorStereo.name);
  status_.track(*cloud_out_, bus::kSensorCloud.name);
  replier_ = std::make_unique<bus::Replier>(
      participant_, "stereo",
      [this](const std::string& op, const std::string& body) { return on_request(op, body); });
}

void StereoNode::run() {
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id, ", StereoSGBM with ",
                 config_.params.num_disparities, " disparities, block ", config_.params.block_size);
  while (!core::stop_requested()) {
    if (auto m = queue_.pop(20ms)) process(*m);
    status_.tick("running");
  }
  status_.publish("stopping");
}

// What the library cannot see in its images: the message's own fields.
bool StereoNode::check(const msg::StereoPair& m, std::string& why, std::string& counter) const {
  if (m.encoding() != "mono8") {
    counter = "rejected.bad_encoding";
    why = "encoding '" + m.encoding() + "' is not mono8";
    return false;
  }
  if (m.width() == 0 || m.height() == 0 || m.width() > 8192 || m.height() > 8192) {
    counter = "rejected.bad_image_size";
    why =
        "image size " + std::to_string(m.width()) + " x " + std::to_string(m.height()) + " is not in 1..8192";
    return false;
  }
  const auto& k = m.intrinsics();
  if (!std::isfinite(k.fx()) || !std::isfinite(k.fy()) || !std::isfinite(k.cx()) || !std::isfinite(k.cy()) ||
      !(k.fx() > 0) || !(k.fy() > 0) || !std::isfinite(k.baseline()) || !(k.baseline() > 0)) {
    counter = "rejected.bad_intrinsics";
    why = "intrinsics are not finite, or fx, fy or the baseline are not > 0";
    return false;
  }
  if (!bus::valid_pose(m.sensor_pose())) {
    counter = "rejected.bad_sensor_pose";
    why = "sensor_pose is not finite or its quaternion is not unit";
    return false;
  }
  if (!std::isfinite(m.max_range()) || !(m.max_range() > 0)) {
    counter = "rejected.bad_max_range";
    why = "max_range = " + std::to_string(m.max_range());
    return false;
  }
  return true;
}

void StereoNode::process(const msg::StereoPair& m) {
  counters_.add("pairs");
  std::string why, counter;
  const auto refuse = [&](const std::string& c, const std::string& w) {
    counters_.add(c);
    core::log_warn("sensor/stereo view ", m.view_id(), " refused: ", w);
    status_.publish("running", "sensor/stereo view " + std::to_string(m.view_id()) + ": " + w);
  };
  if (!check(m, why, counter)) return refuse(counter, why);
  const auto t0 = std::chrono::steady_clock::now();
  const int w = static_cast<int>(m.width()), h = static_cast<int>(m.height());
  const stereo::Image left{w, h, std::vector<std::uint8_t>(m.left().begin(), m.left().end())};
  // The right image's own size is unknown to the message: a wrong byte count is a truncated or
  // missing image (the library names which), never a guess at another width.
  const stereo::Image right{m.right().empty() ? 0 : w, m.right().empty() ? 0 : h,
                            std::vector<std::uint8_t>(m.right().begin(), m.right().end())};
  stereo::StereoParams p = config_.params;
  p.baseline = m.intrinsics().baseline();
  p.max_range = std::min<double>(p.max_range, m.max_range());
  if (p.min_range >= p.max_range) p.min_range = 0.0;
  const stereo::Result r = stereo::disparity(left, right, p);
  if (!r.ok) return refuse(r.counter, r.error);
  const stereo::Intrinsics k{m.intrinsics().fx(), m.intrinsics().fy(), m.intrinsics().cx(),
                             m.intrinsics().cy()};
  const auto points = stereo::to_cloud(r.disparity, k, p);
  const Eigen::Isometry3d pose = bus::from_msg(m.sensor_pose());
  msg::DepthCloud cloud;
  cloud.header().stamp(bus::now_stamp());
  cloud.header().seq(++seq_);
  cloud.header().frame_id("world");
  cloud.view_id(m.view_id());
  cloud.sensor_pose(m.sensor_pose());
  cloud.max_range(static_cast<float>(p.max_range));
  std::vector<float> xyz;
  xyz.reserve(points.size() * 3);
  for (const auto& q : points) {
    const Eigen::Vector3d w3 = pose * q.cast<double>();
    xyz.insert(xyz.end(),
               {static_cast<float>(w3.x()), static_cast<float>(w3.y()), static_cast<float>(w3.z())});
  }
  cloud.xyz(std::move(xyz));
  if (cloud.xyz().empty()) {
    // Nothing matched (a blank wall, a lens cap): the map server refuses an empty cloud, so the
    // view is said here and counted.
    counters_.add("empty_clouds");
    core::log_warn("sensor/stereo view ", m.view_id(), ": no disparity in range, no cloud");
  } else {
    cloud_out_->write(cloud);
    counters_.add("clouds");
  }
  if (image_out_ && m.recognize()) {
    msg::CameraImage im;
    im.header() = cloud.header();
    im.header().seq(++seq_);
    im.view_id(m.view_id());
    im.sensor_pose(m.sensor_pose());
    im.intrinsics(m.intrinsics());
    im.width(m.width());
    im.height(m.height());
    im.encoding("mono8");
    im.left(m.left());
    std::vector<float> depth(static_cast<std::size_t>(w) * h, 0.0f);
    for (std::size_t i = 0; i < depth.size(); ++i) {
      const double d = r.disparity.value[i] / 16.0;
      if (d < 1.0) continue;
      const double z = stereo::depth_of(d, k, p);
      if (z >= p.min_range && z <= p.max_range) depth[i] = static_cast<float>(z);
    }
    im.depth(std::move(depth));
    image_out_->write(im);
    counters_.add("images");
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  {
    std::lock_guard<std::mutex> lock(last_mutex_);
    last_ = {{"view_id", m.view_id()},
             {"points", points.size()},
             {"valid_fraction", r.disparity.valid_fraction},
             {"row_error", r.row_error},
             {"ms", ms}};
  }
  core::log_info("view ", m.view_id(), ": ", points.size(), " points from the pair (",
                 static_cast<int>(std::lround(100 * r.disparity.valid_fraction)), " % matched) in ", ms,
                 " ms");
}

bus::Reply StereoNode::on_request(const std::string& op, const std::string&) {
  if (op == "stats") {
    nlohmann::json j = {{"counters", counters_.snapshot()}, {"config", config_.to_json()}};
    {
      std::lock_guard<std::mutex> lock(last_mutex_);
      j["last"] = last_;
    }
    return {0, "", j.dump()};
  }
  return {1, "unknown request '" + op + "' (stereo: stats)", ""};
}

}  // namespace vsearch::stereo_service
