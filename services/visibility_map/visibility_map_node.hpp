// visibility_map: the visibility map service (paper §II-C, §II-D). Keeps a replica of the map of
// record (map/snapshot + map/delta, by version, resynchronising from a snapshot on a gap), the
// boundary voxels (incrementally, from each delta), the visibility map over the configurations
// (x, y, pan, tilt) of the visual plane (recomputed when the grid grows, else updated with the
// boundary's change), and the latest robot state. On each new map version and each robot move it
// computes the reachable area around the robot and the local maxima of the visibility map over
// it, and publishes them as a CandidateSet on vismap/candidates. Algorithms live in
// common/visibility; DDS callbacks only queue, one worker loop does everything.
// Requests (bus::Replier "visibility_map"): pictures {dir} (clusters.png, candidates.png), stats.
#pragma once

#include "vsearch/bus/map_replica.hpp"
#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/visibility/boundary_tracker.hpp"
#include "vsearch/visibility/local_maxima.hpp"
#include "vsearch/visibility/reachable.hpp"
#include "vsearch/visibility/visibility_map.hpp"
#include "vsearch/world_model/occupancy_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <variant>

namespace vsearch::visibility_map {

struct VisibilityMapConfig {
  double rmin = 0.5;                   // metres: recognition range of the object (paper §II-B)
  double rmax = 3.0;
  double hfov_deg = 33.0;              // the camera's field of view (this and z_head, footprint_radius,
                                       // safety_margin: from the robot description, --robot)
  double vfov_deg = 33.0;
  int n_pan = 0;                       // pan bins (0: from hfov, bins of half the field of view)
  int n_tilt = 0;                      // tilt bins (0: from vfov)
  double z_head = 1.4;                 // the visual plane above the robot's feet (the plane itself: its head height)
  double z_floor = 0.10;               // the 2D projection from here (as the map server's)...
  double body_top = 1.55;              // ...up to the top of the robot (robot description), both above the floor
                                       // the ground model finds from the robot's feet (world_model/ground.hpp)
  double step_max = 0.10;              // robot description: walking.step_max
  double body_area = 0.30;  // robot description: the footprint's area (world::GroundParams::body_area)
  // The candidates' reachable area: a column this much seen free, its low band (0.6 m) this much,
  // nothing occupied, is free (world::PartlySeen). Floor merely shadowed (seen over furniture from
  // afar, its foot not) does not close the way: the planner's walk keeps the body on the map
  // server's stricter floor and looks first where that ends.
  double walkable_known_fraction = 0.5;
  double walkable_low_fraction = 0.0;
  double footprint_radius = 0.39;      // reachable area: obstacles inflated by these two (hypot(0.30, 0.25): as the planner)
  double safety_margin = 0.10;
  double blind_radius = 0.5;           // unknown floor walkable this near the robot: under its body (the
                                       // camera sees the floor from 0.3 m when it looks down)
  bool unknown_walkable = false;       // every unknown cell walkable (candidates may lie behind unseen walls)
  double bridge = 1.0;                 // metres: unseen floor this near the area's cells joins its parts
                                       // (visibility::ReachableParams::bridge; 0: never)
  int window_xy = 9;                   // local maxima window: cells (odd)...
  int window_orientation = 3;          // ...and pan / tilt bins (odd)
  std::int64_t max_candidates = 0;     // 0: all local maxima
  double grid_margin = 1.0;            // metres added around the map's known x-y bounds
  double grid_chunk = 4.0;             // metres: the grid's edges lie on multiples of it
  double robot_move_threshold = 0.05;  // metres the robot must move to recompute the candidates
  int threads = 0;  // threads of the visibility map's rows and of the local maxima (0: the cores, up to 4)
  std::string export_dir;              // "pictures" {dir} writes only inside it ("": refused)
  int domain = -1;

