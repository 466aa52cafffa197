// map_server node: DDS wiring around common/world_model (see map_server_node.hpp).
#include "map_server_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_json.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/convert_target.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/projection.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

namespace vsearch::map_server {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

void MapServerConfig::validate() const {
  const std::string c = "map_server";
  core::require(std::isfinite(map.resolution) && map.resolution > 0.001 && map.resolution < 10, c,
                "map.resolution", map.resolution, "must be in (0.001, 10) metres");
  core::require(std::isfinite(max_range) && max_range > 0, c, "max_range", max_range, "must be > 0");
  core::require(std::isfinite(min_range) && min_range >= 0 && min_range < max_range, c, "min_range", min_range,
                "must be in [0, max_range)");
  core::require(max_points > 0, c, "max_points", static_cast<double>(max_points), "must be > 0");
  core::require(z_head > z_floor, c, "z_head", z_head, "must be above z_floor");
  core::require(std::isfinite(walkable_known_fraction) && walkable_known_fraction > 0 && walkable_known_fraction <= 1, c,
                "walkable_known_fraction", walkable_known_fraction, "must be in (0, 1]");
  core::require(std::isfinite(walk_seen_fraction) && walk_seen_fraction > 0 && walk_seen_fraction <= 2, c,
                "walk_seen_fraction", walk_seen_fraction, "must be in (0, 2] (above 1: off)");
  core::require(std::isfinite(free_to) && free_to >= 0 && free_to <= 3, c, "free_to", free_to, "must be in [0, 3] m");
  core::require(bounds_min.size() == bounds_max.size() && (bounds_min.empty() || bounds_min.size() == 3), c,
                "bounds_min", static_cast<double>(bounds_min.size()), "bounds_min and bounds_max: both [x, y, z] or both empty");
  for (std::size_t a = 0; a < bounds_min.size(); ++a)
    core::require(std::isfinite(bounds_min[a]) && std::isfinite(bounds_max[a]) && bounds_max[a] > bounds_min[a], c,
                  "bounds_max", bounds_max[a], "must be finite and above bounds_min");
  core::require(coverage_mask.empty() || !bounds_min.empty(), c, "coverage_mask", 0, "needs bounds_min / bounds_max");
  core::require(snapshot_every >= 1 && snapshot_every <= bus::kDeltaHistory, c, "snapshot_every", snapshot_every,
                "must be in 1.." + std::to_string(bus::kDeltaHistory) + " (the deltas kept for late joiners)");
  core::require(!target_search || !bounds_min.empty(), c, "target_search", 1, "needs bounds_min / bounds_max");
  core::require(std::isfinite(target.resolution) && target.resolution >= 0.02 && target.resolution <= 1, c,
                "target_resolution", target.resolution, "must be in [0.02, 1] metres");
  core::require(std::isfinite(target.detector.rmin) && target.detector.rmin > 0, c, "detector_rmin",
                target.detector.rmin, "must be > 0");
  core::require(std::isfinite(target.detector.rmax) && target.detector.rmax > target.detector.rmin, c, "detector_rmax",
                target.detector.rmax, "must be finite and > detector_rmin");
  core::require(std::isfinite(target.support_depth) && target.support_depth >= 0 && target.support_depth <= 3, c,
                "support_depth", target.support_depth, "must be in [0, 3] metres");
  core::require(std::isfinite(target.object_size) && target.object_size >= 0 && target.object_size <= 10, c,
                "object_size", target.object_size, "must be in [0, 10] metres");
  core::require(
      std::isfinite(target.thing_evidence) && target.thing_evidence >= 1 && target.thing_evidence <= 1e6, c,
      "thing_evidence", target.thing_evidence, "must be in [1, 1e6]");
  core::require(target.detector.p_max >= 0 && target.detector.p_max < 1, c, "detector_p_max", target.detector.p_max,
                "must be in [0, 1)");
  const double e0 = target.detector.elevation_full, e1 = target.detector.elevation_zero;
  core::require(e0 >= 0 && e0 <= M_PI / 2 + 1e-12, c, "detector_elevation_full", e0, "must be in [0, pi/2] radians");
  core::require(e1 >= e0 && e1 <= M_PI / 2 + 1e-12, c, "detector_elevation_zero", e1,
                "must be in [detector_elevation_full, pi/2] radians");
}

MapServerConfig MapServerConfig::from_json(const nlohmann::json& j) {
  MapServerConfig cfg;
  core::ConfigReader r(j, "map_server");
  r.get("resolution", cfg.map.resolution);
  r.get("prob_hit", cfg.map.prob_hit);
  r.get("prob_miss", cfg.map.prob_miss);
  r.get("max_range", cfg.max_range);
  r.get("min_range", cfg.min_range);
  r.get("max_points", cfg.max_points);
  r.get("outlier_radius", cfg.filter.outlier_radius);
  r.get("outlier_min_neighbors", cfg.filter.outlier_min_neighbors);
  r.get("z_floor", cfg.z_floor);
  r.get("walkable_known_fraction", cfg.walkable_known_fraction);
  r.get("walk_seen_fraction", cfg.walk_seen_fraction);
  r.get("free_to", cfg.free_to);
  r.get("snapshot_every", cfg.snapshot_every);
  r.get("state_dir", cfg.state_dir);
  r.get("export_dir", cfg.export_dir);
  r.get("bounds_min", cfg.bounds_min);
  r.get("bounds_max", cfg.bounds_max);
  r.get("coverage_mask", cfg.coverage_mask);
  r.get("target_search", cfg.target_search);
  r.get("target_resolution", cfg.target.resolution);
  r.get("target_z_max", cfg.target.z_max);
  r.get("detector_rmin", cfg.target.detector.rmin);
  r.get("detector_rmax", cfg.target.detector.rmax);
  r.get("detector_p_max", cfg.target.detector.p_max);
  r.get("detector_rho_range", cfg.target.detector.rho_range);
  r.get("detector_elevation_full", cfg.target.detector.elevation_full);
  r.get("detector_elevation_zero", cfg.target.detector.elevation_zero);
  r.get("kernel_sigma", cfg.target.kernel_sigma);
  r.get("confidence_radius", cfg.target.confidence_radius);
  r.get("support_depth", cfg.target.support_depth);
  r.get("object_size", cfg.target.object_size);
  r.get("thing_evidence", cfg.target.thing_evidence);
  r.finish();
  cfg.filter.leaf_size = cfg.map.resolution;
  cfg.validate();
  return cfg;
}

nlohmann::json MapServerConfig::to_json() const {
  return {{"resolution", map.resolution},
          {"prob_hit", map.prob_hit},
          {"prob_miss", map.prob_miss},
          {"max_range", max_range},
          {"min_range", min_range},
          {"max_points", max_points},
          {"outlier_radius", filter.outlier_radius},
          {"outlier_min_neighbors", filter.outlier_min_neighbors},
          {"z_floor", z_floor},
          {"walkable_known_fraction", walkable_known_fraction},
          {"walk_seen_fraction", walk_seen_fraction},
          {"free_to", free_to},
          {"snapshot_every", snapshot_every},
          {"state_dir", state_dir},
          {"export_dir", export_dir},
          {"bounds_min", bounds_min},
          {"bounds_max", bounds_max},
          {"coverage_mask", coverage_mask},
          {"target_search", target_search},
          {"target_resolution", target.resolution},
          {"target_z_max", target.z_max},
          {"detector_rmin", target.detector.rmin},
          {"detector_rmax", target.detector.rmax},
          {"detector_p_max", target.detector.p_max},
          {"detector_rho_range", target.detector.rho_range},
          {"detector_elevation_full", target.detector.elevation_full},
          {"detector_elevation_zero", target.detector.elevation_zero},
          {"kernel_sigma", target.kernel_sigma},
          {"confidence_radius", target.confidence_radius},
          {"support_depth", target.support_depth},
          {"object_size", target.object_size},
          {"thing_evidence", target.thing_evidence}};
}

void MapServerConfig::apply_robot(const core::RobotDescription& robot) {
  z_head = robot.body_height;
  visual_plane_height = robot.visual_plane_height;
  step_max = robot.step_max;
  body_area = robot.footprint_area();
  target.detector.hfov = robot.hfov;
  target.detector.vfov = robot.vfov;
  target.detector.z_head = robot.visual_plane_height;
}

void MapServerNode::reset_coverage() {
  if (config_.bounds_min.empty()) return;
  const world::Box box{{config_.bounds_min[0], config_.bounds_min[1], config_.bounds_min[2]},
                       {config_.bounds_max[0], config_.bounds_max[1], config_.bounds_max[2]}};
  coverage_ = world::Coverage(box, config_.map.resolution);
  if (!config_.coverage_mask.empty()) {
    const world::OccupancyMap mask = world::OccupancyMap::load_bt(config_.coverage_mask);
    coverage_.set_mask(mask.octree());
  }
  coverage_.rebuild(map_);
}

MapServerNode::MapServerNode(const MapServerConfig& config)
    : config_(config),
      map_(config.map),
      participant_(bus::BusOptions::from(config.domain, "map_server")),
      status_(participant_, "map_server", counters_) {
  config_.validate();
  restore();
  reset_coverage();
  if (coverage_.enabled())
    core::log_info("environment: ", coverage_.voxels(), " voxels, ", coverage_.unknown_percent(), " % unknown",
                   coverage_.has_mask() ? ", observable mask " + config_.coverage_mask : std::string());
  info_out_ = participant_.writer<msg::MapInfoPubSubType>(bus::kMapInfo);
  delta_out_ = participant_.writer<msg::MapDeltaPubSubType>(bus::kMapDelta);
  snapshot_out_ = participant_.writer<msg::MapSnapshotPubSubType>(bus::kMapSnapshot);
  grid_out_ = participant_.writer<msg::Grid2DPubSubType>(bus::kMapGrid2D);
  cloud_in_ = participant_.reader<msg::DepthCloudPubSubType>(bus::kSensorCloud, [this](const msg::DepthCloud& c) {
    if (!queue_.push(c)) {
      counters_.add("rejected.queue_full");
      core::log_warn("sensor/cloud view ", c.view_id(), " dropped: ", queue_.size(), " clouds already wait");
    }
  });
  status_.track(*cloud_in_, bus::kSensorCloud.name);
  if (config_.target_search) {
    target_.emplace(Eigen::Vector3d(config_.bounds_min[0], config_.bounds_min[1], config_.bounds_min[2]),
                    Eigen::Vector3d(config_.bounds_max[0], config_.bounds_max[1], config_.bounds_max[2]), config_.target);
    core::log_info("target probability: ", target_->grid().nx, " x ", target_->grid().ny, " x ", target_->grid().nz,
                   " voxels of ", config_.target.resolution, " m, detector range [", config_.target.detector.rmin, ", ",
                   config_.target.detector.rmax, "] m");
    restore_target();
    probability_out_ = participant_.writer<msg::TargetProbabilityPubSubType>(bus::kTargetProbability);
    belief_out_ = participant_.writer<msg::TargetBeliefPubSubType>(bus::kTargetBelief);
    detections_in_ = participant_.reader<msg::DetectionsPubSubType>(bus::kDetections, [this](const msg::Detections& d) {
      std::lock_guard<std::mutex> lock(detections_mutex_);
      if (detections_.size() >= 64) {
        counters_.add("rejected.detections_queue_full");
        return;
      }
      detections_.push_back(d);
    });
    status_.track(*detections_in_, bus::kDetections.name);
  }
  replier_ = std::make_unique<bus::Replier>(participant_, "map_server",
                                            [this](const std::string& op, const std::string& body) {
                                              return on_request(op, body);
                                            });
}

void MapServerNode::run() {
  publish_snapshot();
  publish_grid();
  if (target_) publish_target();
  status_.publish("running");
  core::log_info("ready on domain ", participant_.options().domain_id, " at map version ", map_.version());
  while (!core::stop_requested()) {
    if (auto c = queue_.pop(20ms)) {
      // What check() lets through and the map still refuses (it throws naming it) is one
      // cloud lost, not the service.
      try {
        integrate(*c);
      } catch (const std::exception& e) {
        counters_.add("rejected.cloud_error");
        core::log_warn("sensor/cloud view ", c->view_id(), " not integrated: ", e.what());
        status_.publish("running", std::string("sensor/cloud: ") + e.what());
      }
    }
    if (target_) {
      // A view's detections wait for its cloud: occlusion comes from the map that integrated it.
      std::vector<msg::Detections> ready;
      {
        std::lock_guard<std::mutex> lock(detections_mutex_);
        for (auto it = detections_.begin(); it != detections_.end();) {
          if (it->view_id() <= last_view_) {
            ready.push_back(std::move(*it));
            it = detections_.erase(it);
          } else {
            ++it;
          }
        }
      }
      for (const auto& d : ready) update_target(d);
    }
    status_.tick("running");
  }
  status_.publish("stopping");
}

bool MapServerNode::check(const msg::DepthCloud& c, std::string& why, std::string& counter) const {
  if (!bus::valid_pose(c.sensor_pose())) {
    counter = "rejected.bad_sensor_pose";
    why = "sensor_pose is not finite or its quaternion is not unit";
    return false;
  }
  if (c.xyz().size() % 3 != 0 || c.free_xyz().size() % 3 != 0) {
    counter = "rejected.truncated_cloud";
    why = "xyz has " + std::to_string(c.xyz().size()) + " floats, not a multiple of 3";
    return false;
  }
  const std::size_t n = c.xyz().size() / 3 + c.free_xyz().size() / 3;
  // No hit but free ends (the sky, open ground beyond the range: outdoors) is a view too.
  if (c.xyz().empty() && c.free_xyz().empty()) {
    counter = "rejected.empty_cloud";
    why = "the cloud has no points and no free ends";
    return false;
  }
  if (n > config_.max_points) {
    counter = "rejected.oversized_cloud";
    why = std::to_string(n) + " points, over the limit of " + std::to_string(config_.max_points);
    return false;
  }
  if (!std::isfinite(c.max_range()) || c.max_range() <= 0) {
    counter = "rejected.bad_max_range";
    why = "max_range = " + std::to_string(c.max_range());
    return false;
  }
  // The octree's keys are 16 bits around 0: coordinates must lie within +-32767 voxels.
  const double reach = config_.map.resolution * 32767;
  for (const auto* v : {&c.xyz(), &c.free_xyz()}) {
    for (std::size_t i = 0; i < v->size(); ++i) {
      const std::string which = std::string(v == &c.xyz() ? "xyz" : "free_xyz") + " point " + std::to_string(i / 3);
      if (!std::isfinite((*v)[i])) {
        counter = "rejected.nonfinite_point";
        why = which + " is not finite (" + std::to_string((*v)[i]) + ")";
        return false;
      }
      if (std::abs((*v)[i]) >= reach) {
        counter = "rejected.point_outside_map";
        why = which + " has a coordinate of " + std::to_string((*v)[i]) + " m, outside the octree's +-" +
              std::to_string(reach) + " m";
        return false;
      }
    }
  }
  // The sensor is on the robot: inside the environment's box (1 m of slack) when it is known,
  // else inside the octree.
  const auto& o = c.sensor_pose();
  const double xyz[3] = {o.x(), o.y(), o.z()};
  for (int a = 0; a < 3; ++a) {
    const double lo = config_.bounds_min.empty() ? -reach : config_.bounds_min[a] - 1.0;
    const double hi = config_.bounds_max.empty() ? reach : config_.bounds_max[a] + 1.0;
    if (!(xyz[a] > lo && xyz[a] < hi)) {
      counter = "rejected.sensor_outside_map";
      why = "the sensor origin (" + std::to_string(o.x()) + ", " + std::to_string(o.y()) + ", " + std::to_string(o.z()) +
            ") is outside " + (config_.bounds_min.empty() ? "the octree" : "the environment's box (+1 m)");
      return false;
    }
  }
  return true;
}

void MapServerNode::integrate(const msg::DepthCloud& c) {
  std::string why, counter;
  if (!check(c, why, counter)) {
    counters_.add(counter);
    core::log_warn("sensor/cloud view ", c.view_id(), " rejected: ", why);
    status_.publish("running", "sensor/cloud view " + std::to_string(c.view_id()) + ": " + why);
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Vector3d origin = bus::from_msg(c.sensor_pose()).translation();
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    feet_ = origin - Eigen::Vector3d(0.0, 0.0, config_.visual_plane_height);
  }
  const Eigen::Vector3f o = origin.cast<float>();
  const float min2 = static_cast<float>(config_.min_range * config_.min_range);
  std::vector<Eigen::Vector3f> pts, free_ends(c.free_xyz().size() / 3);
  pts.reserve(c.xyz().size() / 3);
  std::size_t near = 0;
  for (std::size_t i = 0; i < c.xyz().size() / 3; ++i) {
    const Eigen::Vector3f p(c.xyz()[3 * i], c.xyz()[3 * i + 1], c.xyz()[3 * i + 2]);
    if ((p - o).squaredNorm() < min2) {
      ++near;
      continue;
    }
    pts.push_back(p);
  }
  for (std::size_t i = 0; i < free_ends.size(); ++i)
    free_ends[i] = {c.free_xyz()[3 * i], c.free_xyz()[3 * i + 1], c.free_xyz()[3 * i + 2]};
  world::CloudFilterStats fs;
  const auto filtered = world::filter_cloud(pts, config_.filter, &fs);
  world::MapDelta delta;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    delta = map_.insert_cloud(origin, filtered, std::min<double>(config_.max_range, c.max_range()), free_ends);
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  counters_.add("processed");
  publish_version(delta, false, c.view_id());
  last_view_ = std::max(last_view_, c.view_id());
  core::log_info("view ", c.view_id(), " -> map version ", delta.version, ": ", fs.input, " points (", near,
                 " nearer than ", config_.min_range, " m dropped), ",
                 fs.after_voxel_grid, " after voxel grid, ", fs.after_outlier_removal, " after outlier removal, ",
                 delta.voxels.size(), " voxels changed (", delta.state_changes, " states) in ", ms, " ms");
}

void MapServerNode::publish_version(const world::MapDelta& delta, bool force_snapshot, std::uint64_t view_id) {
  msg::MapDelta d = bus::to_msg(delta);
  d.header().stamp(bus::now_stamp());
  d.header().seq(++seq_);
  delta_out_->write(d);
  if (force_snapshot || delta.version % static_cast<std::uint64_t>(config_.snapshot_every) == 0) publish_snapshot();
  publish_grid();
  msg::MapInfo info;
  info.header().stamp(bus::now_stamp());
  info.header().seq(++seq_);
  info.header().map_version(delta.version);
  info.view_id(view_id);
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    // Revealed: in the environment's box when it is known, else anywhere.
    const std::uint64_t in_box = coverage_.apply(delta);
    info.revealed(coverage_.enabled() ? in_box : delta.newly_known);
    info.known_in_bounds(coverage_.known());
    info.bounds_voxels(coverage_.voxels());
    info.unknown_percent(coverage_.unknown_percent());
    info.observable_unknown_percent(coverage_.observable_unknown_percent());
    info.occupied(map_.count(world::VoxelState::kOccupied));
    info.free(map_.count(world::VoxelState::kFree));
    // What the "view" request tells a planner that lost this (a restart): the last views' infos.
    infos_[view_id] = info;
    while (infos_.size() > 32) infos_.erase(infos_.begin());
  }
  persist();  // with the info: a map server restarted on it still knows what this view revealed
  info_out_->write(info);
  status_.publish("running");
}

