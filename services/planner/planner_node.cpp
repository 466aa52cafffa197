// planner node: candidate examination, rating jobs over the workers, the decision (see planner_node.hpp).
#include "planner_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_json.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/convert_robot.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/planning/tour.hpp"
#include "vsearch/planning/ways.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace vsearch::planner {

using namespace std::chrono_literals;

namespace {
double ms_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

void PlannerConfig::validate() const {
  const std::string c = "planner";
  core::require(max_candidates >= 1 && max_candidates <= 100000, c, "max_candidates",
                static_cast<double>(max_candidates), "must be in 1..100000");
  core::require(max_distance > 0, c, "max_distance", max_distance, "must be > 0 metres");
  core::require(batch_size >= 1 && batch_size <= 10000, c, "batch_size", static_cast<double>(batch_size),
                "must be in 1..10000");
  for (auto [name, v] : {std::pair{"heartbeat_timeout_ms", heartbeat_timeout_ms}, {"job_deadline_ms", job_deadline_ms},
                         {"decision_deadline_ms", decision_deadline_ms}})
    core::require(std::isfinite(v) && v >= 10 && v <= 600000, c, name, v, "must be in [10, 600000] ms");
  for (auto [name, v] : {std::pair{"lambda_dp", lambda_dp}, {"lambda_ni", lambda_ni}, {"lambda_mc", lambda_mc},
                         {"alpha_avg", alpha_avg}, {"alpha_err", alpha_err}, {"alpha_nf", alpha_nf},
                         {"alpha_p", alpha_p}, {"alpha_t", alpha_t}})
    core::require(std::isfinite(v) && v >= 0, c, name, v, "must be finite and >= 0");
  core::require(std::isfinite(resend_after_s) && resend_after_s >= 1 && resend_after_s <= 3600, c, "resend_after_s",
                resend_after_s, "must be in [1, 3600] s");
  for (auto [name, v] : {std::pair{"free_radius", free_radius}})
    core::require(std::isfinite(v) && v >= 0 && v <= 10, c, name, v, "must be in [0, 10] metres");
  core::require(std::isfinite(initial_tilt_deg) && std::abs(initial_tilt_deg) <= 90, c, "initial_tilt_deg",
                initial_tilt_deg, "must be in [-90, 90]");
  core::require(max_nothing_new >= 1 && max_nothing_new <= 1000, c, "max_nothing_new", max_nothing_new, "must be in 1..1000");
  core::require(std::isfinite(repeat_distance) && repeat_distance >= 0 && repeat_distance <= 10, c, "repeat_distance",
                repeat_distance, "must be in [0, 10] metres");
  core::require(std::isfinite(repeat_angle_deg) && repeat_angle_deg >= 0 && repeat_angle_deg <= 180, c,
                "repeat_angle_deg", repeat_angle_deg, "must be in [0, 180]");
  core::require(oracle_target.empty() || oracle_target.size() == 3, c, "oracle_target",
                static_cast<double>(oracle_target.size()), "must be [x, y, z]");
  try {
    (void)planning::make_strategy(strategy, strategy_params());
  } catch (const std::invalid_argument& e) {
    core::require(false, c, "strategy", 0, e.what());
  }
  for (auto [name, v] : {std::pair{"lambda_dp_wide", lambda_dp_wide}, {"lambda_ni_deep", lambda_ni_deep},
                         {"lambda_dp_deep", lambda_dp_deep}})
    core::require(std::isfinite(v) && v >= 0, c, name, v, "must be finite and >= 0");
  core::require(std::isfinite(cost_length_m) && cost_length_m >= 0 && cost_length_m <= 1e6, c, "cost_length_m",
                cost_length_m, "must be in [0, 1e6] metres");
  core::require(tour_stops >= 0 && tour_stops <= static_cast<int>(planning::kMaxStops), c, "tour_stops",
                tour_stops, "must be in 0.." + std::to_string(planning::kMaxStops));
  core::require(std::isfinite(tour_spacing_m) && tour_spacing_m >= 0, c, "tour_spacing_m", tour_spacing_m,
                "must be finite and >= 0 metres");
  core::require(tour_min_fraction >= 0 && tour_min_fraction <= 1, c, "tour_min_fraction", tour_min_fraction,
                "must be in [0, 1]");
  core::require(std::isfinite(look_ahead_m) && look_ahead_m > 0 && look_ahead_m <= 20, c, "look_ahead_m", look_ahead_m,
                "must be in (0, 20] metres");
  core::require(std::isfinite(look_first_gain) && look_first_gain >= 1, c, "look_first_gain", look_first_gain,
                "must be finite and >= 1");
  core::require(std::isfinite(look_first_tilt_deg) && std::abs(look_first_tilt_deg) <= 90, c, "look_first_tilt_deg",
                look_first_tilt_deg, "must be in [-90, 90]");
  core::require(found_confidence > 0 && found_confidence <= 1, c, "found_confidence", found_confidence, "must be in (0, 1]");
  core::require(place_views >= 0 && place_views <= 16, c, "place_views", place_views, "must be in 0..16");
  core::require(place_bearings >= 1 && place_bearings <= 64, c, "place_bearings", place_bearings, "must be in 1..64");
  core::require(std::isfinite(place_concentration) && place_concentration >= 0, c, "place_concentration",
                place_concentration, "must be finite and >= 0");
  core::require(std::isfinite(detector_rmin) && detector_rmin >= 0, c, "detector_rmin", detector_rmin,
                "must be finite and >= 0 metres");
  core::require(std::isfinite(detector_r0) && detector_r0 > detector_rmin, c, "detector_r0", detector_r0,
                "must be finite and > detector_rmin");
  core::require(detector_elevation_full >= 0 && detector_elevation_full <= M_PI / 2 + 1e-12, c,
                "detector_elevation_full", detector_elevation_full, "must be in [0, pi/2] radians");
  core::require(max_refusals >= 1 && max_refusals <= 10000, c, "max_refusals", max_refusals, "must be in 1..10000");
  core::require(std::isfinite(view_timeout_s) && view_timeout_s >= 1 && view_timeout_s <= 36000, c, "view_timeout_s",
                view_timeout_s, "must be in [1, 36000] s");
  core::require(
      std::isfinite(view_data_timeout_s) && view_data_timeout_s >= 0.5 && view_data_timeout_s <= 36000, c,
      "view_data_timeout_s", view_data_timeout_s, "must be in [0.5, 36000] s");
}

PlannerConfig PlannerConfig::from_json(const nlohmann::json& j) {
  PlannerConfig cfg;
  core::ConfigReader r(j, "planner");
  r.get("max_candidates", cfg.max_candidates);
  r.get("max_distance", cfg.max_distance);
  r.get("batch_size", cfg.batch_size);
  r.get("heartbeat_timeout_ms", cfg.heartbeat_timeout_ms);
  r.get("job_deadline_ms", cfg.job_deadline_ms);
  r.get("decision_deadline_ms", cfg.decision_deadline_ms);
  r.get("lambda_dp", cfg.lambda_dp);
  r.get("lambda_ni", cfg.lambda_ni);
  r.get("lambda_mc", cfg.lambda_mc);
  r.get("alpha_avg", cfg.alpha_avg);
  r.get("alpha_err", cfg.alpha_err);
  r.get("alpha_nf", cfg.alpha_nf);
  r.get("alpha_p", cfg.alpha_p);
  r.get("alpha_t", cfg.alpha_t);
  r.get("free_radius", cfg.free_radius);
  r.get("mc_in_cells", cfg.mc_in_cells);
  r.get("initial_tilt_deg", cfg.initial_tilt_deg);
  r.get("min_revealed", cfg.min_revealed);
  r.get("max_nothing_new", cfg.max_nothing_new);
  r.get("min_expected_voxels", cfg.min_expected_voxels);
  r.get("repeat_distance", cfg.repeat_distance);
  r.get("repeat_angle_deg", cfg.repeat_angle_deg);
  r.get("max_refusals", cfg.max_refusals);
  r.get("view_timeout_s", cfg.view_timeout_s);
  r.get("view_data_timeout_s", cfg.view_data_timeout_s);
  r.get("strategy", cfg.strategy);
  r.get("seed", cfg.seed);
  r.get("lambda_dp_wide", cfg.lambda_dp_wide);
  r.get("lambda_ni_deep", cfg.lambda_ni_deep);
  r.get("lambda_dp_deep", cfg.lambda_dp_deep);
  r.get("found_confidence", cfg.found_confidence);
  r.get("cost_length_m", cfg.cost_length_m);
  r.get("tour_stops", cfg.tour_stops);
  r.get("tour_spacing_m", cfg.tour_spacing_m);
  r.get("tour_min_fraction", cfg.tour_min_fraction);
  r.get("look_ahead_m", cfg.look_ahead_m);
  r.get("oracle_target", cfg.oracle_target);
  r.get("look_first_gain", cfg.look_first_gain);
  r.get("gateway_looks", cfg.gateway_looks);
  r.get("place_views", cfg.place_views);
  r.get("place_bearings", cfg.place_bearings);
  r.get("place_concentration", cfg.place_concentration);
  r.get("detector_rmin", cfg.detector_rmin);
  r.get("detector_r0", cfg.detector_r0);
  r.get("detector_elevation_full", cfg.detector_elevation_full);
  r.get("look_first_tilt_deg", cfg.look_first_tilt_deg);
  r.get("state_dir", cfg.state_dir);
  r.get("resend_after_s", cfg.resend_after_s);
  r.finish();
  cfg.validate();
  return cfg;
}

nlohmann::json PlannerConfig::to_json() const {
  return {{"max_candidates", max_candidates},
          {"max_distance", max_distance},
          {"batch_size", batch_size},
          {"heartbeat_timeout_ms", heartbeat_timeout_ms},
          {"job_deadline_ms", job_deadline_ms},
          {"decision_deadline_ms", decision_deadline_ms},
          {"lambda_dp", lambda_dp},
          {"lambda_ni", lambda_ni},
          {"lambda_mc", lambda_mc},
          {"alpha_avg", alpha_avg},
          {"alpha_err", alpha_err},
          {"alpha_nf", alpha_nf},
          {"alpha_p", alpha_p},
          {"alpha_t", alpha_t},
          {"free_radius", free_radius},
          {"mc_in_cells", mc_in_cells},
          {"initial_tilt_deg", initial_tilt_deg},
          {"min_revealed", min_revealed},
          {"max_nothing_new", max_nothing_new},
          {"min_expected_voxels", min_expected_voxels},
          {"repeat_distance", repeat_distance},
          {"repeat_angle_deg", repeat_angle_deg},
          {"max_refusals", max_refusals},
          {"view_timeout_s", view_timeout_s},
          {"view_data_timeout_s", view_data_timeout_s},
          {"strategy", strategy},
          {"seed", seed},
          {"lambda_dp_wide", lambda_dp_wide},
          {"lambda_ni_deep", lambda_ni_deep},
          {"lambda_dp_deep", lambda_dp_deep},
          {"found_confidence", found_confidence},
          {"cost_length_m", cost_length_m},
          {"tour_stops", tour_stops},
          {"tour_spacing_m", tour_spacing_m},
          {"tour_min_fraction", tour_min_fraction},
          {"look_ahead_m", look_ahead_m},
          {"oracle_target", oracle_target},
          {"look_first_gain", look_first_gain},
          {"gateway_looks", gateway_looks},
          {"place_views", place_views},
          {"place_bearings", place_bearings},
          {"place_concentration", place_concentration},
          {"detector_rmin", detector_rmin},
          {"detector_r0", detector_r0},
          {"detector_elevation_full", detector_elevation_full},
          {"look_first_tilt_deg", look_first_tilt_deg},
          {"state_dir", state_dir},
          {"resend_after_s", resend_after_s}};
}

void PlannerConfig::apply_robot(const core::RobotDescription& r) { robot = r; }

planning::StrategyParams PlannerConfig::strategy_params() const {
  planning::StrategyParams p;
  p.seed = seed;
  if (oracle_target.size() == 3) p.target = Eigen::Vector3d(oracle_target[0], oracle_target[1], oracle_target[2]);
  return p;
}

PlannerNode::PlannerNode(const PlannerConfig& config)
    : config_(config),
      strategy_((config.validate(), planning::make_strategy(config.strategy, config.strategy_params()))),
      participant_(bus::BusOptions::from(config.domain, "planner")),
      status_(participant_, "planner", counters_) {
  config_.validate();
  next_view_out_ = participant_.writer<msg::NextViewPubSubType>(bus::kNextView);
  progress_out_ = participant_.writer<msg::MissionProgressPubSubType>(bus::kMissionProgress);
  auto push = [this](Work w, const char* topic) {
    if (!queue_.push(std::move(w))) {
      counters_.add("rejected.queue_full");
      core::log_warn(topic, " sample dropped: the queue is full");
    }
  };
  candidates_in_ = participant_.reader<msg::CandidateSetPubSubType>(
      bus::kCandidates, [push](const msg::CandidateSet& c) { push(c, bus::kCandidates.name); });
  grid_in_ = participant_.reader<msg::Grid2DPubSubType>(bus::kMapGrid2D,
                                                        [push](const msg::Grid2D& g) { push(g, bus::kMapGrid2D.name); });
  robot_in_ = participant_.reader<msg::RobotStatePubSubType>(
      bus::kRobotState, [push](const msg::RobotState& r) { push(r, bus::kRobotState.name); });
  heartbeat_in_ = participant_.reader<msg::WorkerHeartbeatPubSubType>(
      bus::kRatingHeartbeat, [push](const msg::WorkerHeartbeat& h) { push(h, bus::kRatingHeartbeat.name); });
  result_in_ = participant_.reader<msg::RatingResultPubSubType>(
      bus::kRatingResult, [push](const msg::RatingResult& r) { push(r, bus::kRatingResult.name); });
  reached_in_ = participant_.reader<msg::ViewReachedPubSubType>(
      bus::kViewReached, [push](const msg::ViewReached& v) { push(v, bus::kViewReached.name); });
  info_in_ = participant_.reader<msg::MapInfoPubSubType>(bus::kMapInfo,
                                                         [push](const msg::MapInfo& m) { push(m, bus::kMapInfo.name); });
  belief_in_ = participant_.reader<msg::TargetBeliefPubSubType>(
      bus::kTargetBelief, [push](const msg::TargetBelief& b) { push(b, bus::kTargetBelief.name); });
  status_.track(*reached_in_, bus::kViewReached.name);
  status_.track(*belief_in_, bus::kTargetBelief.name);
  status_.track(*info_in_, bus::kMapInfo.name);
  status_.track(*candidates_in_, bus::kCandidates.name);
  status_.track(*grid_in_, bus::kMapGrid2D.name);
  status_.track(*robot_in_, bus::kRobotState.name);
  status_.track(*heartbeat_in_, bus::kRatingHeartbeat.name);
  status_.track(*result_in_, bus::kRatingResult.name);
  status_.track(*next_view_out_, bus::kNextView.name);
  replier_ = std::make_unique<bus::Replier>(participant_, "planner", [this](const std::string& op, const std::string& b) {
    return on_request(op, b);
  });
  monitor_ = std::make_unique<bus::StatusMonitor>(participant_);
  requester_ = std::make_unique<bus::Requester>(participant_, "planner");
  if (restore_checkpoint()) update_mission_json();
}

void PlannerNode::run() {
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id);
  while (!core::stop_requested()) {
    // Everything queued first (heartbeats that waited behind a long step included), then the
    // liveliness check: a busy planner must not take its workers for dead.
    for (auto w = queue_.pop(10ms); w; w = queue_.size() ? queue_.pop(0ms) : std::nullopt) {
      try {
        std::visit([&](const auto& item) { handle(item); }, *w);
        if (mission_.phase != Phase::kIdle) update_mission_json();
      } catch (const std::exception& e) {
        counters_.add("errors");
        core::log_error(e.what());
        status_.publish("running", e.what());
      }
    }
    check_workers();
    if (decision_) {
      dispatch();
      if (Clock::now() - decision_->started > std::chrono::duration<double, std::milli>(config_.decision_deadline_ms))
        finish("decision deadline");
    }
    watch_restarts();
    check_mission_timeout();
    status_.tick("running");
  }
  status_.publish("stopping");
}

