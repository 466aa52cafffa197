// visibility_map node: DDS wiring around common/visibility (see visibility_map_node.hpp).
#include "visibility_map_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/convert_robot.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/visibility/pictures.hpp"
#include "vsearch/world_model/dense_view.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace vsearch::visibility_map {

using namespace std::chrono_literals;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kMaxBatch = 64;                         // work items folded into one pass...
constexpr auto kMaxBatchTime = 1s;                            // ...or as many as arrive within this

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
bool odd_in(int v, int lo, int hi) { return v >= lo && v <= hi && v % 2 == 1; }
}  // namespace

void VisibilityMapConfig::validate() const {
  const std::string c = "visibility_map";
  core::require(std::isfinite(rmin) && rmin >= 0, c, "rmin", rmin, "must be >= 0 metres");
  core::require(std::isfinite(rmax) && rmax > rmin, c, "rmax", rmax, "must be > rmin (" + std::to_string(rmin) + ")");
  core::require(rmax <= 50, c, "rmax", rmax, "must be <= 50 metres");
  core::require(std::isfinite(hfov_deg) && hfov_deg > 0 && hfov_deg <= 180, c, "hfov_deg", hfov_deg,
                "must be in (0, 180] degrees");
  core::require(std::isfinite(vfov_deg) && vfov_deg > 0 && vfov_deg <= 180, c, "vfov_deg", vfov_deg,
                "must be in (0, 180] degrees");
  core::require(n_pan >= 0 && n_pan <= 360, c, "n_pan", n_pan, "must be in 0..360 (0: from hfov_deg)");
  core::require(n_tilt >= 0 && n_tilt <= 180, c, "n_tilt", n_tilt, "must be in 0..180 (0: from vfov_deg)");
  core::require(std::isfinite(z_floor), c, "z_floor", z_floor, "must be finite");
  core::require(std::isfinite(z_head) && z_head > z_floor, c, "z_head", z_head,
                "must be above z_floor (" + std::to_string(z_floor) + ")");
  core::require(std::isfinite(footprint_radius) && footprint_radius >= 0 && footprint_radius <= 10, c,
                "footprint_radius", footprint_radius, "must be in [0, 10] metres");
  core::require(std::isfinite(safety_margin) && safety_margin >= 0 && safety_margin <= 10, c, "safety_margin",
                safety_margin, "must be in [0, 10] metres");
  core::require(std::isfinite(blind_radius) && blind_radius >= 0 && blind_radius <= 10, c, "blind_radius",
                blind_radius, "must be in [0, 10] metres");
  core::require(odd_in(window_xy, 1, 101), c, "window_xy", window_xy, "must be odd, in 1..101 cells");
  core::require(odd_in(window_orientation, 1, 101), c, "window_orientation", window_orientation,
                "must be odd, in 1..101 bins");
  core::require(max_candidates >= 0, c, "max_candidates", static_cast<double>(max_candidates),
                "must be >= 0 (0: all local maxima)");
  core::require(std::isfinite(grid_chunk) && grid_chunk >= 0.1 && grid_chunk <= 1000, c, "grid_chunk",
                grid_chunk, "must be in [0.1, 1000] metres");
  core::require(std::isfinite(bridge) && bridge >= 0 && bridge <= 10, c, "bridge", bridge,
                "must be in [0, 10] metres");
  core::require(std::isfinite(grid_margin) && grid_margin >= 0 && grid_margin <= 100, c, "grid_margin", grid_margin,
                "must be in [0, 100] metres");
  core::require(std::isfinite(robot_move_threshold) && robot_move_threshold >= 0, c, "robot_move_threshold",
                robot_move_threshold, "must be >= 0 metres");
  core::require(std::isfinite(walkable_known_fraction) && walkable_known_fraction > 0 && walkable_known_fraction <= 1, c,
                "walkable_known_fraction", walkable_known_fraction, "must be in (0, 1]");
  core::require(std::isfinite(walkable_low_fraction) && walkable_low_fraction >= 0 && walkable_low_fraction <= 1, c,
                "walkable_low_fraction", walkable_low_fraction, "must be in [0, 1]");
  core::require(std::isfinite(body_top) && body_top > z_floor, c, "body_top", body_top, "must be above z_floor");
  core::require(threads >= 0 && threads <= visibility::VisibilityMap::kMaxThreads, c, "threads", threads,
                "must be in 0.." + std::to_string(visibility::VisibilityMap::kMaxThreads) +
                    " (0: the machine's cores, up to " +
                    std::to_string(visibility::VisibilityMap::kDefaultThreads) + ")");
}

