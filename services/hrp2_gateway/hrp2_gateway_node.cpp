// hrp2_gateway node: next view -> checked goal, A* body path, timed motion, driver (see
// hrp2_gateway_node.hpp).
#include "hrp2_gateway_node.hpp"

#include "sim_driver.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/navigation/navigation.hpp"
#include "vsearch/robot/motion.hpp"

#include <cmath>

namespace vsearch::hrp2_gateway {

using namespace std::chrono_literals;

void GatewayConfig::validate() const {
  robot.validate();
  const std::string c = "hrp2_gateway";
  core::require(std::isfinite(free_radius) && free_radius >= 0 && free_radius <= 10, c, "free_radius", free_radius,
                "must be in [0, 10] metres");
  core::require(std::isfinite(motion_timeout_s) && motion_timeout_s >= 1 && motion_timeout_s <= 3600, c,
                "motion_timeout_s", motion_timeout_s, "must be in [1, 3600] s");
  core::require(std::isfinite(backoff_s) && backoff_s >= 0 && backoff_s <= 60, c, "backoff_s", backoff_s,
                "must be in [0, 60] s");
}

GatewayConfig GatewayConfig::from_json(const nlohmann::json& j) {
  GatewayConfig cfg;
  core::ConfigReader r(j, "hrp2_gateway");
  r.get("free_radius", cfg.free_radius);
  r.get("motion_timeout_s", cfg.motion_timeout_s);
  r.get("backoff_s", cfg.backoff_s);
  r.finish();
  return cfg;
}

nlohmann::json GatewayConfig::to_json() const {
  return {{"free_radius", free_radius}, {"motion_timeout_s", motion_timeout_s}, {"backoff_s", backoff_s}};
}

GatewayNode::GatewayNode(const GatewayConfig& config)
    : config_(config),
      participant_(bus::BusOptions::from(config.domain, "hrp2_gateway")),
      status_(participant_, "hrp2_gateway", counters_) {
  config_.validate();
  driver_ = std::make_unique<SimDriver>(participant_);
  reached_out_ = participant_.writer<msg::ViewReachedPubSubType>(bus::kViewReached);
  next_view_in_ = participant_.reader<msg::NextViewPubSubType>(bus::kNextView, [this](const msg::NextView& nv) {
    if (!queue_.push(nv)) counters_.add("rejected.queue_full");
  });
  grid_in_ = participant_.reader<msg::Grid2DPubSubType>(bus::kMapGrid2D, [this](const msg::Grid2D& g) {
    if (!queue_.push(g)) counters_.add("rejected.queue_full");
  });
  status_.track(*next_view_in_, bus::kNextView.name);
  status_.track(*grid_in_, bus::kMapGrid2D.name);
  status_.track(*reached_out_, bus::kViewReached.name);
  replier_ = std::make_unique<bus::Replier>(participant_, "hrp2_gateway",
                                            [this](const std::string& op, const std::string& b) { return on_request(op, b); });
  core::log_info("robot '", config_.robot.name, "': footprint ", 2 * config_.robot.half_length, " x ",
                 2 * config_.robot.half_width, " m + ", config_.robot.safety_margin, " m margin, walking ",
                 config_.robot.walking_speed, " m/s");
}

void GatewayNode::run() {
  status_.publish("starting");
  // The driver first: without the robot's state nothing can be planned.
  while (!core::stop_requested() && !driver_->wait_ready(200ms)) status_.tick("starting");
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id);
  while (!core::stop_requested()) {
    if (auto w = queue_.pop(50ms)) {
      try {
        std::visit([&](const auto& item) { handle(item); }, *w);
      } catch (const std::exception& e) {
        counters_.add("errors");
        core::log_error(e.what());
        status_.publish("running", e.what());
      }
    }
    status_.tick("running");
  }
  status_.publish("stopping");
}