// One view's detections into p(v, t); a detection that is not finite or a likelihood out of
// [0, 1] refuses the whole sample (counted, named), the probability unchanged.
void MapServerNode::update_target(const msg::Detections& d) {
  const auto t0 = std::chrono::steady_clock::now();
  probability::ViewDetections v;
  v.view_id = d.view_id();
  std::string why;
  if (!bus::valid_pose(d.seen().sensor_pose())) {
    why = "its frustum's sensor_pose is not finite or its quaternion is not unit";
  } else {
    const Eigen::Isometry3d cam = bus::from_msg(d.seen().sensor_pose());
    const Eigen::Vector3d axis = cam.linear().col(2);  // the optical axis
    v.camera = {cam.translation().x(), cam.translation().y(), std::atan2(axis.y(), axis.x()),
                std::asin(std::clamp(axis.z(), -1.0, 1.0))};
    v.camera_z = cam.translation().z();
    for (const auto& p : d.poses()) {
      const auto& q = p.pose();
      v.poses.push_back({Eigen::Vector3d(q.x(), q.y(), q.z()), p.likelihood(), p.inliers()});
    }
  }
  probability::BeliefSummary s;
  if (why.empty()) {
    try {
      std::lock_guard<std::mutex> lock(map_mutex_);
      s = target_->update(v, map_);
    } catch (const std::invalid_argument& e) {
      why = e.what();
    }
  }
  if (!why.empty()) {
    counters_.add("rejected.bad_detections");
    core::log_warn("recognizer/detections of view ", d.view_id(), " rejected: ", why);
    status_.publish("running", "recognizer/detections view " + std::to_string(d.view_id()) + ": " + why);
    return;
  }
  counters_.add(s.detected ? "target.detections" : "target.misses");
  persist_target();
  publish_target();
  core::log_info("target probability version ", s.version, " after view ", d.view_id(), ": ",
                 s.detected ? "detected (likelihood " + std::to_string(s.likelihood) + ", " + std::to_string(s.inliers) + " inliers)"
                            : "miss (P = " + std::to_string(s.detection_prior) + ")",
                 ", confidence ", s.confidence, " at (", s.best.x(), ", ", s.best.y(), ", ", s.best.z(), "), ",
                 target_->unsupported(), " voxels without support so far, in ",
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(), " ms");
}