VisibilityMapConfig VisibilityMapConfig::from_json(const nlohmann::json& j) {
  VisibilityMapConfig cfg;
  core::ConfigReader r(j, "visibility_map");
  r.get("rmin", cfg.rmin);
  r.get("rmax", cfg.rmax);
  r.get("n_pan", cfg.n_pan);
  r.get("n_tilt", cfg.n_tilt);
  r.get("z_floor", cfg.z_floor);
  r.get("blind_radius", cfg.blind_radius);
  r.get("unknown_walkable", cfg.unknown_walkable);
  r.get("bridge", cfg.bridge);
  r.get("window_xy", cfg.window_xy);
  r.get("window_orientation", cfg.window_orientation);
  r.get("max_candidates", cfg.max_candidates);
  r.get("grid_margin", cfg.grid_margin);
  r.get("grid_chunk", cfg.grid_chunk);
  r.get("robot_move_threshold", cfg.robot_move_threshold);
  r.get("walkable_known_fraction", cfg.walkable_known_fraction);
  r.get("walkable_low_fraction", cfg.walkable_low_fraction);
  r.get("threads", cfg.threads);
  r.finish();
  cfg.validate();
  return cfg;
}

nlohmann::json VisibilityMapConfig::to_json() const {
  return {{"rmin", rmin},
          {"rmax", rmax},
          {"n_pan", n_pan},
          {"n_tilt", n_tilt},
          {"z_floor", z_floor},
          {"blind_radius", blind_radius},
          {"unknown_walkable", unknown_walkable},
          {"bridge", bridge},
          {"window_xy", window_xy},
          {"window_orientation", window_orientation},
          {"max_candidates", max_candidates},
          {"grid_margin", grid_margin},
          {"grid_chunk", grid_chunk},
          {"robot_move_threshold", robot_move_threshold},
          {"walkable_known_fraction", walkable_known_fraction},
          {"walkable_low_fraction", walkable_low_fraction},
          {"threads", threads}};
}

void VisibilityMapConfig::apply_robot(const core::RobotDescription& robot) {
  hfov_deg = robot.hfov * 180.0 / kPi;
  vfov_deg = robot.vfov * 180.0 / kPi;
  z_head = robot.visual_plane_height;
  body_top = robot.body_height;
  step_max = robot.step_max;
  body_area = robot.footprint_area();
  footprint_radius = robot.footprint_radius();
  safety_margin = robot.safety_margin;
}

visibility::VisibilityParams VisibilityMapConfig::visibility_params() const {
  visibility::VisibilityParams p;
  p.rmin = rmin;
  p.rmax = rmax;
  p.hfov = hfov_deg * kPi / 180.0;
  p.vfov = vfov_deg * kPi / 180.0;
  p.n_pan = n_pan;
  p.n_tilt = n_tilt;
  p.z_head = z_head;
  return p;
}

visibility::ReachableParams VisibilityMapConfig::reachable_params() const {
  visibility::ReachableParams p;
  p.footprint_radius = footprint_radius;
  p.safety_margin = safety_margin;
  p.blind_radius = blind_radius;
  p.unknown_walkable = unknown_walkable;
  p.bridge = bridge;
  return p;
}

visibility::LocalMaximaParams VisibilityMapConfig::maxima_params() const {
  visibility::LocalMaximaParams p;
  p.window_xy = window_xy;
  p.window_orientation = window_orientation;
  p.max_candidates = static_cast<std::size_t>(max_candidates);
  p.threads = threads;
  return p;
}

