// sim_plant: the simulated robot and its stereo head over DDS, one implementation of the HRP-2
// gateway's driver. Holds the robot's pose and head angles and takes robot commands: a
// time-parametrised trajectory (the gateway's) or a body path and head target that it times
// itself from the robot description's speeds. It plays the motion back, checking every pose
// (no more than 5 cm or 5 degrees apart) against the ground truth with the body's box: a
// collision stops the robot at the last free pose, is reported in the command's result and
// counted. It accounts distance walked, head rotation and the robot's clock: a motion takes its
// planned time, waiting for the computation takes its wall time; motions run as fast as the
// computation allows, or paced in real time (--realtime). On arrival it takes a view (the
// depth cloud with its sensor pose) if asked, and publishes the robot state. For a search it
// holds the target (a textured box added to the scene at a given placement: depth, collisions
// and images see it) and with each view publishes the left camera image (sensor/image: grey,
// twice the depth camera's resolution, the head's 640 x 480 cameras, with per-pixel depth) that
// the recognizer looks for it in. With --depth stereo it publishes each view's rectified pair
// instead (sensor/stereo), and the stereo service makes the cloud and the image. With a state directory it
// persists the robot after each command and view, and a restarted sim_plant goes on from there (the same
// pose, clock and view ids). Algorithms (scene, depth rendering, collision, motion timing) live in common/sim
// and common/robot.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/robot/motion.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/sim/target.hpp"

#include <optional>

#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>

#include <chrono>
#include <variant>

namespace vsearch::sim_plant {

struct SimPlantConfig {
  std::string scene_path;              // JSON scene or .bt truth
  core::RobotDescription robot;        // visual plane, camera, footprint, limits, speeds
  sim::DepthCameraParams camera;       // noise and seed; size, fov and range from robot
  bool realtime = false;               // pace motions in real time (demonstrations)
  double body_z_min = 0.05;            // the body's box starts this high above the floor (the floor is no collision)
  std::optional<sim::RobotStart> start;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds;  // --bounds: the scene restricted to it  // --start; default: sim::choose_start (a JSON scene's own)
  std::optional<sim::TargetPlacement> target;  // the search's target
  std::string target_texture;          // the image on its four vertical faces (any image file)
  bool images = false;                 // publish camera images (sensor/image) with each view
  // --depth stereo: each view's rectified pair (sensor/stereo, the right camera robot.baseline to
  // the left one's right), for the stereo service to make its cloud and image; no rendered cloud.
  bool stereo = false;
  int image_scale = 2;                 // camera image size = the depth camera's times this
  int domain = -1;                     // DDS domain (-1: $VSEARCH_DOMAIN_ID or 0)
  std::string state_dir;               // persisted robot (sim_plant.json): a restart keeps pose and clock
};

class SimPlantNode {
 public:
  // Throws std::runtime_error when the start puts the body in contact with the scene (a fresh
  // start, not one restored from --state-dir), naming what it meets.
  explicit SimPlantNode(const SimPlantConfig& config);
  void run();  // until core::stop_requested()

 private:
  using Clock = std::chrono::steady_clock;
  using Work = std::variant<msg::RobotCommand, msg::CaptureRequest>;
  void handle(const msg::RobotCommand& c);
  // The command's motion from the current pose, or a reason why it is refused (counter, why).
  // False (counter and why set) when (x, y) lies outside the scene's box.
  bool inside_scene(double x, double y, std::string& counter, std::string& why) const;
  bool trajectory_of(const msg::RobotCommand& c, robot::Trajectory& t, std::string& counter, std::string& why) const;
  void capture(std::uint64_t command_id, bool image = true);  // image false: a glance, the depth cloud alone
  void publish_state(bool moving = false);
  void publish_pair(const Eigen::Isometry3d& pose, std::uint64_t key, bool image);
  // The camera's height: the visual plane above the floor under the body (Scene::floor_at).
  double head_height() const;
  void advance_idle();  // the robot's clock runs at wall speed while it stands
  // The robot across a restart: pose, head, clock, distance, head rotation, collisions, the
  // last view id (so view ids never repeat), written after each command and view.
  void save_state() const;
  bool restore_state();

  SimPlantConfig config_;
  sim::Scene scene_;
  std::optional<std::uint32_t> target_solid_;
  sim::GreyTexture texture_;
  sim::ImageCameraParams image_params_;
  core::Counters counters_;
  core::WorkQueue<Work> queue_;
  robot::RobotPose pose_;
  double distance_ = 0, head_rotation_ = 0, sim_time_ = 0, motion_time_ = 0;
  Clock::time_point idle_since_ = Clock::now();
  std::uint64_t view_id_ = 0, seq_ = 0;
  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::RobotStatePubSubType>> state_out_;
  std::unique_ptr<bus::Writer<msg::DepthCloudPubSubType>> cloud_out_;
  std::unique_ptr<bus::Writer<msg::CameraImagePubSubType>> image_out_;
  std::unique_ptr<bus::Writer<msg::StereoPairPubSubType>> stereo_out_;
  std::unique_ptr<bus::Writer<msg::CommandResultPubSubType>> result_out_;
  std::unique_ptr<bus::Reader<msg::RobotCommandPubSubType>> command_in_;
  std::unique_ptr<bus::Reader<msg::CaptureRequestPubSubType>> capture_in_;
};

}  // namespace vsearch::sim_plant