void MapServerNode::publish_target() {
  const auto& g = target_->grid();
  const probability::BeliefSummary& s = target_->summary();
  msg::TargetProbability m = bus::to_msg(g);
  m.header().stamp(bus::now_stamp());
  m.header().seq(++seq_);
  m.header().frame_id("world");
  m.header().map_version(map_.version());
  m.version(s.version);
  m.view_id(s.view_id);
  probability_out_->write(m);
  msg::TargetBelief b = belief_msg();
  b.header() = m.header();
  belief_out_->write(b);
}

msg::TargetBelief MapServerNode::belief_msg() const {
  const probability::BeliefSummary& s = target_->summary();
  msg::TargetBelief b;
  b.version(s.version);
  b.view_id(s.view_id);
  b.detected(s.detected);
  b.detections(s.detections);
  b.has_position(s.has_position);
  b.best_x(s.best.x());
  b.best_y(s.best.y());
  b.best_z(s.best.z());
  b.confidence(s.confidence);
  b.confidence_radius(target_->params().confidence_radius);
  b.max_voxel_p(s.max_voxel_p);
  b.detection_prior(s.detection_prior);
  b.likelihood(s.likelihood);
  b.inliers(s.inliers);
  std::vector<msg::MassPlace> places;
  for (const auto& pl : s.places) {
    if (places.size() >= 16) break;  // the IDL's bound
    msg::MassPlace q;
    q.x(pl.position.x());
    q.y(pl.position.y());
    q.z(pl.position.z());
    q.mass(pl.mass);
    q.concentration(pl.concentration);
    places.push_back(q);
  }
  b.places(std::move(places));
  return b;
}

