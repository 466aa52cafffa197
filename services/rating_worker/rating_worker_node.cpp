// rating_worker node: DDS wiring around common/rating (see rating_worker_node.hpp).
#include "rating_worker_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_target.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/visibility/visibility_map.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <thread>

namespace vsearch::rating_worker {

using namespace std::chrono_literals;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string default_id() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  std::string h(host);
  for (char& c : h)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return (h.empty() ? std::string("worker") : h) + "-" + std::to_string(getpid());
}
}  // namespace

void RatingWorkerConfig::validate() const {
  const std::string c = "rating_worker";
  rating_params().validate();
  core::require(std::isfinite(heartbeat_ms) && heartbeat_ms >= 10 && heartbeat_ms <= 5000, c, "heartbeat_ms",
                heartbeat_ms, "must be in [10, 5000]");
  core::require(std::isfinite(job_wait_s) && job_wait_s > 0 && job_wait_s <= 600, c, "job_wait_s", job_wait_s,
                "must be in (0, 600]");
  core::require(std::isfinite(job_delay_ms) && job_delay_ms >= 0 && job_delay_ms <= 60000, c, "job_delay_ms",
                job_delay_ms, "must be in [0, 60000]");
  core::require(warm_pan_bins >= -1 && warm_pan_bins <= 3600, c, "warm_pan_bins", warm_pan_bins,
                "must be in [-1, 3600] (0: the visibility map's default, -1: none)");
  core::require(warm_tilt_bins >= -1 && warm_tilt_bins <= 1800, c, "warm_tilt_bins", warm_tilt_bins,
                "must be in [-1, 1800] (0: the visibility map's default, -1: none)");
  for (char ch : worker_id)
    core::require(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-', c, "worker_id",
                  static_cast<double>(ch), "may hold letters, digits, '_' and '-' only (it names a topic)");
}

RatingWorkerConfig RatingWorkerConfig::from_json(const nlohmann::json& j) {
  RatingWorkerConfig cfg;
  core::ConfigReader r(j, "rating_worker");
  r.get("worker_id", cfg.worker_id);
  r.get("rmin", cfg.rmin);
  r.get("rmax", cfg.rmax);
  r.get("rho_range", cfg.rho_range);
  r.get("elevation_full", cfg.elevation_full);
  r.get("elevation_zero", cfg.elevation_zero);
  r.get("rays_x", cfg.rays_x);
  r.get("rays_y", cfg.rays_y);
  r.get("heartbeat_ms", cfg.heartbeat_ms);
  r.get("job_wait_s", cfg.job_wait_s);
  r.get("job_delay_ms", cfg.job_delay_ms);
  r.get("warm_pan_bins", cfg.warm_pan_bins);
  r.get("warm_tilt_bins", cfg.warm_tilt_bins);
  r.finish();
  cfg.validate();
  return cfg;
}

nlohmann::json RatingWorkerConfig::to_json() const {
  return {{"worker_id", worker_id},
          {"rmin", rmin},
          {"rmax", rmax},
          {"rho_range", rho_range},
          {"elevation_full", elevation_full},
          {"elevation_zero", elevation_zero},
          {"rays_x", rays_x},
          {"rays_y", rays_y},
          {"heartbeat_ms", heartbeat_ms},
          {"job_wait_s", job_wait_s},
          {"job_delay_ms", job_delay_ms},
          {"warm_pan_bins", warm_pan_bins},
          {"warm_tilt_bins", warm_tilt_bins}};
}

void RatingWorkerConfig::apply_robot(const core::RobotDescription& robot) {
  hfov_deg = robot.hfov / kDeg;
  vfov_deg = robot.vfov / kDeg;
  z_head = robot.visual_plane_height;
}

rating::RatingParams RatingWorkerConfig::rating_params() const {
  rating::RatingParams p;
  p.rmin = rmin;
  p.rmax = rmax;
  p.rho_range = rho_range;
  p.elevation_full = elevation_full;
  p.elevation_zero = elevation_zero;
  p.hfov = hfov_deg * kDeg;
  p.vfov = vfov_deg * kDeg;
  p.rays_x = rays_x;
  p.rays_y = rays_y;
  p.z_head = z_head;
  return p;
}