void PlannerNode::handle(const msg::Grid2D& g) {
  const bool first = !grid_;
  bus::update_obstacle_grid(g, grid_, grid_version_, counters_);
  // The mission's voxel counts in the map's resolution (a mission may start before the map came).
  mission_.rules.min_revealed = voxels(config_.min_revealed);
  mission_.rules.min_expected_voxels = voxels(config_.min_expected_voxels);
  if (first) decide_on_early_candidates();
}

void PlannerNode::handle(const msg::RobotState& r) {
  std::string why;
  if (!bus::check_state(r, why)) {
    counters_.add("rejected.bad_robot_state");
    core::log_warn("robot/state seq ", r.header().seq(), " rejected: ", why);
    return;
  }
  const bool first = !robot_;
  robot_ = r;
  if (mission_.initial_pending && mission_active()) send_initial_view();
  // Candidates that came before the state of where the robot now stands (a sample repaired late
  // on a lossy network) were ignored as computed elsewhere: they are decided on now.
  const bool here = latest_ && std::hypot(latest_->robot().x() - r.body().x(), latest_->robot().y() - r.body().y()) <= 0.1;
  if (first || here) decide_on_early_candidates();
}

void PlannerNode::handle(const msg::WorkerHeartbeat& h) {
  const std::string& id = h.worker_id();
  if (id.empty()) return;
  auto it = workers_.find(id);
  if (it == workers_.end()) {
    Worker w;
    w.jobs = std::make_unique<bus::Writer<msg::RatingJobPubSubType>>(participant_, std::string(bus::kRatingJobPrefix) + id,
                                                                    bus::kRatingJobQos);
    it = workers_.emplace(id, std::move(w)).first;
    counters_.add("workers.joined");
    core::log_info("worker ", id, " joined (replica at version ", h.replica_version(), ")");
  } else if (!it->second.alive) {
    counters_.add("workers.returned");
    core::log_info("worker ", id, " is back");
  }
  it->second.alive = true;
  it->second.last_heartbeat = Clock::now();
  it->second.queued = h.queued_jobs();
  it->second.replica_version = h.replica_version();
}