void MapServerNode::publish_snapshot() {
  msg::MapSnapshot s;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    s = bus::to_snapshot(map_);
  }
  s.header().stamp(bus::now_stamp());
  s.header().seq(++seq_);
  snapshot_out_->write(s);
}

void MapServerNode::publish_grid() {
  world::Grid2D g;
  std::uint64_t version;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    version = map_.version();
    Eigen::Vector3d lo, hi;
    if (!map_.known_bounds(lo, hi)) return;
    if (feet_) {  // above the floor found from where the robot stands
      world::GroundProjection where;
      where.x = feet_->x();
      where.y = feet_->y();
      where.floor_z = feet_->z();
      where.ground.step_max = config_.step_max;
      where.ground.body_area = config_.body_area;
      g = world::project_on_ground(map_, lo.x(), lo.y(), hi.x(), hi.y(), config_.z_floor, config_.z_head, where, true,
                                   world::PartlySeen{config_.walkable_known_fraction, 0.6, 0.9, config_.walk_seen_fraction, config_.free_to});
    } else {
      // (From a voxel under the band: the partly-seen rule looks at it.)
      world::Box box{{lo.x(), lo.y(), config_.z_floor - config_.map.resolution}, {hi.x(), hi.y(), config_.z_head}};
      g = world::project_obstacles(world::DenseView::of(map_, box), config_.z_floor, config_.z_head, true,
                                   world::PartlySeen{config_.walkable_known_fraction, 0.6, 0.9, config_.walk_seen_fraction, config_.free_to});
    }
  }
  msg::Grid2D m = bus::to_msg(g, msg::GRID_OBSTACLES);
  m.header().stamp(bus::now_stamp());
  m.header().seq(++seq_);
  m.header().frame_id("world");
  m.header().map_version(version);
  grid_out_->write(m);
}