void GatewayNode::handle(const msg::Grid2D& g) { bus::update_obstacle_grid(g, grid_, grid_version_, counters_); }

void GatewayNode::refuse(const msg::NextView& nv, const std::string& counter, const std::string& why) {
  counters_.add(counter);
  core::log_warn("next view of decision ", nv.decision_id(), " refused: ", why);
  msg::ViewReached r;
  r.header().stamp(bus::now_stamp());
  r.header().seq(++seq_);
  r.header().map_version(grid_version_);
  r.decision_id(nv.decision_id());
  r.reached(false);
  r.config(nv.config());
  r.refusal_reason(why);
  r.refusal_counter(counter);
  answer(r);
  status_.publish("running", why);
}

void GatewayNode::answer(const msg::ViewReached& r) {
  reached_out_->write(r);
  last_answer_ = r;
}

bool GatewayNode::answered_again(const msg::NextView& nv) {
  if (!last_answer_ || nv.decision_id() > last_answer_->decision_id()) return false;
  if (nv.decision_id() < last_answer_->decision_id()) {
    counters_.add("ignored.stale_next_view");
    return true;
  }
  counters_.add("next_views.answered_again");
  core::log_info("decision ", nv.decision_id(), " sent again: answered again");
  msg::ViewReached r = *last_answer_;
  r.header().stamp(bus::now_stamp());
  r.header().seq(++seq_);
  reached_out_->write(r);
  return true;
}