RatingWorkerNode::RatingWorkerNode(const RatingWorkerConfig& config)
    : config_(config),
      id_(config.worker_id.empty() ? default_id() : config.worker_id),
      participant_(bus::BusOptions::from(config.domain, "rating_worker-" + id_)),
      status_(participant_, "rating_worker-" + id_, counters_) {
  config_.validate();
  requester_ = std::make_unique<bus::Requester>(participant_, "rating_worker-" + id_);
  replica_ = std::make_unique<bus::MapReplica>(counters_, status_, *requester_, bus::MapReplica::Listener{});
  result_out_ = participant_.writer<msg::RatingResultPubSubType>(bus::kRatingResult);
  heartbeat_out_ = participant_.writer<msg::WorkerHeartbeatPubSubType>(bus::kRatingHeartbeat);
  snapshot_in_ = participant_.reader<msg::MapSnapshotPubSubType>(bus::kMapSnapshot, [this](const msg::MapSnapshot& s) {
    if (!queue_.push(s)) counters_.add("rejected.queue_full");
  });
  delta_in_ = participant_.reader<msg::MapDeltaPubSubType>(bus::kMapDelta, [this](const msg::MapDelta& d) {
    if (!queue_.push(d)) counters_.add("rejected.queue_full");
  });
  job_in_ = std::make_unique<bus::Reader<msg::RatingJobPubSubType>>(
      participant_, std::string(bus::kRatingJobPrefix) + id_, bus::kRatingJobQos, [this](const msg::RatingJob& j) {
        if (!queue_.push(j)) {
          counters_.add("rejected.queue_full");
          core::log_warn("job ", j.job_id(), " dropped: the queue is full");
        }
      });
  target_in_ = participant_.reader<msg::TargetProbabilityPubSubType>(bus::kTargetProbability,
                                                                     [this](const msg::TargetProbability& t) {
                                                                       if (!queue_.push(t)) counters_.add("rejected.queue_full");
                                                                     });
  status_.track(*snapshot_in_, bus::kMapSnapshot.name);
  status_.track(*delta_in_, bus::kMapDelta.name);
  status_.track(*job_in_, std::string(bus::kRatingJobPrefix) + id_);
  status_.track(*result_out_, bus::kRatingResult.name);
}

RatingWorkerNode::~RatingWorkerNode() {
  stopping_ = true;
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
  replica_.reset();  // a snapshot request in flight uses requester_
}

void RatingWorkerNode::run() {
  status_.publish("running");
  core::log_info("worker ", id_, " ready on domain ", participant_.options().domain_id, ", jobs on ",
                 bus::kRatingJobPrefix, id_);
  const auto period = std::chrono::microseconds(static_cast<long>(config_.heartbeat_ms * 1000));
  heartbeat_thread_ = std::thread([this, period] {
    while (!stopping_ && !core::stop_requested()) {
      heartbeat();
      std::this_thread::sleep_for(period);
    }
  });
  while (!core::stop_requested()) {
    queued_ = static_cast<std::uint32_t>(pending_.size() + queue_.size());
    version_ = replica_->version();
    if (auto w = queue_.pop(20ms)) {
      try {
        std::visit([&](const auto& item) { handle(item); }, *w);
      } catch (const std::exception& e) {
        counters_.add("errors");
        core::log_error("at map version ", replica_->version(), ": ", e.what());
        status_.publish("running", e.what());
      }
    }
    serve_pending();
    replica_->tick();
    prepare_templates();
    status_.tick("running");
  }
  status_.publish("stopping");
}

void RatingWorkerNode::heartbeat() {
  msg::WorkerHeartbeat h;
  h.header().stamp(bus::now_stamp());
  h.header().seq(++heartbeat_seq_);
  h.header().map_version(version_);
  h.worker_id(id_);
  h.queued_jobs(queued_);
  h.replica_version(version_);
  heartbeat_out_->write(h);
}

void RatingWorkerNode::handle(const msg::RatingJob& j) {
  if (j.worker_id() != id_) {
    counters_.add("rejected.not_mine");
    core::log_warn("job ", j.job_id(), " names worker '", j.worker_id(), "', not this one (", id_, "): ignored");
    return;
  }
  if (j.candidates().size() != j.candidate_index().size()) {
    refuse(j, 2,
           "job " + std::to_string(j.job_id()) + " has " + std::to_string(j.candidates().size()) + " candidates but " +
               std::to_string(j.candidate_index().size()) + " indices",
           "rejected.malformed_job");
    return;
  }
  pending_.push_back({j, std::chrono::steady_clock::now()});
  serve_pending();
}

// A target probability is kept when it is consistent (size, finite, >= 0) and newer.
void RatingWorkerNode::handle(const msg::TargetProbability& t) {
  probability::ProbabilityGrid g = bus::from_msg(t);
  try {
    g.validate("map/target_probability version " + std::to_string(t.version()));
  } catch (const std::invalid_argument& e) {
    counters_.add("rejected.bad_target_probability");
    core::log_warn(e.what(), ": rejected");
    status_.publish("running", e.what());
    return;
  }
  if (target_ && target_version_ >= t.version()) return;
  target_ = std::move(g);
  target_version_ = t.version();
}