// The state directory holds map-<version>.ot (log-odds exact) and state.json naming it; state.json is replaced
// atomically after the map file is complete, so a kill at any moment leaves a consistent pair.
void MapServerNode::persist() {
  if (config_.state_dir.empty()) return;
  std::lock_guard<std::mutex> lock(map_mutex_);
  const fs::path dir(config_.state_dir);
  const std::string name = "map-" + std::to_string(map_.version()) + ".ot";
  map_.save_ot((dir / name).string());
  std::string previous;
  if (fs::exists(dir / "state.json")) {
    try {
      previous = core::read_json_file((dir / "state.json").string()).value("map", "");
    } catch (const std::exception&) {
    }
  }
  {
    std::ofstream out(dir / "state.json.tmp");
    nlohmann::json j{{"version", map_.version()}, {"map", name}};
    if (!infos_.empty()) j["info"] = bus::to_json(infos_.rbegin()->second);
    out << j.dump() << "\n";
  }
  fs::rename(dir / "state.json.tmp", dir / "state.json");
  if (!previous.empty() && previous != name) fs::remove(dir / previous);
}

void MapServerNode::restore() {
  if (config_.state_dir.empty()) return;
  const fs::path dir(config_.state_dir);
  fs::create_directories(dir);
  if (!fs::exists(dir / "state.json")) return;
  try {
    const auto j = core::read_json_file((dir / "state.json").string());
    const std::uint64_t version = j.at("version").get<std::uint64_t>();
    world::OccupancyMap m = world::OccupancyMap::load((dir / j.at("map").get<std::string>()).string(), config_.map);
    if (std::abs(m.resolution() - config_.map.resolution) > 1e-9)
      throw std::runtime_error("stored map resolution " + std::to_string(m.resolution()) + " != configured " +
                               std::to_string(config_.map.resolution));
    m.set_version(version);
    map_ = std::move(m);
    if (j.contains("info")) {
      const msg::MapInfo info = bus::map_info_from_json(j.at("info"));
      infos_[info.view_id()] = info;
      last_view_ = info.view_id();
    }
    counters_.add("restored");
    core::log_info("restored map version ", version, " from ", (dir / "state.json").string());
  } catch (const std::exception& e) {
    counters_.add("rejected.corrupt_state");
    core::log_error("cannot restore from ", config_.state_dir, ": ", e.what(), "; starting from an empty map");
  }
}