void GatewayNode::handle(const msg::NextView& nv) {
  if (answered_again(nv)) return;
  counters_.add("next_views");
  const auto& g = nv.config();
  const core::SensorConfiguration goal{g.x(), g.y(), g.pan(), g.tilt()};
  const auto st = driver_->state();
  if (!st) return refuse(nv, "rejected.no_robot_state", "no robot state from the driver");
  const auto& body = st->pose.body;
  for (double v : {goal.x, goal.y, goal.pan, goal.tilt})
    if (!std::isfinite(v))
      return refuse(nv, "rejected.nonfinite", "the next view (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) +
                                                  ", pan " + std::to_string(goal.pan) + ", tilt " +
                                                  std::to_string(goal.tilt) + ") is not finite");
  // A view where the robot stands needs no walk (and no map: the initial view).
  const bool walk = std::hypot(goal.x - body.x, goal.y - body.y) > 0.02;
  std::vector<Eigen::Vector2d> pts;
  double heading = body.yaw;
  if (walk) {
    if (!grid_) return refuse(nv, "rejected.no_map", "no 2D map yet");
    const auto& grid = *grid_;
    const double x1 = grid.origin_x + grid.width * grid.resolution, y1 = grid.origin_y + grid.height * grid.resolution;
    if (goal.x < grid.origin_x || goal.y < grid.origin_y || goal.x >= x1 || goal.y >= y1)
      return refuse(nv, "rejected.outside_map",
                    "goal (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) + ") is outside the map [" +
                        std::to_string(grid.origin_x) + ", " + std::to_string(x1) + "] x [" +
                        std::to_string(grid.origin_y) + ", " + std::to_string(y1) + "]");
    // A tilt beyond the head's limits can never be reached: refuse before planning.
    const robot::ViewGoal early = robot::view_goal(goal, body.yaw, config_.robot);
    if (!early.ok) return refuse(nv, early.counter, early.reason);
    auto blocked =
        navigation::inflate(grid, navigation::walking_footprint(config_.robot, config_.free_radius), body.x, body.y);
    // Where the body touched the world is an obstacle whatever the map says.
    navigation::block_contacts(grid, blocked, contacts_, config_.robot.footprint_radius() + config_.robot.safety_margin,
                               body.x, body.y);
    const auto path = navigation::astar(grid, blocked, body.x, body.y, goal.x, goal.y);
    if (!path)
      return refuse(nv, "rejected.unreachable",
                    "no path for the footprint from (" + std::to_string(body.x) + ", " + std::to_string(body.y) +
                        ") to (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) + ") on map version " +
                        std::to_string(grid_version_));
    // The walk ends at the goal itself (A* gives cell centres), facing along its last segment.
    pts = path->points;
    if (pts.size() >= 2) pts.back() = {goal.x, goal.y};
    for (std::size_t k = pts.size(); k >= 2; --k) {
      const Eigen::Vector2d d = pts[k - 1] - pts[k - 2];
      if (d.norm() > 1e-6) {
        heading = std::atan2(d.y(), d.x());
        break;
      }
    }
  }
  const robot::ViewGoal vg = robot::view_goal(goal, heading, config_.robot);
  if (!vg.ok) return refuse(nv, vg.counter, vg.reason);
  const robot::Trajectory t = robot::time_parametrise(st->pose, pts, vg.body_yaw, vg.head_pan, vg.head_tilt, config_.robot);
  // A driver that paces the motion in real time takes its duration; one in simulated time less.
  const auto timeout = std::chrono::milliseconds(static_cast<long>((t.duration() + config_.motion_timeout_s) * 1000));
  const DriverResult r = driver_->execute(t, true, timeout);
  msg::ViewReached out;
  out.header().stamp(bus::now_stamp());
  out.header().seq(++seq_);
  out.header().map_version(grid_version_);
  out.decision_id(nv.decision_id());
  if (!r.answered) return refuse(nv, "driver.no_answer", "the driver did not answer within " + std::to_string(timeout.count()) + " ms");
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    distance_ += r.distance;
    motion_time_ += r.duration;
    if (r.reached) {
      turning_ += t.turning();
      head_rotation_ += t.head_rotation();
    }
  }
  out.distance(r.distance);
  out.duration(r.duration);
  out.collision(r.collision);
  if (r.contact) {
    msg::Pose2D where;
    where.x(r.contact->x());
    where.y(r.contact->y());
    out.contact(where);
  }
  if (!r.reached) {
    counters_.add(r.collision ? "driver.collision" : "driver.stopped");
    core::log_error("decision ", nv.decision_id(), ": the driver stopped: ", r.reason);
    if (r.collision) {
      if (r.contact && r.contact->allFinite()) contacts_.push_back(*r.contact);
      back_off(t, r.duration);
    }
    out.reached(false);
    out.config(bus::to_msg(core::SensorConfiguration{r.stopped_at.x, r.stopped_at.y,
                                                     core::wrap_angle(r.stopped_at.yaw), st->pose.head_tilt}));
    out.refusal_reason(r.reason);
    out.refusal_counter(r.collision ? "driver.collision" : "driver.stopped");
    answer(out);
    status_.publish("running", r.reason);
    return;
  }
  counters_.add("views.reached");
  const auto& end = t.points.back().pose;
  const core::SensorConfiguration at{end.body.x, end.body.y, core::wrap_angle(end.body.yaw + end.head_pan), end.head_tilt};
  out.reached(true);
  out.config(bus::to_msg(at));
  out.view_id(r.view_id);
  answer(out);
  core::log_info("decision ", nv.decision_id(), ": view ", r.view_id, " at (", at.x, ", ", at.y, ", pan ", at.pan,
                 ", tilt ", at.tilt, "): walked ", r.distance, " m, turned ", t.turning(), " rad, head ",
                 t.head_rotation(), " rad in ", r.duration, " s");
}