VisibilityMapNode::VisibilityMapNode(const VisibilityMapConfig& config)
    : config_(config),
      vparams_(config.visibility_params()),
      participant_(bus::BusOptions::from(config.domain, "visibility_map")),
      status_(participant_, "visibility_map", counters_) {
  config_.validate();
  vparams_.validate();
  requester_ = std::make_unique<bus::Requester>(participant_, "visibility_map");
  replica_ = std::make_unique<bus::MapReplica>(counters_, status_, *requester_,
                                               bus::MapReplica::Listener{[this] { replaced(); },
                                                                         [this](const world::MapDelta& d) { applied(d); }});
  candidates_out_ = participant_.writer<msg::CandidateSetPubSubType>(bus::kCandidates);
  heat_out_ = participant_.writer<msg::VisibilityHeatPubSubType>(bus::kVisibilityHeat);
  snapshot_in_ = participant_.reader<msg::MapSnapshotPubSubType>(
      bus::kMapSnapshot, [this](const msg::MapSnapshot& s) { enqueue(s, bus::kMapSnapshot.name); });
  delta_in_ = participant_.reader<msg::MapDeltaPubSubType>(
      bus::kMapDelta, [this](const msg::MapDelta& d) { enqueue(d, bus::kMapDelta.name); });
  robot_in_ = participant_.reader<msg::RobotStatePubSubType>(
      bus::kRobotState, [this](const msg::RobotState& r) { enqueue(r, bus::kRobotState.name); });
  status_.track(*snapshot_in_, bus::kMapSnapshot.name);
  status_.track(*delta_in_, bus::kMapDelta.name);
  status_.track(*robot_in_, bus::kRobotState.name);
  status_.track(*candidates_out_, bus::kCandidates.name);
  replier_ = std::make_unique<bus::Replier>(participant_, "visibility_map",
                                            [this](const std::string& op, const std::string& body) {
                                              return on_request(op, body);
                                            });
  core::log_info("visibility map: ", vparams_.pan_bins(), " pan x ", vparams_.tilt_bins(), " tilt bins, R in [",
                 config_.rmin, ", ", config_.rmax, "] m, visual plane at ", config_.z_head, " m");
}

// The replica first: a snapshot request in flight uses requester_.
VisibilityMapNode::~VisibilityMapNode() { replica_.reset(); }

// Runs on a DDS receive thread: queue and return.
void VisibilityMapNode::enqueue(Work w, const char* topic) {
  if (!queue_.push(std::move(w))) {
    counters_.add("rejected.queue_full");
    core::log_warn(topic, " sample dropped: ", queue_.size(), " samples already wait");
  }
}

void VisibilityMapNode::run() {
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id);
  while (!core::stop_requested()) {
    if (auto w = queue_.pop(50ms)) {
      Batch b;
      b.from_version = map().version();
      try {
        std::visit([&](const auto& item) { handle(item, b); }, *w);
        const auto batch_start = std::chrono::steady_clock::now();
        for (std::size_t n = 1; n < kMaxBatch && std::chrono::steady_clock::now() - batch_start < kMaxBatchTime; ++n) {
          auto more = queue_.pop(0ms);
          if (!more) break;
          std::visit([&](const auto& item) { handle(item, b); }, *more);
        }
        if (b.versions > 0 || b.robot_moved) {
          std::lock_guard<std::mutex> lock(results_mutex_);
          update_visibility(b);
          evaluate(b);
        }
      } catch (const std::exception& e) {
        counters_.add("errors");
        core::log_error("at map version ", map().version(), ": ", e.what());
        status_.publish("running", e.what());
      }
      status_.publish("running");
    }
    replica_->tick();
    status_.tick("running");
  }
  status_.publish("stopping");
}

void VisibilityMapNode::handle(const msg::MapSnapshot& s, Batch& b) {
  batch_ = &b;
  replica_->handle(s);
  batch_ = nullptr;
}

void VisibilityMapNode::handle(const msg::MapDelta& d, Batch& b) {
  batch_ = &b;
  replica_->handle(d);
  batch_ = nullptr;
}

// The replica was replaced by a snapshot: the boundary from scratch, a full recompute.
void VisibilityMapNode::replaced() {
  tracker_.reset(map());
  projection_version_ = ~std::uint64_t{0};  // a snapshot may hold another map at the same version
  ++batch_->versions;
  batch_->full = true;
  core::log_info("replica at version ", map().version(), ": ", tracker_.size(), " boundary voxels");
}

// A delta was applied: the boundary's change, and the incremental update when the grid holds.
void VisibilityMapNode::applied(const world::MapDelta& d) {
  Batch& b = *batch_;
  const visibility::BoundaryChange change = tracker_.update(map(), d);
  ++b.versions;
  b.added += change.added.size();
  b.removed += change.removed.size();
  if (b.full || !vm_) {
    b.full = true;
    return;
  }
  Eigen::Vector3d lo, hi;
  if (!map().known_bounds(lo, hi)) {
    b.full = true;
    return;
  }
  const auto grid = config_grid(lo, hi);
  if (grid != vm_->grid()) {
    b.full = true;
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(results_mutex_);
    vm_->update(change.added, change.removed);
    if (b.versions == 1 || results_.visibility_kind != "incremental") results_.visibility_ms = 0;
    results_.visibility_ms += ms_since(t0);
    results_.visibility_kind = "incremental";
  }
  counters_.add("incremental_updates");
}