std::size_t PlannerNode::outstanding(const std::string& worker) const {
  std::size_t n = 0;
  if (decision_)
    for (const auto& [id, j] : decision_->jobs) n += !j.done && j.worker == worker;
  return n;
}

// Workers without heartbeat for heartbeat_timeout_ms have vanished: their jobs go back to the pool.
void PlannerNode::check_workers() {
  const auto now = Clock::now();
  for (auto& [id, w] : workers_) {
    if (!w.alive || now - w.last_heartbeat <= std::chrono::duration<double, std::milli>(config_.heartbeat_timeout_ms))
      continue;
    w.alive = false;
    counters_.add("workers.vanished");
    std::size_t back = 0;
    if (decision_)
      for (auto& [jid, j] : decision_->jobs)
        if (!j.done && j.worker == id) {
          j.worker.clear();
          ++back;
        }
    core::log_warn("worker ", id, " vanished (no heartbeat for ", ms_between(w.last_heartbeat, now), " ms); ", back,
                   " of its jobs go to others");
    status_.publish("running", "worker " + id + " vanished");
  }
  if (!decision_) return;
  // Jobs past their deadline go to another worker too (the first answer wins).
  for (auto& [jid, j] : decision_->jobs)
    if (!j.done && !j.worker.empty() &&
        now - j.sent > std::chrono::duration<double, std::milli>(config_.job_deadline_ms)) {
      core::log_warn("job ", jid, " missed its deadline on ", j.worker, ": given to another worker");
      counters_.add("jobs.deadline_missed");
      j.worker.clear();
    }
}

void PlannerNode::handle(const Redecide&) {
  if (latest_) handle(msg::CandidateSet(*latest_));
}

void PlannerNode::handle(const msg::CandidateSet& c) {
  latest_ = c;
  if (mission_.phase == Phase::kDone) {
    counters_.add("ignored.mission_over");
    return;
  }
  if (mission_active()) {
    // One decision per view: on the first candidate set of the view's map version (or later)
    // computed where the robot stands now.
    if (mission_.phase != Phase::kWaitCandidates && mission_.phase != Phase::kDeciding) return;
    if (c.header().map_version() < mission_.min_version) return;
    if (robot_ && std::hypot(c.robot().x() - robot_->body().x(), c.robot().y() - robot_->body().y()) > 0.1) {
      counters_.add("ignored.candidates_elsewhere");
      return;
    }
    if (c.candidates().empty()) {
      end_stuck("no candidate view left: nothing reachable left to see");
      return;
    }
  }
  if (!robot_) {
    counters_.add("ignored.no_robot_state");
    core::log_warn("candidates of map version ", c.header().map_version(), " ignored: no robot state yet");
    return;
  }
  if (!grid_) {
    counters_.add("ignored.no_grid");
    core::log_warn("candidates of map version ", c.header().map_version(), " ignored: no 2D map yet");
    return;
  }
  if (decision_) {
    counters_.add("decisions.superseded");
    core::log_info("decision ", decision_->id, " (map version ", decision_->map_version, ") superseded by map version ",
                   c.header().map_version());
    decision_.reset();
  }
  Decision d;
  d.id = next_decision_++;
  d.map_version = c.header().map_version();
  d.started = Clock::now();
  d.set = c;
  d.grid = *grid_;
  const auto& body = robot_->body();
  d.current = {body.x(), body.y(), core::wrap_angle(body.yaw() + robot_->head_pan()), robot_->head_tilt()};
  // NF (the distance criterion, MC) on the open mask: floor not seen yet does not close the way
  // (the candidates beyond it are examined); the walk itself keeps to d.blocked (look first).
  // Where the body touched the world in this mission is an obstacle whatever the map says.
  static const std::vector<Eigen::Vector2d> kNone;
  const auto& contacts = mission_active() ? mission_.contacts : kNone;
  d.blocked = navigation::walk_mask(d.grid, config_.robot, config_.free_radius, false, contacts, body.x(), body.y());
  d.open = navigation::walk_mask(d.grid, config_.robot, config_.free_radius, true, contacts, body.x(), body.y());
  // The gateway looks at unseen floor before it walks it (on maps fine enough to show the way).
  d.seen = d.blocked;
  if (config_.gateway_looks && navigation::way_checkable(d.grid.resolution)) d.blocked = d.open;
  d.nf = navigation::navigation_function(d.grid, d.open, body.x(), body.y());
  add_place_views(d);
  // Candidate examination: the distance criterion on NF, then the best K by visibility.
  const auto& cands = d.set.candidates();
  std::size_t bad = 0, far = 0;
  for (std::uint32_t i = 0; i < cands.size(); ++i) {
    const auto& s = cands[i].config();
    if (!std::isfinite(s.x()) || !std::isfinite(s.y()) || !std::isfinite(s.pan()) || !std::isfinite(s.tilt())) {
      ++bad;
      continue;
    }
    const float nf = d.nf.at(s.x(), s.y());
    if (!(nf <= config_.max_distance)) {
      ++far;
      continue;
    }
    d.chosen.push_back(i);
  }
  if (bad) {
    counters_.add("rejected.bad_candidate", bad);
    core::log_warn(bad, " candidates of map version ", d.map_version, " are not finite: dropped");
  }
  std::stable_sort(d.chosen.begin(), d.chosen.end(), [&](std::uint32_t a, std::uint32_t b) {
    return cands[a].visibility() > cands[b].visibility();
  });
  if (d.chosen.size() > config_.max_candidates) d.chosen.resize(config_.max_candidates);
  d.ratings.assign(cands.size(), std::nullopt);
  for (std::size_t k = 0; k < d.chosen.size(); k += config_.batch_size) {
    Job j;
    j.indices.assign(d.chosen.begin() + static_cast<std::ptrdiff_t>(k),
                     d.chosen.begin() + static_cast<std::ptrdiff_t>(std::min(d.chosen.size(), k + config_.batch_size)));
    d.jobs.emplace(next_job_++, std::move(j));
  }
  core::log_info("decision ", d.id, " at map version ", d.map_version, ": ", cands.size(), " candidates, ", far,
                 " beyond the distance criterion or unreachable, ", d.chosen.size(), " to rate in ", d.jobs.size(),
                 " jobs");
  counters_.add("decisions.started");
  if (mission_active()) {
    mission_.phase = Phase::kDeciding;
    mission_.phase_since = Clock::now();
  }
  decision_ = std::move(d);
  if (decision_->jobs.empty()) {
    finish("nothing to rate");
    return;
  }
  dispatch();
}

