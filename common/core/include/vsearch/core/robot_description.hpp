// The robot description: every constant of the robot that a service needs (the visual plane,
// the head's limits and speed, the camera, the walking footprint and safety margin, walking and
// turning speeds), read from one JSON file (deploy/robots/hrp2.json is the HRP-2 of the paper).
// Angles are degrees in the file and radians here. Services take it with --robot FILE.
//
//   {"name": "HRP-2",
//    "visual_plane_height": 1.4,
//    "head": {"pan_min_deg": -90, "pan_max_deg": 90, "tilt_min_deg": -90, "tilt_max_deg": 90,
//             "speed_deg_s": 60},
//    "camera": {"hfov_deg": 33, "vfov_deg": 33, "width": 320, "height": 240, "max_range": 6,
//               "baseline": 0.14},
//    "footprint": {"half_length": 0.30, "half_width": 0.25, "height": 1.55},
//    "safety_margin": 0.10,
//    "walking": {"speed": 0.25, "turning_speed_deg_s": 30, "step_max": 0.10}}
//
// Every key is required (a description is a whole robot) but walking.step_max (default 0.10 m)
// and camera.baseline (default 0.14 m), for descriptions written before them; a missing or unknown key, a
// wrong type, a non-finite or out-of-range value throws core::ConfigError naming the key.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <cmath>

#include <string>

namespace vsearch::core {

struct RobotDescription {
  std::string name = "HRP-2";
  double visual_plane_height = 1.4;  // metres: the cameras' height (paper §II-C)
  // head, relative to the body, radians
  double pan_min = -M_PI / 2, pan_max = M_PI / 2;
  double tilt_min = -M_PI / 2, tilt_max = M_PI / 2;
  double head_speed = M_PI / 3;  // rad/s, pan and tilt alike
  // camera (the stereo head's left camera, whose depth the map uses)
  double hfov = 33.0 * M_PI / 180, vfov = 33.0 * M_PI / 180;  // radians
  int image_width = 320, image_height = 240;
  double max_range = 6.0;  // metres of usable stereo depth
  // The stereo head: the right camera this far along the left one's x axis (rectified: the same
  // intrinsics, rows aligned); HRP-2's head cameras were about 0.14 m apart.
  double baseline = 0.14;
  // walking bounding box about the body's centre (x forward), its height, and the margin kept
  // from obstacles
  double half_length = 0.30, half_width = 0.25, body_height = 1.55;
  double safety_margin = 0.10;
  double walking_speed = 0.25;           // m/s
  double turning_speed = M_PI / 6;       // rad/s, turning on the spot
  // The highest floor step (metres, between neighbouring cells of the ground model) the robot
  // walks over; higher steps are obstacles (world_model/ground.hpp).
  double step_max = 0.10;

  // The footprint's circumscribed radius: hypot(half_length, half_width).
  double footprint_radius() const;
  // The footprint's area, 4 half_length half_width: a raised patch of floor smaller than this is no
  // floor to stand on (world::GroundParams::body_area).
  double footprint_area() const;
  // True when (pan, tilt), relative to the body, is within the head's limits.
  bool head_within_limits(double pan, double tilt) const;
  // "pan [-90, 90], tilt [-90, 90] deg": for messages that refuse a head target.
  std::string head_limits_text() const;

  void validate() const;
  static RobotDescription from_json(const nlohmann::json& j);
  static RobotDescription load(const std::string& path);  // ConfigError names the file
  nlohmann::json to_json() const;
};

}  // namespace vsearch::core
