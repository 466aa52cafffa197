// The robot description from JSON (see robot_description.hpp).
#include "vsearch/core/robot_description.hpp"

#include "vsearch/core/config.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

namespace vsearch::core {

namespace {
constexpr double kDeg = M_PI / 180.0;

// A reader that insists on every key: a robot description is a whole robot.
class Strict {
 public:
  Strict(const nlohmann::json& j, std::string context) : j_(j), r_(j, context), context_(std::move(context)) {
    if (!j.is_object()) throw ConfigError(context_ + ": must be an object");
  }
  template <typename T>
  void get(const std::string& key, T& field) {
    if (!j_.contains(key)) throw ConfigError(context_ + ": missing key '" + key + "'");
    r_.get(key, field);
  }
  void deg(const std::string& key, double& field) {
    double d = 0;
    get(key, d);
    field = d * kDeg;
  }
  const nlohmann::json& child(const std::string& key) {
    if (!j_.contains(key)) throw ConfigError(context_ + ": missing key '" + key + "'");
    r_.child(key);
    return j_.at(key);
  }
  void finish() const { r_.finish(); }

 private:
  const nlohmann::json& j_;
  ConfigReader r_;
  std::string context_;
};
}  // namespace

double RobotDescription::footprint_radius() const { return std::hypot(half_length, half_width); }
double RobotDescription::footprint_area() const { return 4.0 * half_length * half_width; }

bool RobotDescription::head_within_limits(double pan, double tilt) const {
  constexpr double eps = 1e-9;
  return std::isfinite(pan) && std::isfinite(tilt) && pan >= pan_min - eps && pan <= pan_max + eps &&
         tilt >= tilt_min - eps && tilt <= tilt_max + eps;
}

std::string RobotDescription::head_limits_text() const {
  auto d = [](double r) { return std::to_string(static_cast<long>(std::lround(r / kDeg))); };
  return "pan [" + d(pan_min) + ", " + d(pan_max) + "], tilt [" + d(tilt_min) + ", " + d(tilt_max) + "] deg";
}

void RobotDescription::validate() const {
  const std::string c = "robot '" + name + "'";
  auto finite = [&](const char* field, double v, bool ok, const char* why) {
    require(std::isfinite(v) && ok, c, field, v, why);
  };
  finite("visual_plane_height", visual_plane_height, visual_plane_height > 0 && visual_plane_height <= 5,
         "must be in (0, 5] metres");
  finite("head.pan_min_deg", pan_min / kDeg, pan_min >= -M_PI && pan_min <= 0, "must be in [-180, 0]");
  finite("head.pan_max_deg", pan_max / kDeg, pan_max <= M_PI && pan_max >= 0, "must be in [0, 180]");
  finite("head.tilt_min_deg", tilt_min / kDeg, tilt_min >= -M_PI / 2 && tilt_min <= 0, "must be in [-90, 0]");
  finite("head.tilt_max_deg", tilt_max / kDeg, tilt_max <= M_PI / 2 && tilt_max >= 0, "must be in [0, 90]");
  finite("head.speed_deg_s", head_speed / kDeg, head_speed > 0, "must be > 0");
  finite("camera.hfov_deg", hfov / kDeg, hfov > 0 && hfov < M_PI, "must be in (0, 180)");
  finite("camera.vfov_deg", vfov / kDeg, vfov > 0 && vfov < M_PI, "must be in (0, 180)");
  require(image_width >= 8 && image_width <= 8192, c, "camera.width", image_width, "must be in 8..8192");
  require(image_height >= 8 && image_height <= 8192, c, "camera.height", image_height, "must be in 8..8192");
  finite("camera.max_range", max_range, max_range > 0 && max_range <= 100, "must be in (0, 100] metres");
  finite("camera.baseline", baseline, baseline > 0 && baseline <= 2, "must be in (0, 2] metres");
  finite("footprint.half_length", half_length, half_length > 0 && half_length <= 5, "must be in (0, 5] metres");
  finite("footprint.half_width", half_width, half_width > 0 && half_width <= 5, "must be in (0, 5] metres");
  finite("footprint.height", body_height, body_height > 0 && body_height <= 5, "must be in (0, 5] metres");
  finite("safety_margin", safety_margin, safety_margin >= 0 && safety_margin <= 2, "must be in [0, 2] metres");
  finite("walking.speed", walking_speed, walking_speed > 0 && walking_speed <= 10, "must be in (0, 10] m/s");
  finite("walking.turning_speed_deg_s", turning_speed / kDeg, turning_speed > 0, "must be > 0");
  finite("walking.step_max", step_max, step_max >= 0 && step_max <= 1, "must be in [0, 1] metres");
}

RobotDescription RobotDescription::from_json(const nlohmann::json& j) {
  RobotDescription d;
  Strict top(j, "robot");
  top.get("name", d.name);
  top.get("visual_plane_height", d.visual_plane_height);
  {
    Strict h(top.child("head"), "robot.head");
    h.deg("pan_min_deg", d.pan_min);
    h.deg("pan_max_deg", d.pan_max);
    h.deg("tilt_min_deg", d.tilt_min);
    h.deg("tilt_max_deg", d.tilt_max);
    h.deg("speed_deg_s", d.head_speed);
    h.finish();
  }
  {
    Strict cam(top.child("camera"), "robot.camera");
    cam.deg("hfov_deg", d.hfov);
    cam.deg("vfov_deg", d.vfov);
    cam.get("width", d.image_width);
    cam.get("height", d.image_height);
    cam.get("max_range", d.max_range);
    if (top.child("camera").contains("baseline")) cam.get("baseline", d.baseline);
    cam.finish();
  }
  {
    Strict f(top.child("footprint"), "robot.footprint");
    f.get("half_length", d.half_length);
    f.get("half_width", d.half_width);
    f.get("height", d.body_height);
    f.finish();
  }
  top.get("safety_margin", d.safety_margin);
  {
    Strict w(top.child("walking"), "robot.walking");
    w.get("speed", d.walking_speed);
    w.deg("turning_speed_deg_s", d.turning_speed);
    if (top.child("walking").contains("step_max")) w.get("step_max", d.step_max);
    w.finish();
  }
  top.finish();
  d.validate();
  return d;
}

RobotDescription RobotDescription::load(const std::string& path) {
  try {
    return from_json(read_json_file(path));
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

nlohmann::json RobotDescription::to_json() const {
  return {
      {"name", name},
      {"visual_plane_height", visual_plane_height},
      {"head",
       {{"pan_min_deg", pan_min / kDeg},
        {"pan_max_deg", pan_max / kDeg},
        {"tilt_min_deg", tilt_min / kDeg},
        {"tilt_max_deg", tilt_max / kDeg},
        {"speed_deg_s", head_speed / kDeg}}},
      {"camera",
       {{"hfov_deg", hfov / kDeg},
        {"vfov_deg", vfov / kDeg},
        {"width", image_width},
        {"height", image_height},
        {"max_range", max_range},
        {"baseline", baseline}}},
      {"footprint", {{"half_length", half_length}, {"half_width", half_width}, {"height", body_height}}},
      {"safety_margin", safety_margin},
      {"walking",
       {{"speed", walking_speed}, {"turning_speed_deg_s", turning_speed / kDeg}, {"step_max", step_max}}}};
}

}  // namespace vsearch::core