// Searching wide (ours): views aimed at the belief's most probable places, from where the
// detector model is sure of each, join the visibility map's candidates (visibility 0: they are
// rated by DP and NI like the rest). The visibility map counts boundary voxels, so once a place
// is explored no candidate of its own looks at it again; these do.
void PlannerNode::add_place_views(Decision& d) {
  const Mission& m = mission_;
  if (!mission_active() || !m.rules.search || m.mode == "deep" || !m.belief || config_.place_views <= 0 ||
      !strategy_->aims_at_places())
    return;
  const double z_head = robot_ ? robot_->head_height() : config_.robot.visual_plane_height;
  auto& cands = d.set.candidates();
  std::size_t added = 0;
  // On seen floor only, as the visibility map's candidates lie in the reachable area: a place in
  // unknown space has views beyond floor nobody has seen, refused or walked to for nothing.
  const auto& body = robot_->body();
  const navigation::NavigationFunction seen_nf = navigation::navigation_function(d.grid, d.seen, body.x(), body.y());
  for (std::size_t k = 0; k < m.belief->places().size() && static_cast<int>(k) < config_.place_views; ++k) {
    const auto& pl = m.belief->places()[k];
    const Eigen::Vector3d at(pl.x(), pl.y(), pl.z());
    if (!at.allFinite() || !(pl.concentration() >= config_.place_concentration)) continue;
    const auto radii = planning::sure_distances(z_head - at.z(), config_.detector_rmin, config_.detector_r0,
                                                config_.detector_elevation_full);
    for (const auto& r : planning::ring_views(at, z_head, config_.robot.tilt_min, config_.robot.tilt_max, radii,
                                              config_.place_bearings)) {
      if (!std::isfinite(seen_nf.at(r.view.x, r.view.y))) continue;  // not reachable: not worth a rating
      msg::Candidate c;
      c.config(bus::to_msg(r.view));
      c.visibility(0);
      cands.push_back(c);
      ++added;
    }
  }
  if (added) counters_.add("mission.place_views", added);
}

void PlannerNode::send(std::uint64_t job_id, Job& job, const std::string& worker) {
  Decision& d = *decision_;
  msg::RatingJob m;
  m.header().stamp(bus::now_stamp());
  m.header().seq(++seq_);
  m.header().map_version(d.map_version);
  m.job_id(job_id);
  m.decision_id(d.id);
  m.worker_id(worker);
  msg::RatingWeights w;
  const bool search = mission_active() && mission_.rules.search;
  w.lambda_dp(search ? mission_.lambda_dp : config_.lambda_dp);
  w.lambda_ni(search ? mission_.lambda_ni : config_.lambda_ni);
  w.lambda_mc(config_.lambda_mc);
  w.alpha_avg(config_.alpha_avg);
  w.alpha_err(config_.alpha_err);
  w.alpha_nf(config_.alpha_nf);
  w.alpha_p(config_.alpha_p);
  w.alpha_t(config_.alpha_t);
  m.weights(w);
  m.current(bus::to_msg(d.current));
  std::vector<msg::SensorConfiguration> cs;
  cs.reserve(job.indices.size());
  for (std::uint32_t i : job.indices) cs.push_back(d.set.candidates()[i].config());
  m.candidates(std::move(cs));
  m.candidate_index(job.indices);
  m.probability_version(search && mission_.belief ? mission_.belief->version() : 0);
  m.head_height(robot_ ? robot_->head_height() : 0.0);  // the visual plane the candidates are rated at
  if (!job.given_to.empty()) {
    ++d.reissued;
    counters_.add("jobs.reissued");
  }
  job.worker = worker;
  job.given_to.insert(worker);
  job.sent = Clock::now();
  workers_.at(worker).jobs->write(m);
  counters_.add("jobs.sent");
}

// Jobs waiting for a worker go to the alive one with the fewest outstanding jobs.
void PlannerNode::dispatch() {
  for (auto& [jid, j] : decision_->jobs) {
    if (j.done || !j.worker.empty()) continue;
    const std::string* best = nullptr;
    std::size_t best_load = 0;
    for (const auto& [id, w] : workers_) {
      if (!w.alive || w.jobs->matched() == 0) continue;
      const std::size_t load = outstanding(id);
      // Prefer a worker this job has not failed on.
      const bool tried = j.given_to.count(id) != 0;
      if (!best || (!tried && j.given_to.count(*best)) || (tried == (j.given_to.count(*best) != 0) && load < best_load)) {
        best = &id;
        best_load = load;
      }
    }
    if (!best) return;  // no worker: wait (the decision deadline bounds it)
    send(jid, j, *best);
  }
}

void PlannerNode::handle(const msg::RatingResult& r) {
  if (!decision_ || r.decision_id() != decision_->id) {
    counters_.add("ignored.old_result");
    return;
  }
  auto it = decision_->jobs.find(r.job_id());
  if (it == decision_->jobs.end() || !it->second.given_to.count(r.worker_id())) {
    counters_.add("rejected.result_not_given");
    core::log_warn("result for job ", r.job_id(), " from worker '", r.worker_id(),
                   "', which was not given that job: refused");
    return;
  }
  Job& j = it->second;
  if (j.done) {
    counters_.add("ignored.duplicate_result");
    return;
  }
  if (r.error_code() != 0) {
    counters_.add("jobs.refused");
    core::log_warn("worker ", r.worker_id(), " refused job ", r.job_id(), ": ", r.error_message());
    if (j.worker == r.worker_id()) j.worker.clear();  // to another worker
    return;
  }
  const std::set<std::uint32_t> mine(j.indices.begin(), j.indices.end());
  std::size_t wrong = 0;
  for (const auto& c : r.ratings()) {
    if (!mine.count(c.index()) || !std::isfinite(c.dp()) || !std::isfinite(c.ni()) || !std::isfinite(c.rf())) {
      ++wrong;
      continue;
    }
    Rated x;
    x.dp = c.dp();
    x.ni = c.ni();
    x.rf_worker = c.rf();
    x.i_min = c.i_min();
    x.i_max = c.i_max();
    x.n = c.n();
    x.error = c.error();
    decision_->ratings[c.index()] = x;
  }
  if (wrong) {
    counters_.add("rejected.bad_rating", wrong);
    core::log_warn("result for job ", r.job_id(), " from ", r.worker_id(), ": ", wrong,
                   " ratings for candidates not in the job or not finite: dropped");
  }
  j.done = true;
  counters_.add("jobs.done");
  if (std::all_of(decision_->jobs.begin(), decision_->jobs.end(), [](const auto& kv) { return kv.second.done; }))
    finish("all rated");
}