void VisibilityMapNode::handle(const msg::RobotState& r, Batch& b) {
  std::string why;
  if (!bus::check_state(r, why)) {
    counters_.add("rejected.bad_robot_state");
    core::log_warn("robot/state seq ", r.header().seq(), " rejected: ", why);
    return;
  }
  robot_ = r;
  // The visual plane is the robot's head height (the floor under it plus the robot's
  // visual_plane_height): where it changes by half a voxel (a slope, a scan's uneven floor), the
  // visibility map is computed again on the new plane.
  if (std::abs(r.head_height() - vparams_.z_head) > 0.5 * map().resolution()) {
    vparams_.z_head = r.head_height();
    b.plane_changed = true;
    b.full = true;
  }
  const auto& p = r.body();
  if (!evaluated_at_ ||
      std::hypot(p.x() - evaluated_at_->first, p.y() - evaluated_at_->second) > config_.robot_move_threshold)
    b.robot_moved = true;
}

// The configuration grid: the known x-y box plus the margin, its edges rounded out to whole
// metres so that it changes (a full recompute) only when the map grows by a metre or so.
// The cells over the known bounds with grid_margin, their edges on multiples of `chunk` metres.
visibility::ConfigGrid VisibilityMapNode::known_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                                     double chunk) const {
  const double m = config_.grid_margin;
  auto down = [&](double v) { return std::floor(v / chunk) * chunk; };
  auto up = [&](double v) { return std::ceil(v / chunk) * chunk; };
  return visibility::ConfigGrid::covering(map().resolution(), down(lo.x() - m), down(lo.y() - m),
                                          up(hi.x() + m), up(hi.y() + m));
}

// The configuration grid: its edges on multiples of grid_chunk, so that a growing map (every view
// of a look-around) recomputes the whole visibility map only when it crosses one, and the grid
// depends on the known bounds alone (a restarted service finds the same).
visibility::ConfigGrid VisibilityMapNode::config_grid(const Eigen::Vector3d& lo,
                                                      const Eigen::Vector3d& hi) const {
  return known_grid(lo, hi, config_.grid_chunk);
}

