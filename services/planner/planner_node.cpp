// planner node: candidate examination, rating jobs over the workers, the decision (see planner_node.hpp).
#include "planner_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"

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
  for (auto [name, v] : {std::pair{"half_length", half_length}, {"half_width", half_width},
                         {"safety_margin", safety_margin}, {"free_radius", free_radius}})
    core::require(std::isfinite(v) && v >= 0 && v <= 10, c, name, v, "must be in [0, 10] metres");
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
  r.get("half_length", cfg.half_length);
  r.get("half_width", cfg.half_width);
  r.get("safety_margin", cfg.safety_margin);
  r.get("free_radius", cfg.free_radius);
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
          {"half_length", half_length},
          {"half_width", half_width},
          {"safety_margin", safety_margin},
          {"free_radius", free_radius}};
}

navigation::FootprintParams PlannerConfig::footprint() const {
  navigation::FootprintParams f;
  f.half_length = half_length;
  f.half_width = half_width;
  f.safety_margin = safety_margin;
  f.unknown_blocked = true;  // walk on known floor, and on the unseen floor around the robot:
  f.free_radius = free_radius;
  return f;
}

PlannerNode::PlannerNode(const PlannerConfig& config)
    : config_(config),
      participant_(bus::BusOptions::from(config.domain, "planner")),
      status_(participant_, "planner", counters_) {
  config_.validate();
  next_view_out_ = participant_.writer<msg::NextViewPubSubType>(bus::kNextView);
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
  status_.track(*candidates_in_, bus::kCandidates.name);
  status_.track(*grid_in_, bus::kMapGrid2D.name);
  status_.track(*robot_in_, bus::kRobotState.name);
  status_.track(*heartbeat_in_, bus::kRatingHeartbeat.name);
  status_.track(*result_in_, bus::kRatingResult.name);
  status_.track(*next_view_out_, bus::kNextView.name);
  replier_ = std::make_unique<bus::Replier>(participant_, "planner", [this](const std::string& op, const std::string& b) {
    return on_request(op, b);
  });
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
    status_.tick("running");
  }
  status_.publish("stopping");
}

void PlannerNode::handle(const msg::Grid2D& g) {
  if (g.kind() != msg::GRID_OBSTACLES) return;
  if (g.width() == 0 || g.height() == 0 || g.cells().size() != static_cast<std::size_t>(g.width()) * g.height() ||
      !(g.resolution() > 0) || !std::isfinite(g.origin_x()) || !std::isfinite(g.origin_y())) {
    counters_.add("rejected.bad_grid");
    core::log_warn("map/grid2d version ", g.header().map_version(), " rejected: ", g.width(), " x ", g.height(),
                   " cells, ", g.cells().size(), " values, resolution ", g.resolution());
    return;
  }
  if (grid_ && g.header().map_version() < grid_version_) return;
  grid_ = bus::from_msg(g);
  grid_version_ = g.header().map_version();
}

void PlannerNode::handle(const msg::RobotState& r) {
  const auto& p = r.body();
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.yaw()) || !std::isfinite(r.head_pan()) ||
      !std::isfinite(r.head_tilt())) {
    counters_.add("rejected.bad_robot_state");
    return;
  }
  robot_ = r;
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
  d.blocked = navigation::inflate(d.grid, config_.footprint(), body.x(), body.y());
  d.nf = navigation::navigation_function(d.grid, d.blocked, body.x(), body.y());
  // Candidate examination: the distance criterion on NF, then the best K by visibility.
  const auto& cands = c.candidates();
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
  decision_ = std::move(d);
  if (decision_->jobs.empty()) {
    finish("nothing to rate");
    return;
  }
  dispatch();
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
  w.lambda_dp(config_.lambda_dp);
  w.lambda_ni(config_.lambda_ni);
  w.lambda_mc(config_.lambda_mc);
  w.alpha_avg(config_.alpha_avg);
  w.alpha_err(config_.alpha_err);
  w.alpha_nf(config_.alpha_nf);
  w.alpha_p(config_.alpha_p);
  w.alpha_t(config_.alpha_t);
  m.weights(w);
  msg::SensorConfiguration cur;
  cur.x(d.current.x);
  cur.y(d.current.y);
  cur.pan(d.current.pan);
  cur.tilt(d.current.tilt);
  m.current(cur);
  std::vector<msg::SensorConfiguration> cs;
  cs.reserve(job.indices.size());
  for (std::uint32_t i : job.indices) cs.push_back(d.set.candidates()[i].config());
  m.candidates(std::move(cs));
  m.candidate_index(job.indices);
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

void PlannerNode::finish(const char* why) {
  Decision& d = *decision_;
  const auto t_end = Clock::now();
  const auto& cands = d.set.candidates();
  navigation::MotionWeights mw;
  mw.alpha_nf = config_.alpha_nf;
  mw.alpha_p = config_.alpha_p;
  mw.alpha_t = config_.alpha_t;
  struct Option {
    std::uint32_t index;
    double rf;
  };
  std::vector<Option> options;
  std::size_t rated = 0;
  for (std::uint32_t i : d.chosen) {
    const auto& r = d.ratings[i];
    if (!r || r->error) continue;
    ++rated;
    const auto& s = cands[i].config();
    const double mc = navigation::motion_cost(d.nf, d.current, {s.x(), s.y(), s.pan(), s.tilt()}, mw);
    options.push_back({i, r->rf_worker - config_.lambda_mc * mc});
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
    for (std::uint32_t i : d.chosen) options.push_back({i, static_cast<double>(cands[i].visibility())});
    if (!d.chosen.empty()) reason += ", chosen by visibility";
    counters_.add("decisions.unrated");
  }
  std::stable_sort(options.begin(), options.end(), [](const Option& a, const Option& b) { return a.rf > b.rf; });
  std::optional<navigation::Path> path;
  const Option* best = nullptr;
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

bus::Reply PlannerNode::on_request(const std::string& op, const std::string&) {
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
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::planner