double PlannerNode::order_places(const Decision& d, std::vector<planning::Option>& options,
                                 double view_cost_m) {
  const auto stops =
      planning::tour_stops(options, config_.tour_spacing_m, static_cast<std::size_t>(config_.tour_stops),
                           config_.tour_min_fraction);
  if (stops.size() < 2) return 0;
  const auto t0 = Clock::now();
  std::vector<double> gain, from_robot;
  std::vector<std::vector<double>> between;
  for (std::size_t i : stops) {
    const auto& v = options[i].view;
    gain.push_back(std::max(0.0, options[i].gain));
    from_robot.push_back(static_cast<double>(d.nf.at(v.x, v.y)));
    const navigation::NavigationFunction nf = navigation::navigation_function(d.grid, d.open, v.x, v.y);
    between.emplace_back();
    for (std::size_t j : stops)
      between.back().push_back(static_cast<double>(nf.at(options[j].view.x, options[j].view.y)));
  }
  const planning::Tour t = planning::order_stops(gain, from_robot, between, view_cost_m);
  counters_.add("mission.tours");
  const double ms = ms_between(t0, Clock::now());
  const std::size_t first = stops[t.order.front()];
  if (first == 0) return ms;
  counters_.add("mission.tours_reordered");
  core::log_info("mission: the order over ", stops.size(), " places starts at (", options[first].view.x, ", ",
                 options[first].view.y, ") RF ", options[first].rf, ", not the best RF at (",
                 options[0].view.x, ", ", options[0].view.y, ") RF ", options[0].rf, ": expected cost ",
                 t.cost, " against ", t.greedy_cost, " (", ms, " ms)");
  std::rotate(options.begin(), options.begin() + static_cast<std::ptrdiff_t>(first),
              options.begin() + static_cast<std::ptrdiff_t>(first) + 1);
  return ms;
}

void PlannerNode::finish(const char* why) {
  Decision& d = *decision_;
  const auto t_end = Clock::now();
  const auto& cands = d.set.candidates();
  navigation::MotionWeights mw;
  mw.alpha_nf = config_.alpha_nf;
  mw.alpha_p = config_.alpha_p;
  mw.alpha_t = config_.alpha_t;
  mw.nf_unit = config_.mc_in_cells ? d.grid.resolution : 1.0;
  std::vector<planning::Option> options;
  std::size_t rated = 0;
  planning::Weights weights;
  weights.lambda_dp = config_.lambda_dp;
  weights.lambda_ni = config_.lambda_ni;
  weights.lambda_mc = config_.lambda_mc;
  weights.lambda_ni_explore = config_.lambda_ni;
  weights.cost_length_m = config_.cost_length_m;
  if (mission_active()) weights = mission_.weights(weights);
  for (std::uint32_t i : d.chosen) {
    const auto& r = d.ratings[i];
    if (!r || r->error) continue;
    ++rated;
    const auto& s = cands[i].config();
    planning::RatedView v;
    v.x = s.x();
    v.y = s.y();
    v.dp = r->dp;
    v.ni = r->ni;
    v.i_max = r->i_max;
    v.nf = static_cast<double>(d.nf.at(s.x(), s.y()));
    v.mc = navigation::motion_cost(d.nf, d.current, {s.x(), s.y(), s.pan(), s.tilt()}, mw);
    options.push_back({i,
                       {s.x(), s.y(), s.pan(), s.tilt()},
                       strategy_->rate(v, weights),
                       r->i_max,
                       true,
                       strategy_->gain(v, weights),
                       strategy_->detection_gain(v, weights)});
  }
  std::string reason = std::to_string(rated) + " of " + std::to_string(d.chosen.size()) + " rated (" + why + ")";
  // A digest of every rating (candidate, DP, Imin, Imax, N, NI): equal decisions rate equally.
  std::uint64_t digest = 1469598103934665603ull;
  auto mix = [&digest](std::uint64_t v) { digest = (digest ^ v) * 1099511628211ull; };
  for (std::uint32_t i : d.chosen)
    if (const auto& r = d.ratings[i]) {
      mix(i);
      mix(r->i_min);
      mix(r->i_max);
      mix(r->n);
      mix(static_cast<std::uint64_t>(std::llround(r->dp * 1e12)));
      mix(static_cast<std::uint64_t>(std::llround(r->ni * 1e12)));
    }
  if (options.empty()) {  // nothing rated: by visibility
    for (std::uint32_t i : d.chosen) {
      const auto& s = cands[i].config();
      options.push_back(
          {i, {s.x(), s.y(), s.pan(), s.tilt()}, static_cast<double>(cands[i].visibility()), 0, false});
    }
    if (!d.chosen.empty()) reason += ", chosen by visibility";
    counters_.add("decisions.unrated");
  }
  std::stable_sort(options.begin(), options.end(),
                   [](const planning::Option& a, const planning::Option& b) { return a.rf > b.rf; });
  double tour_ms = 0;
  if (mission_active() && weights.wide && weights.cost_length_m > 0 && strategy_->orders_places() &&
      config_.tour_stops > 1)
    tour_ms = order_places(d, options, weights.cost_length_m);
  if (mission_active()) {
    const double ms = ms_between(d.started, t_end) + tour_ms;  // the order over places is part of it
    std::uint32_t best_imax = 0;
    for (const auto& o : options) best_imax = std::max(best_imax, o.i_max);
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      last_decision_ = {{"decision", d.id}, {"map_version", d.map_version}, {"candidates", cands.size()},
                        {"examined", d.chosen.size()}, {"rated", rated}, {"jobs", d.jobs.size()},
                        {"reissued", d.reissued}, {"ms", ms}, {"why", why}, {"best_i_max", best_imax}};
    }
    counters_.add("decisions.made");
    mission_.decision_ms = ms;
    mission_.set = d.set;
    mission_.reachable_cells = d.set.reachable_cells();
    mission_.grid = d.grid;
    mission_.blocked = d.blocked;
    mission_.open = d.open;
    mission_.seen = d.seen;
    mission_.unseen_cells.clear();
    mission_.map_version = d.map_version;
    core::log_info("decision ", d.id, " at map version ", d.map_version, " in ", ms, " ms: ", reason, ", best Imax ",
                   best_imax);
    decision_.reset();
    if (const auto end = mission_.decided(std::move(options))) {
      end_mission(end->state, end->reason);
      return;
    }
    if (!send_next_goal()) end_stuck("no candidate view left with a path (" + reason + ")");
    status_.publish("running");
    return;
  }
  std::optional<navigation::Path> path;
  const planning::Option* best = nullptr;
  std::size_t no_path = 0;
  const auto& body = robot_->body();
  for (const auto& o : options) {
    const auto& s = cands[o.index].config();
    path = navigation::astar(d.grid, d.blocked, body.x(), body.y(), s.x(), s.y());
    if (path) {
      best = &o;
      break;
    }
    ++no_path;
  }
  const double ms = ms_between(d.started, t_end);
  nlohmann::json stats{{"decision", d.id},      {"map_version", d.map_version}, {"candidates", cands.size()},
                       {"examined", d.chosen.size()}, {"rated", rated},          {"jobs", d.jobs.size()},
                       {"reissued", d.reissued},  {"ms", ms},                     {"why", why},
                       {"no_path", no_path},      {"ratings_digest", std::to_string(digest)}};
  if (!best) {
    counters_.add("decisions.failed");
    core::log_error("decision ", d.id, " at map version ", d.map_version, ": no candidate with a path (", reason, ")");
    status_.publish("running", "decision " + std::to_string(d.id) + ": no candidate with a path");
    stats["chosen"] = nullptr;
  } else {
    const auto& s = cands[best->index].config();
    msg::NextView nv;
    nv.header().stamp(bus::now_stamp());
    nv.header().seq(++seq_);
    nv.header().frame_id("world");
    nv.header().map_version(d.map_version);
    nv.decision_id(d.id);
    nv.config(s);
    std::vector<msg::Pose2D> poses;
    for (std::size_t k = 0; k < path->points.size(); ++k) {  // yaw: along the path (the last: as the one before)
      msg::Pose2D p;
      p.x(path->points[k].x());
      p.y(path->points[k].y());
      if (k + 1 < path->points.size()) {
        p.yaw(std::atan2(path->points[k + 1].y() - path->points[k].y(), path->points[k + 1].x() - path->points[k].x()));
      } else {
        p.yaw(poses.empty() ? body.yaw() : poses.back().yaw());
      }
      poses.push_back(p);
    }
    nv.path(std::move(poses));
    nv.rating(best->rf);
    nv.reason(reason + (no_path ? ", " + std::to_string(no_path) + " better ones without a path" : ""));
    next_view_out_->write(nv);
    counters_.add("decisions.made");
    core::log_info("decision ", d.id, " at map version ", d.map_version, " in ", ms, " ms: view (", s.x(), ", ", s.y(),
                   ", pan ", s.pan(), ", tilt ", s.tilt(), ") RF ", best->rf, ", path ", path->length, " m; ",
                   nv.reason(), "; ", d.jobs.size(), " jobs, ", d.reissued, " re-issued");
    stats["chosen"] = {{"x", s.x()}, {"y", s.y()}, {"pan", s.pan()}, {"tilt", s.tilt()}, {"rf", best->rf},
                       {"path_m", path->length}};
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    last_decision_ = stats;
  }
  status_.publish("running");
  decision_.reset();
}