// Caller holds results_mutex_.
void VisibilityMapNode::update_visibility(Batch& b) {
  results_.version = map().version();
  results_.boundary_voxels = tracker_.size();
  if (!b.full) return;
  Eigen::Vector3d lo, hi;
  if (!map().known_bounds(lo, hi)) {
    vm_.reset();
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto grid = config_grid(lo, hi);
  if (!vm_ || vm_->grid().resolution != grid.resolution || b.plane_changed) {
    vm_.reset();  // free the old one first: both can be large
    vm_ = std::make_unique<visibility::VisibilityMap>(vparams_, grid);
    vm_->set_threads(config_.threads);
  } else if (vm_->grid() != grid) {
    vm_->set_grid(grid);  // keeps the layer stamps
  }
  vm_->compute(tracker_.voxels());
  results_.visibility_ms = ms_since(t0);
  results_.visibility_kind = "full";
  counters_.add("full_recomputes");
}

// Caller holds results_mutex_.
void VisibilityMapNode::evaluate(const Batch& b) {
  const std::uint64_t version = map().version();
  std::string vis_line;
  if (b.versions > 0) {
    std::ostringstream s;
    s << "map version " << version;
    if (b.versions > 1) s << " (" << b.versions << " versions from " << b.from_version << ")";
    s << ": " << tracker_.size() << " boundary voxels (+" << b.added << " -" << b.removed << "), "
      << (vm_ ? results_.visibility_kind : std::string("no map")) << " in " << results_.visibility_ms << " ms";
    vis_line = s.str();
  }
  if (!robot_ || !vm_) {
    if (!vis_line.empty()) core::log_info(vis_line, !robot_ ? "; no robot state yet" : "");
    return;
  }
  const double rx = robot_->body().x(), ry = robot_->body().y();
  evaluated_at_ = std::make_pair(rx, ry);
  Eigen::Vector3d lo, hi;
  if (!map().known_bounds(lo, hi)) return;
  auto t0 = std::chrono::steady_clock::now();
  // The 2D projection over the known bounds and grid_margin (the configuration grid's cells beyond
  // are unknown space, unreachable), once per map version and grid: a robot move alone reuses it.
  const visibility::ConfigGrid cg = known_grid(lo, hi, 1.0);
  if (projection_version_ != version || projection_grid_ != cg || projection_plane_ != vparams_.z_head) {
    const double h = cg.resolution / 2;
    // Above the floor the ground model finds from the robot's feet (its head height less the
    // camera's height above them).
    world::GroundProjection where;
    where.x = rx;
    where.y = ry;
    where.floor_z = robot_->head_height() - config_.z_head;
    where.ground.step_max = config_.step_max;
    where.ground.body_area = config_.body_area;
    projection_ = world::project_on_ground(map(), cg.x_of(0) - h, cg.y_of(0) - h, cg.x_of(cg.nx - 1) + h,
                                           cg.y_of(cg.ny - 1) + h, config_.z_floor, config_.body_top, where, true,
                                           world::PartlySeen{config_.walkable_known_fraction, 0.6, config_.walkable_low_fraction});
    projection_version_ = version;
    projection_grid_ = cg;
    projection_plane_ = vparams_.z_head;
  }
  const world::Grid2D& obstacles = projection_;
  const double projection_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  visibility::ReachableArea reach =
      visibility::reachable_area(obstacles, vm_->grid(), rx, ry, config_.reachable_params());
  const double reachable_ms = ms_since(t0);
  if (!reach.ok()) {
    using Error = visibility::ReachableArea::Error;
    const std::string counter = reach.kind == Error::kOutsideMap ? "rejected.robot_outside_map" : "rejected.reachable_error";
    counters_.add(counter);
    results_.reachable_error = reach.error;
    core::log_warn(vis_line.empty() ? "" : vis_line + "; ", "no candidates at map version ", version, ": ",
                   reach.error);
    status_.publish("running", reach.error);
    return;
  }
  t0 = std::chrono::steady_clock::now();
  std::vector<visibility::Candidate> candidates = visibility::local_maxima(*vm_, reach.mask, config_.maxima_params());
  const double maxima_ms = ms_since(t0);

  const visibility::ConfigGrid& grid = vm_->grid();
  msg::CandidateSet cs;
  cs.header().stamp(bus::now_stamp());
  cs.header().seq(++seq_);
  cs.header().frame_id("world");
  cs.header().map_version(version);
  cs.robot(robot_->body());
  cs.configurations(vm_->configurations());
  cs.reachable_cells(reach.cells);
  std::vector<msg::Candidate> out(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const auto& c = candidates[i];
    msg::SensorConfiguration sc;
    sc.x(grid.x_of(c.ix));
    sc.y(grid.y_of(c.iy));
    sc.pan(core::wrap_angle(vparams_.pan_center(c.k)));
    sc.tilt(vparams_.tilt_center(c.j));
    out[i].config(sc);
    out[i].visibility(c.visibility);
  }
  cs.candidates(std::move(out));
  candidates_out_->write(cs);
  counters_.add("published");
  if (heat_out_->matched() > 0) publish_heat(reach.mask, version);

  results_.reachable_error.clear();
  results_.candidates_version = version;
  results_.obstacles = obstacles;
  results_.reachable = std::move(reach);
  results_.candidates = std::move(candidates);
  results_.have_candidates = true;
  results_.robot_x = rx;
  results_.robot_y = ry;
  results_.projection_ms = projection_ms;
  results_.reachable_ms = reachable_ms;
  results_.maxima_ms = maxima_ms;
  if (vis_line.empty()) {
    std::ostringstream s;
    s << "robot moved to (" << rx << ", " << ry << ") at map version " << version;
    vis_line = s.str();
  }
  core::log_info(vis_line, "; ", results_.candidates.size(), " candidates over ", results_.reachable.cells,
                 " reachable cells, local maxima in ", maxima_ms, " ms (projection ", projection_ms,
                 " ms, reachable ", reachable_ms, " ms)");
}

// Runs on a DDS receive thread; waits for the worker to finish a pass (results_mutex_).
void VisibilityMapNode::publish_heat(const std::vector<std::uint8_t>& reachable, std::uint64_t version) {
  const visibility::ConfigGrid& g = vm_->grid();
  const auto& v = vm_->values();
  const int n = vm_->orientations();
  std::vector<float> heat(static_cast<std::size_t>(g.nx) * g.ny, 0.0f);
  float top = 0.0f;
  for (std::size_t c = 0; c < heat.size(); ++c) {
    if (c >= reachable.size() || !reachable[c]) continue;
    const std::uint32_t* row = v.data() + c * n;
    heat[c] = static_cast<float>(*std::max_element(row, row + n));
    top = std::max(top, heat[c]);
  }
  msg::VisibilityHeat h;
  h.header().stamp(bus::now_stamp());
  h.header().seq(seq_);
  h.header().frame_id("world");
  h.header().map_version(version);
  h.resolution(g.resolution);
  h.origin_x(g.x_of(0) - 0.5 * g.resolution);
  h.origin_y(g.y_of(0) - 0.5 * g.resolution);
  h.nx(static_cast<std::uint32_t>(g.nx));
  h.ny(static_cast<std::uint32_t>(g.ny));
  h.max(top);
  h.value(std::move(heat));
  heat_out_->write(h);
}

bus::Reply VisibilityMapNode::on_request(const std::string& op, const std::string& body) {
  const nlohmann::json req = body.empty() ? nlohmann::json::object() : nlohmann::json::parse(body);
  if (op == "stats") {
    std::lock_guard<std::mutex> lock(results_mutex_);
    nlohmann::json j = {{"version", results_.version},
                        {"candidates_version", results_.candidates_version},
                        {"boundary_voxels", results_.boundary_voxels},
                        {"candidates", results_.candidates.size()},
                        {"configurations", vm_ ? vm_->configurations() : 0},
                        {"reachable_cells", results_.reachable.cells},
                        {"reachable_error", results_.reachable_error},
                        {"timings_ms",
                         {{"visibility", results_.visibility_ms},
                          {"visibility_kind", results_.visibility_kind},
                          {"projection", results_.projection_ms},
                          {"reachable", results_.reachable_ms},
                          {"local_maxima", results_.maxima_ms}}},
                        {"counters", counters_.snapshot()}};
    if (vm_)
      j["grid"] = {{"nx", vm_->grid().nx},
                   {"ny", vm_->grid().ny},
                   {"resolution", vm_->grid().resolution},
                   {"x0", vm_->grid().x_of(0)},
                   {"y0", vm_->grid().y_of(0)},
                   {"pan_bins", vm_->pan_bins()},
                   {"tilt_bins", vm_->tilt_bins()}};
    return {0, "ok", j.dump()};
  }
  if (op == "pictures") {
    if (!req.is_object() || !req.contains("dir") || !req.at("dir").is_string() ||
        req.at("dir").get<std::string>().empty())
      return {1, "pictures needs a body {\"dir\": \"<directory>\"}", ""};
    // Any participant on the domain can ask: the files stay inside the export directory.
    std::string dir, why;
    if (!core::inside_directory(config_.export_dir, req.at("dir").get<std::string>(), dir, why)) {
      counters_.add("rejected.bad_pictures_path");
      core::log_warn("pictures into '", req.at("dir").get<std::string>(), "' refused: ", why);
      return {4, "pictures into '" + req.at("dir").get<std::string>() + "' refused: " + why + " (--export-dir)", ""};
    }
    std::lock_guard<std::mutex> lock(results_mutex_);
    if (!vm_ || !results_.have_candidates || results_.reachable.mask.size() != vm_->grid().cells())
      return {2, "no candidates computed yet (needs a map and the robot state)", ""};
    visibility::PictureInputs in;
    in.map = vm_.get();
    in.obstacles = &results_.obstacles;
    in.reachable = &results_.reachable.mask;
    in.candidates = &results_.candidates;
    in.robot_x = results_.robot_x;
    in.robot_y = results_.robot_y;
    try {
      const auto files = visibility::write_pictures(dir, in);
      core::log_info("pictures of map version ", results_.candidates_version, " written to ", dir);
      return {0, "written",
              nlohmann::json{{"files", files}, {"version", results_.candidates_version},
                             {"candidates", results_.candidates.size()}}.dump()};
    } catch (const std::exception& e) {
      counters_.add("rejected.pictures");
      core::log_warn("pictures into ", dir, " failed: ", e.what());
      return {3, e.what(), ""};
    }
  }
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::visibility_map
