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

#include <algorithm>
#include <cmath>
#include <tuple>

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
  core::require(glances_max >= 0 && glances_max <= 100, c, "glances_max", glances_max, "must be in [0, 100]");
  core::require(std::isfinite(glance_wait_s) && glance_wait_s >= 0 && glance_wait_s <= 60, c, "glance_wait_s",
                glance_wait_s, "must be in [0, 60] s");
  core::require(std::isfinite(clear_margin) && clear_margin >= 0 && clear_margin <= 1, c, "clear_margin", clear_margin,
                "must be in [0, 1] m");
}

GatewayConfig GatewayConfig::from_json(const nlohmann::json& j) {
  GatewayConfig cfg;
  core::ConfigReader r(j, "hrp2_gateway");
  r.get("free_radius", cfg.free_radius);
  r.get("motion_timeout_s", cfg.motion_timeout_s);
  r.get("backoff_s", cfg.backoff_s);
  r.get("glances_max", cfg.glances_max);
  r.get("check_way", cfg.check_way);
  r.get("glance_wait_s", cfg.glance_wait_s);
  r.get("clear_margin", cfg.clear_margin);
  r.finish();
  return cfg;
}

nlohmann::json GatewayConfig::to_json() const {
  return {{"free_radius", free_radius}, {"motion_timeout_s", motion_timeout_s}, {"backoff_s", backoff_s}, {"glances_max", glances_max}, {"check_way", check_way},
          {"glance_wait_s", glance_wait_s}, {"clear_margin", clear_margin}};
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
    while (!deferred_.empty()) {
      const msg::NextView nv = deferred_.front();
      deferred_.pop_front();
      handle(nv);
    }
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

void GatewayNode::refuse(const msg::NextView& nv, const std::string& counter, const std::string& why,
                         const std::optional<Eigen::Vector2d>& where) {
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
  if (where && where->allFinite()) {
    msg::Pose2D at;
    at.x(where->x());
    at.y(where->y());
    r.contact(at);
  }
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
  }
  // Plan, check that the body's way covers only floor seen free (or where the body has been), and
  // look at what it does not cover so (a glance: the head only, a view for the map) until it
  // does, at most glances_max times; a way that stays unseen is refused.
  robot::Trajectory t;
  bool turned_to_look = false;
  for (int glances = 0;; ++glances) {
    const auto now = driver_->state();
    if (!now) return refuse(nv, "rejected.no_robot_state", "no robot state from the driver");
    const auto& from = now->pose.body;
    // The glances from where the robot stands (they count until it walks).
    if (std::hypot(from.x - looked_from_.x(), from.y - looked_from_.y()) > 0.02) {
      looked_.clear();
      unseen_refused_.clear();
      looked_from_ = {from.x, from.y};
    }
    // Where the robot starts (it has not walked yet) it can turn on the spot: the launcher checks
    // that the body touches nothing there at any yaw (a real robot's operator places it so).
    if (now->distance_walked == 0 && trail_.empty())
      for (int k = 0; k < 72; ++k) trail_.emplace_back(from.x, from.y, k * M_PI / 36);
    auto& looked = looked_;
    std::vector<Eigen::Vector2d> pts;
    double heading = from.yaw;
    if (walk) {
      const auto& grid = *grid_;
      // Where the body touched the world is an obstacle whatever the map says; so is, from here and
      // where a way round it exists, a cell a way was refused on (the same shortest way would cross
      // it again, goal after goal).
      auto plan = [&](const std::vector<Eigen::Vector2d>& avoid) {
        auto p = navigation::astar(
            grid,
            navigation::walk_mask(grid, config_.robot, config_.free_radius, false, avoid, from.x, from.y),
            from.x, from.y, goal.x, goal.y);
        // No way on floor seen free: the way over floor not seen yet (obstacles inflated, unknown
        // walkable), to be looked at before it is walked (the check of the way below).
        if (!p && config_.check_way && navigation::way_checkable(grid.resolution))
          p = navigation::astar(
              grid,
              navigation::walk_mask(grid, config_.robot, config_.free_radius, true, avoid, from.x, from.y),
              from.x, from.y, goal.x, goal.y);
        return p;
      };
      std::optional<navigation::Path> path;
      if (!unseen_refused_.empty()) {
        std::vector<Eigen::Vector2d> avoid = contacts_;
        avoid.insert(avoid.end(), unseen_refused_.begin(), unseen_refused_.end());
        path = plan(avoid);
        if (path) counters_.add("walks.round_refused_cells");
      }
      if (!path) path = plan(contacts_);
      if (!path) {
        // The nearest obstacle cells say why.
        std::vector<std::pair<double, Eigen::Vector2d>> near;
        for (int cy = 0; cy < grid.height; ++cy)
          for (int cx = 0; cx < grid.width; ++cx)
            if (grid.at(cx, cy) == world::Cell2D::kOccupied) {
              const Eigen::Vector2d c(grid.origin_x + (cx + 0.5) * grid.resolution, grid.origin_y + (cy + 0.5) * grid.resolution);
              near.push_back({std::hypot(c.x() - from.x, c.y() - from.y), c});
            }
        std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        std::string obstacles;
        for (std::size_t k = 0; k < std::min<std::size_t>(4, near.size()); ++k)
          obstacles += (k ? ", (" : " (") + std::to_string(near[k].second.x()) + ", " + std::to_string(near[k].second.y()) + ")";
        return refuse(nv, "rejected.unreachable",
                      "no path for the footprint from (" + std::to_string(from.x) + ", " + std::to_string(from.y) +
                          ") to (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) + ") on map version " +
                          std::to_string(grid_version_) + "; the nearest obstacle cells:" + (near.empty() ? " none" : obstacles));
      }
      // The walk starts where the body stands and ends at the goal itself (not at their cells'
      // centres), facing along its last segment.
      pts = navigation::walk_points(*path, {from.x, from.y}, {goal.x, goal.y});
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
    t = robot::time_parametrise(now->pose, pts, vg.body_yaw, vg.head_pan, vg.head_tilt, config_.robot);
    // Only a body that moves (walks or turns) can touch anything; before any map only where it
    // starts (a turn there is clear: see below).
    if ((!walk && t.turning() < 1e-9) || !config_.check_way || !grid_ || !navigation::way_checkable(grid_->resolution)) break;
    auto way = check_way(t, from);
    if (way.clear) break;
    // The other gait: no turn on the way (sideways or backwards where the path goes so), one turn
    // at the goal.
    const robot::ViewGoal hold_vg = robot::view_goal(goal, from.yaw, config_.robot);
    if (hold_vg.ok) {
      const auto hold = robot::time_parametrise(now->pose, pts, hold_vg.body_yaw, hold_vg.head_pan, hold_vg.head_tilt,
                                                config_.robot, robot::Gait::kHoldYaw);
      auto hold_way = check_way(hold, from);
      if (hold_way.clear) {
        counters_.add("walks.holding_yaw");
        t = hold;
        break;
      }
      // The one to look at: fewest occupied cells, then fewest the head cannot see, then fewest in all.
      auto rank = [&](const navigation::SweptCheck& w) {
        return std::make_tuple(w.occupied_cells, out_of_sight(w, now->pose), w.unknown_cells);
      };
      if (rank(hold_way) < rank(way)) {
        way = std::move(hold_way);
        t = hold;
      }
    }
    const auto target = glance_target(way, now->pose, looked);
    // What the head cannot see from here (behind the body) it may see once the body faces the
    // way: the turn to the first segment's heading, when that turn alone is clear.
    if (!target && way.occupied_cells == 0 && !turned_to_look && glances < config_.glances_max) {
      turned_to_look = true;
      std::size_t k = 0;
      while (k < pts.size() && std::hypot(pts[k].x() - from.x, pts[k].y() - from.y) < 0.01) ++k;
      if (k < pts.size()) {
        const double face = std::atan2(pts[k].y() - from.y, pts[k].x() - from.x);
        const auto turn = robot::time_parametrise(now->pose, {}, face, now->pose.head_pan, now->pose.head_tilt, config_.robot);
        if (turn.turning() > 1e-9 && check_way(turn, from).clear) {
          const auto timeout =
              std::chrono::milliseconds(static_cast<long>((turn.duration() + config_.motion_timeout_s) * 1000));
          const DriverResult tr = driver_->execute(turn, Capture::kNone, timeout);
          {
            std::lock_guard<std::mutex> lock(stats_mutex_);
            motion_time_ += tr.duration;
            if (tr.reached) turning_ += turn.turning();
          }
          if (tr.answered && tr.reached) {
            remember_way(turn);
            counters_.add("turns_to_look");
            core::log_info("turned to face the way (yaw ", face, ") to look at it");
            continue;
          }
          return refuse(nv, tr.collision ? "driver.collision" : "driver.stopped", "the turn to look at the way failed: " + tr.reason);
        }
      }
    }
    if (way.occupied_cells > 0 || !target || glances >= config_.glances_max) {
      const auto& c = way.cells.front().centre;
      if (walk) unseen_refused_.emplace_back(c.x(), c.y());
      return refuse(nv, "rejected.unseen_way",
                    "the body's way to (" + std::to_string(goal.x) + ", " + std::to_string(goal.y) + ") covers " +
                        std::to_string(way.unknown_cells) + " cells not seen free and " +
                        std::to_string(way.occupied_cells) + " occupied, first at (" + std::to_string(c.x()) + ", " +
                        std::to_string(c.y()) + "), after " + std::to_string(glances) + " glances",
                    Eigen::Vector2d(c.x(), c.y()));
    }
    if (!glance(*target, now->pose)) return refuse(nv, "rejected.glance_failed", "a glance at the way failed");
    looked.push_back(*target);
  }
  // A driver that paces the motion in real time takes its duration; one in simulated time less.
  const auto timeout = std::chrono::milliseconds(static_cast<long>((t.duration() + config_.motion_timeout_s) * 1000));
  const DriverResult r = driver_->execute(t, Capture::kView, timeout);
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
      if (r.contact && r.contact->allFinite()) {
        contacts_.push_back(*r.contact);
        if (grid_) {  // what the map said there (F free, S seen, ? unknown, # occupied), 5 x 5 cells, north up
          std::string cells;
          const auto& g = *grid_;
          const double res = g.resolution;
          const int cx = static_cast<int>(std::floor(r.contact->x() / res) - std::lround(g.origin_x / res));
          const int cy = static_cast<int>(std::floor(r.contact->y() / res) - std::lround(g.origin_y / res));
          for (int y = cy + 2; y >= cy - 2; --y) {
            for (int x = cx - 2; x <= cx + 2; ++x) cells += "F#?S"[std::min<int>(3, static_cast<int>(g.at(x, y)))];
            if (y > cy - 2) cells += '/';
          }
          core::log_error("the map (version ", grid_version_, ") around the contact: ", cells);
        }
      }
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
  remember_way(t);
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

// Where the body has been without a contact is free whatever the map says (the body was there):
// the poses of each motion walked to its end, 5 cm / 5 degrees apart, the last 20,000.
void GatewayNode::remember_way(const robot::Trajectory& t) {
  for (const auto& p : t.samples(0.05, 5.0 * M_PI / 180.0)) trail_.emplace_back(p.body.x, p.body.y, p.body.yaw);
  if (trail_.size() > 20000) trail_.erase(trail_.begin(), trail_.end() - 20000);
}

navigation::SweptCheck GatewayNode::check_way(const robot::Trajectory& t, const robot::BodyPose& from) const {
  std::vector<Eigen::Vector3d> poses;
  for (const auto& p : t.samples(0.05, 5.0 * M_PI / 180.0)) poses.emplace_back(p.body.x, p.body.y, p.body.yaw);
  std::vector<Eigen::Vector3d> clear = trail_;
  clear.emplace_back(from.x, from.y, from.yaw);
  return navigation::check_swept(*grid_, poses, {config_.robot.half_length, config_.robot.half_width, config_.clear_margin},
                                 clear);
}

// The cells of the way not seen free that the head cannot look at from where the robot stands.
std::size_t GatewayNode::out_of_sight(const navigation::SweptCheck& way, const robot::RobotPose& at) const {
  const auto& r = config_.robot;
  std::size_t n = 0;
  for (const auto& c : way.cells) {
    const double bearing = core::wrap_angle(std::atan2(c.centre.y() - at.body.y, c.centre.x() - at.body.x) - at.body.yaw);
    n += c.state == world::Cell2D::kUnknown && (bearing < r.pan_min - r.hfov / 2 || bearing > r.pan_max + r.hfov / 2);
  }
  return n;
}

// Where to glance at the way: of the cells of the way not seen free that the head can look at
// from where the robot stands (within the pan limits and half the field of view), the line of
// sight (world azimuth) that has the most of them within 40 % of the field of view, the nearest
// of those; directions looked at three times already (three tilts) are not taken again.
std::optional<GatewayNode::Glance> GatewayNode::glance_target(const navigation::SweptCheck& way, const robot::RobotPose& at,
                                                              const std::vector<Glance>& looked) const {
  const auto& r = config_.robot;
  struct Seen {
    double azimuth, distance;
  };
  std::vector<Seen> cells;
  for (const auto& c : way.cells) {
    if (c.state != world::Cell2D::kUnknown) continue;
    const double az = std::atan2(c.centre.y() - at.body.y, c.centre.x() - at.body.x);
    const double bearing = core::wrap_angle(az - at.body.yaw);
    if (bearing < r.pan_min - r.hfov / 2 || bearing > r.pan_max + r.hfov / 2) continue;
    int tries = 0;
    for (const auto& l : looked) tries += std::abs(core::wrap_angle(l.azimuth - az)) < 0.4 * r.hfov;
    if (tries >= 3) continue;
    cells.push_back({az, std::hypot(c.centre.x() - at.body.x, c.centre.y() - at.body.y)});
  }
  std::optional<Glance> best;
  std::size_t best_n = 0;
  for (const auto& c : cells) {
    const double az = core::wrap_angle(at.body.yaw + std::clamp(core::wrap_angle(c.azimuth - at.body.yaw), r.pan_min, r.pan_max));
    std::size_t n = 0;
    double nearest = c.distance;
    for (const auto& o : cells)
      if (std::abs(core::wrap_angle(o.azimuth - az)) < 0.4 * r.hfov) {
        ++n;
        nearest = std::min(nearest, o.distance);
      }
    if (n > best_n) {
      best_n = n;
      int k = 0;
      const double d = std::max(0.05, nearest - 0.5 * (grid_ ? grid_->resolution : 0.05));
      double lowest = std::atan2(r.visual_plane_height, d) + 2.0 * M_PI / 180.0;  // depression of the view's lower edge
      for (const auto& l : looked)
        if (std::abs(core::wrap_angle(l.azimuth - az)) < 0.4 * r.hfov) {
          if (k == 0) lowest = l.lowest;
          ++k;
        }
      best = Glance{az, nearest, k, lowest};
    }
  }
  return best;
}

// A glance along the azimuth: the head turned there, the lowest edge of the view at the nearest
// cell's foot, then one field of view higher at each further glance that way (a column near the
// body is seen in slices); the view goes to the map server as any other, and the gateway waits
// for the 2D map it makes (glance_wait_s).
bool GatewayNode::glance(const Glance& g, const robot::RobotPose& at) {
  const auto& r = config_.robot;
  const double tilt = std::clamp(-(g.lowest - r.vfov / 2) + 0.9 * g.stage * r.vfov, r.tilt_min, r.tilt_max);
  const double pan = std::clamp(core::wrap_angle(g.azimuth - at.body.yaw), r.pan_min, r.pan_max);
  const robot::Trajectory look = robot::time_parametrise(at, {}, at.body.yaw, pan, tilt, r);
  const auto timeout = std::chrono::milliseconds(static_cast<long>((look.duration() + config_.motion_timeout_s) * 1000));
  const std::uint64_t before = grid_version_;
  const DriverResult res = driver_->execute(look, Capture::kGlance, timeout);
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    motion_time_ += res.duration;
    if (res.reached) head_rotation_ += look.head_rotation();
    if (res.reached) ++glances_;
  }
  if (!res.answered || !res.reached) {
    core::log_warn("a glance towards azimuth ", g.azimuth, " failed: ", res.answered ? res.reason : "no answer");
    return false;
  }
  counters_.add("glances");
  core::log_info("glance ", g.stage + 1, " towards azimuth ", g.azimuth, " (nearest cell ", g.distance, " m): view ",
                 res.view_id, ", pan ", pan, ", tilt ", tilt);
  // The 2D map with that view: the work queue's grids until a newer version comes; next views
  // that come meanwhile wait their turn.
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(config_.glance_wait_s * 1000));
  while (grid_version_ <= before && std::chrono::steady_clock::now() < until && !core::stop_requested()) {
    auto w = queue_.pop(50ms);
    if (!w) continue;
    if (auto* g = std::get_if<msg::Grid2D>(&*w)) handle(*g);
    else deferred_.push_back(std::get<msg::NextView>(*w));
  }
  if (grid_version_ <= before) counters_.add("glances.no_map");
  return true;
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
  const DriverResult r = driver_->execute(back, Capture::kNone, timeout);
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
    const DriverResult r = driver_->execute(step, Capture::kNone, timeout);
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
           {"motion_s", motion_time_}, {"glances", glances_}};
    }
    j["counters"] = counters_.snapshot();
    j["robot"] = config_.robot.to_json();
    return {0, "ok", j.dump()};
  }
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::hrp2_gateway