// ---- the mission --------------------------------------------------------------------------

void PlannerNode::handle(const Start& st) {
  if (mission_active()) {
    counters_.add("ignored.start_during_mission");
    return;
  }
  mission_ = Mission{};
  strategy_ = planning::make_strategy(config_.strategy, config_.strategy_params());  // random: from the seed again
  mission_.begin(mission_rules(st.views, st.search), *strategy_);
  mission_.phase_since = Clock::now();
  decision_.reset();
  core::log_info(st.search ? "search" : "mission", ": ", st.views, " views at most",
                 st.search ? ", strategy " + config_.strategy : std::string());
  mission_.phase = Phase::kWaitView;
  mission_.initial_pending = true;
  if (robot_) send_initial_view();  // else when the robot's state comes (view_timeout_s bounds it)
}

// The initial view, where the robot stands: the map is empty, the visibility map has nothing yet.
void PlannerNode::send_initial_view() {
  mission_.initial_pending = false;
  const auto& b = robot_->body();
  const core::SensorConfiguration c{b.x(), b.y(), core::wrap_angle(b.yaw() + robot_->head_pan()),
                                    config_.initial_tilt_deg * M_PI / 180.0};
  send_next_view(c, {}, 0.0, "initial view", 0);
}

void PlannerNode::handle(const Stop& s) {
  if (mission_active()) end_mission(s.state, s.reason);
}

void PlannerNode::send_next_view(const core::SensorConfiguration& c, const std::vector<Eigen::Vector2d>& path,
                                 double rating, const std::string& reason, std::uint64_t map_version) {
  msg::NextView nv;
  nv.header().stamp(bus::now_stamp());
  nv.header().seq(++seq_);
  nv.header().frame_id("world");
  nv.header().map_version(map_version);
  nv.decision_id(next_decision_++);
  nv.config(bus::to_msg(c));
  std::vector<msg::Pose2D> poses;
  for (const auto& p : path) {
    msg::Pose2D q;
    q.x(p.x());
    q.y(p.y());
    q.yaw(0);
    poses.push_back(q);
  }
  nv.path(std::move(poses));
  nv.rating(rating);
  nv.reason(reason);
  mission_.next_view_id = nv.decision_id();
  mission_.pending = c;
  mission_.phase = Phase::kWaitView;
  mission_.phase_since = Clock::now();
  next_view_out_->write(nv);
  in_flight_ = nv;
  in_flight_sent_ = Clock::now();
  resend_at_.reset();
  followups_ = 0;
  // A planner just started (restored) may decide before the gateway hears it: a volatile sample
  // written before both ends matched is lost, so the view goes again (answered again if it came).
  if (next_view_out_->matched() == 0) resend_at_ = Clock::now();
  else if (Clock::now() - started_ < std::chrono::seconds(3)) resend_at_ = Clock::now() + std::chrono::seconds(2);
  counters_.add("mission.next_views");
  save_checkpoint();
}

planning::MissionRules PlannerNode::mission_rules(std::uint32_t budget, bool search) const {
  planning::MissionRules r;
  r.budget = budget;
  r.search = search;
  r.repeat = {config_.repeat_distance, config_.repeat_angle_deg * M_PI / 180.0, search};
  r.min_revealed = voxels(config_.min_revealed);
  r.max_nothing_new = config_.max_nothing_new;
  r.min_expected_voxels = voxels(config_.min_expected_voxels);
  r.max_refusals = config_.max_refusals;
  r.found_confidence = config_.found_confidence;
  r.lambda_ni = config_.lambda_ni;
  r.lambda_dp_wide = config_.lambda_dp_wide;
  r.lambda_ni_deep = config_.lambda_ni_deep;
  r.lambda_dp_deep = config_.lambda_dp_deep;
  r.look_first_gain = config_.look_first_gain;
  return r;
}

bool PlannerNode::send_next_goal() {
  Mission& m = mission_;
  if (!robot_) return false;
  const auto& b = robot_->body();
  planning::WaysParams wp;
  wp.robot = config_.robot;
  wp.look_ahead_m = config_.look_ahead_m;
  wp.look_first_tilt_deg = config_.look_first_tilt_deg;
  wp.initial_tilt_deg = config_.initial_tilt_deg;
  planning::GridWays ways(m.grid, m.blocked, m.open,
                          {b.x(), b.y(), core::wrap_angle(b.yaw() + robot_->head_pan()), robot_->head_tilt()},
                          robot_->head_height(), wp);
  std::optional<Eigen::Vector3d> detection;
  if (m.belief && m.belief->has_position())
    detection = Eigen::Vector3d(m.belief->best_x(), m.belief->best_y(), m.belief->best_z());
  const auto goal = m.next_goal(ways, detection, counters_);
  if (!goal) return false;
  send_next_view(goal->walk.view, goal->walk.path, goal->rating, goal->reason, m.map_version);
  core::log_info("mission: view ", m.views + 1, ": ", goal->reason, ", ", planning::describe(goal->walk.view),
                 " RF ", goal->rating, ", ", goal->walk.path.size(), " path points");
  return true;
}

