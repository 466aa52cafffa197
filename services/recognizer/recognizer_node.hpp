// recognizer: takes each view's camera image (sensor/image: the left image, its depth, the
// intrinsics and the camera's pose), finds the object model in it (common/recognition:
// estimate_pose: SIFT, each feature positioned with the depth, ratio-test matching, RANSAC on a
// rigid transform) and publishes recognizer/detections: the object's pose in the world (its
// centre: the model face's pose carried half the object's size into it) with its likelihood and
// inliers, and the frustum the view covered, so that a view without a detection counts as a miss.
// Bad input (wrong image size or encoding, a depth of the wrong size, non-finite intrinsics or
// pose) is refused with the reason and counted; a pose that comes out non-finite is dropped and
// counted. Requests ("recognizer"): stats, load {path} (another model; a corrupt file is refused
// and the current model kept).
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/recognition/object_model.hpp"
#include "vsearch/recognition/pose.hpp"

#include <vsearch/msg/recognitionPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <mutex>

namespace vsearch::recognizer {

struct RecognizerConfig {
  std::string model;           // the object model file
  double rmin = 0.6, rmax = 2.5;  // the detector's range (detector_range): the frustum a miss covers (metres)
  double hfov_deg = 33.0, vfov_deg = 33.0;  // the camera's (robot description)
  int min_inliers = 12;
  double ratio = 0.75;
  int domain = -1;

  void validate() const;
  void apply_robot(const core::RobotDescription& robot);
  static RecognizerConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
};

class RecognizerNode {
 public:
  explicit RecognizerNode(const RecognizerConfig& config);
  void run();  // until core::stop_requested()

 private:
  void process(const msg::CameraImage& img);
  bool check(const msg::CameraImage& img, std::string& why, std::string& counter) const;
  bus::Reply on_request(const std::string& op, const std::string& body);

  RecognizerConfig config_;
  core::Counters counters_;
  std::mutex model_mutex_;
  recognition::ObjectModel model_;
  core::WorkQueue<msg::CameraImage> queue_{16};
  std::uint64_t seq_ = 0;
  nlohmann::json last_ = nlohmann::json::object();  // the last view's result (stats)
  std::mutex last_mutex_;
  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::DetectionsPubSubType>> detections_out_;
  std::unique_ptr<bus::Reader<msg::CameraImagePubSubType>> image_in_;
  std::unique_ptr<bus::Replier> replier_;
};

}  // namespace vsearch::recognizer