// After a contact the robot retraces the last backoff_s of its motion: a turn on the spot there
// would sweep the body into what it touched, the way it came is free.
void GatewayNode::back_off(const robot::Trajectory& t, double stopped_at) {
  const double t0 = std::max(0.0, stopped_at - config_.backoff_s);
  if (!(stopped_at > t0)) return;
  robot::Trajectory back;
  const int n = std::max(1, static_cast<int>(std::ceil((stopped_at - t0) / 0.1)));
  for (int k = 0; k <= n; ++k) {
    const double tk = stopped_at - (stopped_at - t0) * k / n;
    back.points.push_back({stopped_at - tk, t.at(tk)});
  }
  const auto timeout = std::chrono::milliseconds(static_cast<long>((back.duration() + config_.motion_timeout_s) * 1000));
  const DriverResult r = driver_->execute(back, false, timeout);
  counters_.add(r.answered && r.reached ? "backed_off" : "back_off_failed");
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    distance_ += r.distance;
    motion_time_ += r.duration;
  }
  if (!r.answered || !r.reached)
    core::log_error("backing off after the contact failed: ", r.answered ? r.reason : std::string("no answer"));
  else
    core::log_warn("backed off ", r.distance, " m the way it came, to (", r.stopped_at.x, ", ", r.stopped_at.y, ")");
  if (r.answered && r.distance < 0.01) escape();
}

// Directions and lengths of the side-steps to try: straight away from the last contact first, far
// enough that a turn on the spot clears it (the footprint's radius and 5 cm), then the 7 others
// by their angle from it; without a known contact, backwards first, 15 cm, as before.
std::vector<std::pair<double, double>> GatewayNode::escape_steps(const robot::RobotPose& start) const {
  std::vector<std::pair<double, double>> out;
  if (!contacts_.empty()) {
    const Eigen::Vector2d away = Eigen::Vector2d(start.body.x, start.body.y) - contacts_.back();
    const double d = away.norm();
    if (d > 1e-6) {
      const double a0 = std::atan2(away.y(), away.x());
      const double len = std::clamp(config_.robot.footprint_radius() + 0.05 - d, 0.15, 0.4);
      for (int k : {0, 1, -1, 2, -2, 3, -3, 4}) out.push_back({a0 + k * M_PI / 4, len});
      return out;
    }
  }
  for (int k = 0; k < 8; ++k) out.push_back({start.body.yaw + M_PI + k * M_PI / 4, 0.15});  // backwards first
  return out;
}

// The contact came at the motion's very start (a turn on the spot sweeps a corner into a table):
// there is no way back to retrace. The robot side-steps, keeping its heading, in the first of 8
// directions that is free (escape_steps; HRP-2 walks sideways and backwards too).
void GatewayNode::escape() {
  const auto st = driver_->state();
  if (!st) return;
  const robot::RobotPose start = st->pose;
  for (const auto& [a, len] : escape_steps(start)) {
    robot::Trajectory step;
    const int n = 6;
    for (int i = 0; i <= n; ++i) {
      robot::RobotPose p = start;
      p.body.x += len * i / n * std::cos(a);
      p.body.y += len * i / n * std::sin(a);
      step.points.push_back({4.0 * len * i / n, p});
    }
    const auto timeout = std::chrono::milliseconds(static_cast<long>((step.duration() + config_.motion_timeout_s) * 1000));
    const DriverResult r = driver_->execute(step, false, timeout);
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      distance_ += r.distance;
      motion_time_ += r.duration;
    }
    if (r.answered && r.reached) {
      counters_.add("escaped");
      core::log_warn("escaped the contact: side-stepped ", len, " m towards ", std::lround((a - start.body.yaw) * 180 / M_PI),
                     " degrees off the heading, to (", r.stopped_at.x, ", ", r.stopped_at.y, ")");
      return;
    }
  }
  counters_.add("escape_failed");
  core::log_error("no side-step frees the robot from its contact");
}

bus::Reply GatewayNode::on_request(const std::string& op, const std::string&) {
  if (op == "stats") {
    nlohmann::json j;
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      j = {{"distance_m", distance_}, {"turning_rad", turning_}, {"head_rotation_rad", head_rotation_},
           {"motion_s", motion_time_}};
    }
    j["counters"] = counters_.snapshot();
    j["robot"] = config_.robot.to_json();
    return {0, "ok", j.dump()};
  }
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::hrp2_gateway