// The target probability beside the map: target.bel, replaced atomically after each view's update.
void MapServerNode::persist_target() {
  if (config_.state_dir.empty() || !target_) return;
  const fs::path dir(config_.state_dir);
  try {
    target_->save((dir / "target.bel.tmp").string());
    fs::rename(dir / "target.bel.tmp", dir / "target.bel");
  } catch (const std::exception& e) {
    core::log_error("cannot persist the target probability: ", e.what());
  }
}

void MapServerNode::restore_target() {
  if (config_.state_dir.empty() || !target_) return;
  const fs::path file = fs::path(config_.state_dir) / "target.bel";
  if (!fs::exists(file)) return;
  try {
    target_->load(file.string());
    counters_.add("restored.target");
    core::log_info("restored the target probability version ", target_->summary().version, " (",
                   target_->summary().detections, " detections) from ", file.string());
  } catch (const std::exception& e) {
    counters_.add("rejected.corrupt_state");
    core::log_error("cannot restore the target probability: ", e.what(), "; starting from the prior");
  }
}

bool MapServerNode::inside_export_dir(const std::string& asked, std::string& path, std::string& why) const {
  const std::string dir = config_.export_dir.empty() ? config_.state_dir : config_.export_dir;
  if (dir.empty()) {
    why = "this map server has no export directory (--export-dir or --state-dir)";
    return false;
  }
  if (!core::inside_directory(dir, asked, path, why)) return false;
  const fs::path p(path);
  if (!fs::is_directory(p.parent_path())) {
    why = "directory " + p.parent_path().string() + " does not exist";
    return false;
  }
  path = p.string();
  return true;
}