// Jobs whose version the replica has are rated; those that waited too long are refused.
void RatingWorkerNode::serve_pending() {
  const auto now = std::chrono::steady_clock::now();
  for (auto it = pending_.begin(); it != pending_.end();) {
    const std::uint64_t want = it->job.header().map_version();
    const std::uint64_t want_p = it->job.probability_version();
    if (replica_->fed() && replica_->version() >= want && (want_p == 0 || (target_ && target_version_ >= want_p))) {
      const msg::RatingJob job = std::move(it->job);
      it = pending_.erase(it);
      rate(job);
      continue;
    }
    if (now - it->since > std::chrono::duration<double>(config_.job_wait_s)) {
      const msg::RatingJob job = std::move(it->job);
      it = pending_.erase(it);
      refuse(job, 1,
             "job " + std::to_string(job.job_id()) + " names map version " + std::to_string(want) +
                 ", which did not arrive in " + std::to_string(config_.job_wait_s) + " s (replica at version " +
                 std::to_string(replica_->version()) + ")",
             "rejected.unknown_version");
      continue;
    }
    ++it;
  }
}

void RatingWorkerNode::make_rater(const rating::RatingParams& params) {
  rater_ = std::make_unique<rating::Rater>(*view_, probability_, params, templates_);
  rated_ = {};
}

// While no work waits: the ray templates the jobs wanted (they were rated with the DDA meanwhile)
// and those of the warm bins' centres, so that a decision's new orientations seldom go without
// theirs. (Making the newest version's view ahead too was tried: in missions most versions are
// glances that no decision rates, and the real maps' missions took 10-20 % longer.)
void RatingWorkerNode::prepare_templates() {
  if (!replica_->fed() || queue_.size() > 0 || !pending_.empty()) return;
  // A template takes about 2 ms: build them back to back while nothing arrives.
  const double plane = plane_of_last_job();
  while (queue_.size() == 0 && !core::stop_requested() &&
         (templates_->prepare_wanted(plane) || warm_template()))
    counters_.add("templates_warmed");
}

// The warm bins at the plane the last job rated at (before any job: this worker's own), for the
// map's resolution, with the parameters a Rater makes of them (rating::Rater::params()).
bool RatingWorkerNode::warm_template() {
  if (config_.warm_pan_bins < 0 || config_.warm_tilt_bins < 0) return false;
  const double res = replica_->map().resolution();
  rating::RatingParams params = config_.rating_params();
  params.z_head = plane_of_last_job();
  params.rays_x = params.rays_across(res);
  params.rays_y = params.rays_down(res);
  visibility::VisibilityParams vp;  // its bins' centres, as the visibility map computes them
  vp.hfov = config_.hfov_deg * kDeg;
  vp.vfov = config_.vfov_deg * kDeg;
  vp.n_pan = config_.warm_pan_bins;
  vp.n_tilt = config_.warm_tilt_bins;
  const int np = vp.pan_bins(), nt = vp.tilt_bins();
  if (warm_plane_ != params.z_head || warm_resolution_ != res) {
    warm_plane_ = params.z_head;
    warm_resolution_ = res;
    warm_next_ = 0;
  }
  while (warm_next_ < static_cast<std::size_t>(np) * static_cast<std::size_t>(nt)) {
    const int k = static_cast<int>(warm_next_ / static_cast<std::size_t>(nt)),
              j = static_cast<int>(warm_next_ % static_cast<std::size_t>(nt));
    ++warm_next_;
    if (templates_->prepare(params, res, core::wrap_angle(vp.pan_center(k)), vp.tilt_center(j)))
      return true;  // else a job built it already
  }
  return false;
}