void PlannerNode::handle(const msg::ViewReached& v) {
  Mission& m = mission_;
  // The view in flight taken again (it was sent again: its map version or belief may be lost):
  // the new view's map version is awaited; it is the same view, counted once.
  if (mission_active() && (m.phase == Phase::kWaitMapInfo || m.phase == Phase::kWaitBelief) &&
      v.decision_id() == m.next_view_id && v.reached() && v.view_id() != m.awaited_view) {
    counters_.add("mission.view_taken_again");
    core::log_info("mission: view ", m.views, " taken again (view id ", v.view_id(), ", was ", m.awaited_view, ")");
    m.taken_again = true;
    await_map_info(v.view_id());
    return;
  }
  if (!mission_active() || m.phase != Phase::kWaitView || v.decision_id() != m.next_view_id) {
    counters_.add("ignored.view_reached");
    return;
  }
  if (v.reached()) {
    const auto& c = v.config();
    m.pending = {c.x(), c.y(), c.pan(), c.tilt()};
    m.reached(m.pending);
    if (m.resent) {  // answered again: its map version may have gone out before; ask soon
      m.resent = false;
      resend_at_ = Clock::now() + std::chrono::milliseconds(500);
      resend_waits_for_.clear();
      resend_lost_ = false;
    }
    await_map_info(v.view_id());
    return;
  }
  const auto end = m.refused_goal(m.pending, v.refusal_reason());
  if (v.collision()) {
    ++m.collisions;
    const Eigen::Vector2d at(v.contact().x(), v.contact().y());
    if (at.allFinite()) m.contacts.push_back(at);
  }
  counters_.add("mission.refused");
  // A way the gateway could not see free from where the robot stands: the rest of this decision
  // walks on seen floor only, and a goal beyond unseen floor is approached by looking first (a view
  // from where the seen floor ends).
  if (v.refusal_counter() == "rejected.unseen_way" && m.seen.size() == m.grid.cells.size() && m.blocked != m.seen) {
    m.blocked = m.seen;
    counters_.add("mission.unseen_way_look_first");
  }
  // The way's first cell the gateway could not see free (glances did not clear it): for the rest of
  // this decision it is blocked as a contact (the robot may step away from it, not nearer), so the
  // next options go round it, or look from here, instead of being refused on it again.
  if (v.refusal_counter() == "rejected.unseen_way" && robot_ && m.seen.size() == m.grid.cells.size()) {
    const Eigen::Vector2d at(v.contact().x(), v.contact().y());
    if (at.allFinite() && (at.x() != 0 || at.y() != 0)) {
      m.unseen_cells.push_back(at);
      std::vector<Eigen::Vector2d> blocked = m.contacts;
      blocked.insert(blocked.end(), m.unseen_cells.begin(), m.unseen_cells.end());
      const auto& b = robot_->body();
      m.blocked =
          navigation::walk_mask(m.grid, config_.robot, config_.free_radius, false, blocked, b.x(), b.y());
      counters_.add("mission.unseen_cell_blocked");
    }
  }
  core::log_warn("mission: the gateway did not reach ", planning::describe(m.pending), ": ",
                 v.refusal_reason(), " (", v.refusal_counter(), ")");
  if (end) {
    end_mission(end->state, end->reason);
    return;
  }
  if (m.options.empty() && m.views > 0) {  // a restored mission has no option list: decide again
    wait_for_candidates();
    return;
  }
  if (!send_next_goal())
    end_stuck("every candidate view was refused or had no path (last refusal: " + v.refusal_reason() + ")");
}

// View view_id was taken: its map version is awaited (persisted first). The map server may have
// integrated it before the gateway's answer came.
void PlannerNode::await_map_info(std::uint64_t view_id) {
  Mission& m = mission_;
  m.awaited_view = view_id;
  m.phase = Phase::kWaitMapInfo;
  m.phase_since = Clock::now();
  reached_at_ = Clock::now();
  save_checkpoint();
  for (const auto& info : early_info_)
    if (info.view_id() == m.awaited_view) {
      const msg::MapInfo copy = info;
      handle(copy);
      break;
    }
}

void PlannerNode::handle(const msg::MapInfo& info) {
  Mission& m = mission_;
  if (!mission_active() || m.phase != Phase::kWaitMapInfo || info.view_id() != m.awaited_view) {
    if (m.phase == Phase::kWaitMapInfo)
      core::log_info("map/info of view id ", info.view_id(), " (version ", info.header().map_version(), ") while view id ",
                     m.awaited_view, "'s is awaited");
    if (mission_active() && info.view_id() > m.awaited_view) {  // its view's answer may still come
      early_info_.push_back(info);
      if (early_info_.size() > 8) early_info_.pop_front();
    }
    return;
  }
  m.last_unknown = info.unknown_percent();
  m.last_observable_unknown = info.observable_unknown_percent();
  m.last_revealed = info.revealed();
  m.map_version = info.header().map_version();
  // A view taken again: the first take was integrated already, what it revealed is not known here.
  m.integrated(info.revealed(), !m.taken_again, counters_);
  m.taken_again = false;
  if (m.rules.search) {
    // The belief of this view may have come already.
    if (m.belief && m.belief->view_id() >= m.awaited_view) {
      after_view();
      return;
    }
    m.phase = Phase::kWaitBelief;
    m.phase_since = Clock::now();
    return;
  }
  after_view();
}

void PlannerNode::handle(const msg::TargetBelief& b) {
  Mission& m = mission_;
  if (!std::isfinite(b.confidence()) || !std::isfinite(b.best_x()) || !std::isfinite(b.best_y()) ||
      !std::isfinite(b.best_z())) {
    counters_.add("rejected.bad_belief");
    core::log_warn("map/target_belief version ", b.version(), " rejected: not finite");
    return;
  }
  if (m.belief && b.version() <= m.belief->version()) return;
  m.belief = b;
  if (!mission_active() || !m.rules.search) return;
  if (b.detected() && m.first_detection_view < 0) m.first_detection_view = static_cast<std::int64_t>(m.views);
  if (m.phase == Phase::kWaitBelief && b.view_id() >= m.awaited_view) after_view();
}

// The view was taken but its map version (its depth refused by the stereo service, or lost) or
// its target belief did not come: the view revealed nothing the planner knows of, is not counted as
// "nothing new" (that ends an exploration), and the mission goes on from what it has.
void PlannerNode::view_data_missing() {
  Mission& m = mission_;
  const bool no_map = m.phase == Phase::kWaitMapInfo;
  counters_.add(no_map ? "mission.view_without_map" : "mission.view_without_belief");
  core::log_warn("mission: view id ", m.awaited_view, ": no ", no_map ? "map version" : "target belief",
                 " in ", config_.view_data_timeout_s, " s (",
                 no_map ? "its depth refused or lost" : "the belief lost",
                 "): it revealed nothing known here, the mission goes on");
  if (no_map) {
    m.last_revealed = 0;
    m.integrated(0, false, counters_);
    m.taken_again = false;
  }
  after_view();
}

void PlannerNode::after_view() {
  Mission& m = mission_;
  std::optional<planning::BeliefSummary> belief;
  if (m.rules.search && m.belief) {
    const auto& b = *m.belief;
    m.beliefs.push_back(b);
    belief = planning::BeliefSummary{
        b.detected(), b.has_position(), b.confidence(), {b.best_x(), b.best_y(), b.best_z()}};
  }
  const auto end = m.after_view(belief);
  publish_progress("running", "");
  if (end) {
    end_mission(end->state, end->reason);
    return;
  }
  wait_for_candidates();
}