  void validate() const;               // throws core::ConfigError naming the key
  void apply_robot(const core::RobotDescription& robot);  // the camera, visual plane, footprint
  static VisibilityMapConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
  visibility::VisibilityParams visibility_params() const;
  visibility::ReachableParams reachable_params() const;
  visibility::LocalMaximaParams maxima_params() const;
};

class VisibilityMapNode {
 public:
  explicit VisibilityMapNode(const VisibilityMapConfig& config);
  ~VisibilityMapNode();
  void run();  // until core::stop_requested()

 private:
  using Work = std::variant<msg::MapSnapshot, msg::MapDelta, msg::RobotState>;
  // What one pass of the worker loop changed.
  struct Batch {
    std::uint64_t from_version = 0;
    std::size_t versions = 0;         // map versions handled
    std::size_t added = 0, removed = 0;
    bool full = false;                // the visibility map must be recomputed from scratch
    bool robot_moved = false;
    bool plane_changed = false;       // the robot's head height moved the visual plane
  };

  void enqueue(Work w, const char* topic);
  void handle(const msg::MapSnapshot& s, Batch& b);
  void handle(const msg::MapDelta& d, Batch& b);
  void handle(const msg::RobotState& r, Batch& b);
  void replaced();
  void applied(const world::MapDelta& d);
  const world::OccupancyMap& map() const { return replica_->map(); }
  visibility::ConfigGrid config_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const;
  // The cells over the known bounds with grid_margin, their edges on multiples of chunk metres.
  visibility::ConfigGrid known_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double chunk) const;
  void update_visibility(Batch& b);
  void evaluate(const Batch& b);
  // vismap/heat: the largest visibility over the orientations per reachable cell.
  void publish_heat(const std::vector<std::uint8_t>& reachable, std::uint64_t version);
  bus::Reply on_request(const std::string& op, const std::string& body);

  VisibilityMapConfig config_;
  visibility::VisibilityParams vparams_;
  core::Counters counters_;
  core::WorkQueue<Work> queue_{256};

  // Worker state (only the worker thread touches these without results_mutex_; it takes the
  // lock to change what request handlers read: vm_, results_).
  std::unique_ptr<bus::MapReplica> replica_;  // (after requester_ and status_: made in the constructor)
  Batch* batch_ = nullptr;                    // the pass the replica's listener adds to
  visibility::BoundaryTracker tracker_;
  std::optional<msg::RobotState> robot_;
  std::optional<std::pair<double, double>> evaluated_at_;  // robot x, y of the last evaluation
  world::Grid2D projection_;                               // the 2D projection of...
  std::uint64_t projection_version_ = ~std::uint64_t{0};   // ...this map version...
  visibility::ConfigGrid projection_grid_;                 // ...over this grid
  double projection_plane_ = 0.0;                          // ...with the robot's head at this height
  std::uint64_t seq_ = 0;

  mutable std::mutex results_mutex_;
  std::unique_ptr<visibility::VisibilityMap> vm_;
  struct Results {
    std::uint64_t version = 0;         // replica version of the visibility map
    std::uint64_t candidates_version = 0;  // map version of the latest published candidates
    std::size_t boundary_voxels = 0;
    world::Grid2D obstacles;
    visibility::ReachableArea reachable;
    std::vector<visibility::Candidate> candidates;
    bool have_candidates = false;
    double robot_x = 0, robot_y = 0;
    std::string reachable_error;       // why the latest evaluation published nothing ("" when it did)
    std::string visibility_kind;       // "full" / "incremental"
    double visibility_ms = 0, projection_ms = 0, reachable_ms = 0, maxima_ms = 0;
  } results_;

  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Requester> requester_;
  std::unique_ptr<bus::Writer<msg::CandidateSetPubSubType>> candidates_out_;
  std::unique_ptr<bus::Writer<msg::VisibilityHeatPubSubType>> heat_out_;  // vismap/heat, when someone reads it
  std::unique_ptr<bus::Reader<msg::MapSnapshotPubSubType>> snapshot_in_;
  std::unique_ptr<bus::Reader<msg::MapDeltaPubSubType>> delta_in_;
  std::unique_ptr<bus::Reader<msg::RobotStatePubSubType>> robot_in_;
  std::unique_ptr<bus::Replier> replier_;
};

}  // namespace vsearch::visibility_map