void RatingWorkerNode::refresh_view(std::uint64_t probability_version, double plane) {
  const std::uint64_t pv = probability_version == 0 || !target_ ? 0 : target_version_;
  rating::RatingParams params = config_.rating_params();
  params.z_head = plane;
  if (view_ && view_version_ == replica_->version() && probability_version_ == pv) {
    if (rater_ && rater_->params().z_head != plane) make_rater(params);
    return;
  }
  rater_.reset();
  if (!view_ || view_version_ != replica_->version())
    view_ = std::make_unique<world::DenseView>(world::DenseView::of_known(replica_->map()));
  view_version_ = replica_->version();
  probability_version_ = pv;
  const auto& cells = view_->cells();
  if (pv > 0) {
    // The map server's p, each of its voxels shared evenly by the view's voxels inside it.
    const auto& t = *target_;
    const double share = std::pow(view_->resolution() / t.resolution, 3);
    const auto& d = view_->dims();
    probability_.assign(cells.size(), 0.0f);
    for (int z = 0; z < d.z(); ++z)
      for (int y = 0; y < d.y(); ++y)
        for (int x = 0; x < d.x(); ++x)
          if (const auto i = t.voxel_at(view_->center(x, y, z)))
            probability_[view_->index(x, y, z)] = static_cast<float>(t.p[*i] * share);
    make_rater(params);
    return;
  }
  // Uniform target probability over the voxels that can hold it (not occupied).
  std::size_t open = 0;
  for (auto c : cells) open += static_cast<world::VoxelState>(c) != world::VoxelState::kOccupied;
  probability_.assign(cells.size(), 0.0f);
  if (open) {
    const float p = 1.0f / static_cast<float>(open);
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (static_cast<world::VoxelState>(cells[i]) != world::VoxelState::kOccupied) probability_[i] = p;
  }
  make_rater(params);
}

void RatingWorkerNode::rate(const msg::RatingJob& j) {
  const auto t0 = std::chrono::steady_clock::now();
  if (config_.job_delay_ms > 0)  // heartbeats go on meanwhile (their own thread): only the work is slow
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(config_.job_delay_ms));
  // The visual plane: the robot's head height the planner rates at (0: this worker's own, from
  // the robot description: a floor at z = 0).
  const double plane = j.head_height() != 0.0 && std::isfinite(j.head_height()) ? j.head_height() : config_.z_head;
  refresh_view(j.probability_version(), plane);
  last_plane_ = plane;
  msg::RatingResult r = result_for(j);
  const auto& w = j.weights();
  std::vector<msg::CandidateRating> out(j.candidates().size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& c = j.candidates()[i];
    out[i].index(j.candidate_index()[i]);
    if (!std::isfinite(c.x()) || !std::isfinite(c.y()) || !std::isfinite(c.pan()) || !std::isfinite(c.tilt()) ||
        std::abs(c.tilt()) > 3.14159265358979323846 / 2 + 1e-9) {
      out[i].error(1);
      ++bad;
      continue;
    }
    const rating::Terms t = rater_->rate({c.x(), c.y(), c.pan(), c.tilt()});
    out[i].dp(t.dp);
    out[i].i_min(t.i_min);
    out[i].i_max(t.i_max);
    out[i].n(t.n);
    // The job's weights rule: the planner chooses them for its strategy.
    const double ni = rating::new_information(t, w.alpha_avg(), w.alpha_err());
    out[i].ni(ni);
    out[i].mc(0.0);  // the planner adds the motion cost (it holds the navigation function)
    out[i].rf(w.lambda_dp() * t.dp + w.lambda_ni() * ni);
    out[i].error(0);
  }
  if (bad) {
    counters_.add("rejected.bad_configuration", bad);
    core::log_warn("job ", j.job_id(), ": ", bad, " of ", out.size(),
                   " configurations are not finite or tilt beyond +-90 degrees: error 1");
  }
  double best_dp = 0, best_ni = 0;
  for (const auto& o : out) {
    best_dp = std::max(best_dp, o.dp());
    best_ni = std::max(best_ni, o.ni());
  }
  r.ratings(std::move(out));
  r.error_code(0);
  result_out_->write(r);
  counters_.add("jobs");
  counters_.add("candidates", j.candidates().size());
  const rating::RateCounts rc = rater_->counts();  // this Rater's, since its map version
  counters_.add("rated.templated", rc.templated - rated_.templated);
  counters_.add("rated.dda", rc.dda - rated_.dda);
  rated_ = rc;
  core::log_info("job ", j.job_id(), " (decision ", j.decision_id(), "): ", j.candidates().size(),
                 " candidates at map version ", replica_->version(), ", p version ", probability_version_,
                 " (best DP ", best_dp, ", best NI ", best_ni, ") in ",
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(), " ms");
}

// The answer to a job: its ids, this worker, the replica version the terms were computed at.
msg::RatingResult RatingWorkerNode::result_for(const msg::RatingJob& j) {
  msg::RatingResult r;
  r.header().stamp(bus::now_stamp());
  r.header().seq(++seq_);
  r.header().map_version(replica_->version());
  r.job_id(j.job_id());
  r.decision_id(j.decision_id());
  r.worker_id(id_);
  return r;
}

void RatingWorkerNode::refuse(const msg::RatingJob& j, int code, const std::string& why, const char* counter) {
  counters_.add(counter);
  core::log_warn(why);
  msg::RatingResult r = result_for(j);
  r.error_code(code);
  r.error_message(why);
  result_out_->write(r);
}

}  // namespace vsearch::rating_worker