// The next decision, on the first candidate set of the current map version; it may have come
// already.
void PlannerNode::wait_for_candidates() {
  Mission& m = mission_;
  m.phase = Phase::kWaitCandidates;
  m.min_version = m.map_version;
  m.phase_since = Clock::now();
  save_checkpoint();
  if (latest_) handle(msg::CandidateSet(*latest_));
}

// Candidates that came before the robot's state or the map (a restarted planner), or before the
// state of where the robot stands (a late sample), are decided on once both are there.
void PlannerNode::decide_on_early_candidates() {
  if (robot_ && grid_ && mission_.phase == Phase::kWaitCandidates && !decision_ && latest_)
    handle(msg::CandidateSet(*latest_));
}

void PlannerNode::publish_progress(const std::string& state, const std::string& reason) {
  const Mission& m = mission_;
  // Just started (restored): whoever follows the mission must hear this view (volatile).
  const auto since_start = Clock::now() - started_;
  if (progress_out_->matched() == 0 && since_start < std::chrono::seconds(5))
    progress_out_->wait_for_matched(1, std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::seconds(5) - since_start));
  msg::MissionProgress p;
  p.header().stamp(bus::now_stamp());
  p.header().seq(++seq_);
  p.header().map_version(m.map_version);
  p.view(m.views);
  p.unknown_percent(m.last_unknown);
  p.observable_unknown_percent(m.last_observable_unknown);
  p.distance_m(robot_ ? robot_->distance_walked() : 0.0);
  p.sim_time(robot_ ? robot_->sim_time() : 0.0);
  p.decision_ms(m.decision_ms);
  p.state(state);
  p.reason(reason);
  p.config(bus::to_msg(m.pending));
  p.revealed(m.last_revealed);
  p.map_version(m.map_version);
  p.refused(m.refused);
  p.stalls(m.stalls);
  p.reachable_cells(m.reachable_cells);
  progress_out_->write(p);
  update_mission_json();
}

void PlannerNode::update_mission_json() {
  const Mission& m = mission_;
  static const char* phases[] = {"idle", "wait_view", "wait_map_info", "wait_belief", "wait_candidates", "deciding", "done"};
  nlohmann::json stalls = nlohmann::json::object();
  for (const auto& [k, v] : m.stall_reasons) stalls[k] = v;
  nlohmann::json j{
      {"phase", phases[static_cast<int>(m.phase)]},
      {"views", m.views},
      {"budget", m.rules.budget},
      {"refused", m.refused},
      {"collisions_reported", m.collisions},
      {"stalls", m.stalls},
      {"stall_reasons", stalls},
      {"state", m.end_state.empty() ? std::string(mission_active() ? "running" : "idle") : m.end_state},
      {"reason", m.end_reason},
      {"unknown_percent", m.last_unknown},
      {"observable_unknown_percent", m.last_observable_unknown}};
  if (m.rules.search) {
    nlohmann::json per_view = nlohmann::json::array();
    for (const auto& b : m.beliefs)
      per_view.push_back({{"view_id", b.view_id()}, {"detected", b.detected()}, {"confidence", b.confidence()},
                          {"likelihood", b.likelihood()}, {"inliers", b.inliers()}, {"detection_prior", b.detection_prior()},
                          {"max_voxel_p", b.max_voxel_p()}, {"places", bus::places_to_json(b)}});
    j["search"] = {{"strategy", config_.strategy}, {"found", m.found}, {"mode", m.mode},
                   {"first_detection_view", m.first_detection_view}, {"beliefs", per_view}};
    if (m.belief) {
      j["search"]["best_position"] = {m.belief->best_x(), m.belief->best_y(), m.belief->best_z()};
      j["search"]["confidence"] = m.belief->confidence();
      j["search"]["detections"] = m.belief->detections();
    }
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  mission_json_ = std::move(j);
}

double PlannerNode::voxels(double at_5cm) const {
  const double res = grid_ && grid_->resolution > 0 ? grid_->resolution : 0.05;
  return std::max(1.0, std::round(at_5cm * std::pow(0.05 / res, 3)));
}

void PlannerNode::end_stuck(const std::string& reason) {
  const auto end = mission_.stuck(reason);
  end_mission(end.state, end.reason);
}

void PlannerNode::end_mission(const std::string& state_in, const std::string& reason_in) {
  const auto [state, reason] = mission_.end(state_in, reason_in);
  mission_.phase = Phase::kDone;
  mission_.end_state = state;
  mission_.end_reason = reason;
  decision_.reset();
  in_flight_.reset();
  save_checkpoint();
  counters_.add("mission." + state);
  (state == "done" ? core::log_info("mission ", state, " after ", mission_.views, " views: ", reason)
                   : core::log_error("mission ", state, " after ", mission_.views, " views: ", reason));
  publish_progress(state, reason);
  status_.publish("running", state == "done" ? "" : reason);
}

void PlannerNode::check_mission_timeout() {
  if (!mission_active() || decision_) return;
  const auto waited = Clock::now() - mission_.phase_since;
  if ((mission_.phase == Phase::kWaitMapInfo || mission_.phase == Phase::kWaitBelief) &&
      waited >= std::chrono::duration<double>(config_.view_data_timeout_s)) {
    view_data_missing();
    return;
  }
  if (waited < std::chrono::duration<double>(config_.view_timeout_s)) return;
  static const char* names[] = {"idle", "the gateway's answer", "the view's map version", "the view's target belief",
                                "candidates of the view's map version", "deciding", "done"};
  end_mission("failed", std::string("no progress for ") + std::to_string(config_.view_timeout_s) + " s waiting for " +
                            names[static_cast<int>(mission_.phase)]);
}

bus::Reply PlannerNode::on_request(const std::string& op, const std::string& body) {
  if (op == "start") {
    std::uint32_t views = 100;
    bool search = false;
    try {
      const auto j = body.empty() ? nlohmann::json::object() : nlohmann::json::parse(body);
      const auto v = j.value("views", 100.0);
      if (!std::isfinite(v) || v < 1 || v > 100000) return {2, "views must be in 1..100000", ""};
      views = static_cast<std::uint32_t>(v);
      search = j.value("search", false);
    } catch (const std::exception& e) {
      return {2, std::string("bad start request: ") + e.what(), ""};
    }
    if (!queue_.push(Start{views, search})) return {2, "the planner's queue is full", ""};
    return {0, "queued", ""};
  }
  if (op == "stop") {  // body: {"state": "done" | "interrupted" | "failed", "reason": "..."}, both optional
    Stop stop;
    try {
      const auto j = body.empty() ? nlohmann::json::object() : nlohmann::json::parse(body);
      stop.state = j.value("state", stop.state);
      stop.reason = j.value("reason", stop.reason);
    } catch (const std::exception& e) {
      return {2, std::string("bad stop request: ") + e.what(), ""};
    }
    if (stop.state != "done" && stop.state != "interrupted" && stop.state != "failed")
      return {2, "stop: state must be done, interrupted or failed", ""};
    if (!queue_.push(stop)) return {2, "the planner's queue is full", ""};
    return {0, "queued", ""};
  }
  return answer(op);
}

bus::Reply PlannerNode::answer(const std::string& op) {
  if (op == "redecide") {
    if (!queue_.push(Redecide{})) return {2, "the planner's queue is full", ""};
    return {0, "queued", ""};
  }
  if (op == "stats") {
    nlohmann::json j;
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      j["last_decision"] = last_decision_;
    }
    j["counters"] = counters_.snapshot();
    return {0, "ok", j.dump()};
  }
  if (op == "mission") {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    return {0, "ok", mission_json_.dump()};
  }
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::planner