bus::Reply MapServerNode::on_request(const std::string& op, const std::string& body) {
  const nlohmann::json req = body.empty() ? nlohmann::json::object() : nlohmann::json::parse(body);
  if (op == "stats") {
    std::lock_guard<std::mutex> lock(map_mutex_);
    nlohmann::json counters = counters_.snapshot();
    return {0, "ok",
            nlohmann::json{{"version", map_.version()},
                           {"occupied", map_.count(world::VoxelState::kOccupied)},
                           {"free", map_.count(world::VoxelState::kFree)},
                           {"unknown_percent", coverage_.unknown_percent()},
                           {"observable_unknown_percent", coverage_.observable_unknown_percent()},
                           {"counters", counters}}.dump()};
  }
  if (op == "view") {  // {"view_id": V}: whether view V was integrated, its info, the belief now
    const auto v = req.at("view_id").get<std::uint64_t>();
    std::lock_guard<std::mutex> lock(map_mutex_);
    const auto it = infos_.find(v);
    nlohmann::json j{{"view_id", v},
                     {"integrated", it != infos_.end()},
                     {"info", it != infos_.end() ? bus::to_json(it->second) : nlohmann::json(nullptr)},
                     {"last_view", last_view_},
                     {"belief", target_ ? bus::to_json(belief_msg()) : nlohmann::json(nullptr)}};
    return {0, "ok", j.dump()};
  }
  if (op == "save") {
    // Any participant on the domain can ask: the file stays inside the export directory.
    const std::string asked = req.at("path").get<std::string>();
    std::string path, why;
    if (!inside_export_dir(asked, path, why)) {
      counters_.add("rejected.bad_save_path");
      core::log_warn("save ", asked, " refused: ", why);
      return {2, "cannot save to '" + asked + "': " + why, ""};
    }
    std::lock_guard<std::mutex> lock(map_mutex_);
    map_.save(path);
    return {0, "saved", nlohmann::json{{"version", map_.version()}, {"path", path}}.dump()};
  }
  if (op == "load") {
    const std::string path = req.at("path").get<std::string>();
    world::MapDelta none;
    try {
      world::OccupancyMap m = world::OccupancyMap::load(path, config_.map);
      std::lock_guard<std::mutex> lock(map_mutex_);
      m.set_version(map_.version() + 1);
      map_ = std::move(m);
      none.version = none.base_version = map_.version();
      reset_coverage();
    } catch (const std::exception& e) {
      counters_.add("rejected.bad_map_file");
      core::log_warn("load ", path, " refused: ", e.what());
      status_.publish("running", std::string("load: ") + e.what());
      return {2, std::string("cannot load '") + path + "': " + e.what(), ""};
    }
    persist();
    publish_snapshot();
    publish_grid();
    return {0, "loaded", nlohmann::json{{"version", none.version}}.dump()};
  }
  if (op == "snapshot") {
    publish_snapshot();
    return {0, "published", ""};
  }
  return {1, "unknown operation '" + op + "'", ""};
}

}  // namespace vsearch::map_server
