// stereo: the stereo head's depth as a service (issue 18). Takes each view's rectified pair
// (sensor/stereo: the left and right images, the intrinsics, the baseline, the left camera's
// pose), computes its disparity (common/stereo: StereoSGBM) and publishes the view's cloud on
// sensor/cloud (world frame, the map server's validity rules: no point where the disparity is
// invalid or its depth out of [min_range, max_range]), and, for a view the recognizer must see
// (the pair's recognize flag, with --images), its left image with the depth from the pair on
// sensor/image. Bad input (images of two sizes or truncated, a missing right image, an
// unrectified pair, a bad encoding, intrinsics or pose) is refused with the reason and counted;
// the next pair is processed. Its parameters: common/stereo's StereoParams (--config; the
// baseline comes with each pair). Requests ("stereo"): stats.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/stereo/stereo.hpp"

#include <vsearch/msg/sensingPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <mutex>

namespace vsearch::stereo_service {

struct StereoConfig {
  stereo::StereoParams params;
  bool images = false;  // publish the left image with the pair's depth for views to recognise in
  int domain = -1;

  void validate() const { params.validate(); }
  static StereoConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
};

class StereoNode {
 public:
  explicit StereoNode(const StereoConfig& config);
  void run();  // until core::stop_requested()

 private:
  void process(const msg::StereoPair& pair);
  bool check(const msg::StereoPair& pair, std::string& why, std::string& counter) const;
  bus::Reply on_request(const std::string& op, const std::string& body);

  StereoConfig config_;
  core::Counters counters_;
  core::WorkQueue<msg::StereoPair> queue_{8};
  std::uint64_t seq_ = 0;
  nlohmann::json last_ = nlohmann::json::object();  // the last pair's result (stats)
  std::mutex last_mutex_;
  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::DepthCloudPubSubType>> cloud_out_;
  std::unique_ptr<bus::Writer<msg::CameraImagePubSubType>> image_out_;
  std::unique_ptr<bus::Reader<msg::StereoPairPubSubType>> pair_in_;
  std::unique_ptr<bus::Replier> replier_;
};

}  // namespace vsearch::stereo_service
