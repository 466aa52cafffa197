// map_server: the map of record. Takes depth clouds with their sensor pose, checks them,
// filters them (PCL voxel grid + outlier removal), integrates them into the occupancy octree,
// versions the map, publishes each version's delta, a full snapshot that late joiners receive,
// and the 2D projection of obstacles; persists the map (with the last view's info and, searching,
// the target probability) and restores it on restart. Given the
// environment's box (bounds_min / bounds_max) it keeps how much of it is still unknown (and of a
// mask of observable voxels, coverage_mask) and publishes it per version on map/info.
// With target_search (and the box), it also keeps the target presence probability p(v, t)
// (vsearch/probability/target_belief.hpp): updated with each view's recognizer/detections once that view's cloud is
// integrated (occlusion comes from the map), published whole on map/target_probability (the
// workers' DP) and summarised on map/target_belief (the planner's search strategy).
// Requests (bus::Replier "map_server"): save {path}, load {path} (.ot: exact log-odds, else
// .bt), stats, snapshot, view {view_id} (whether that view was integrated, its map/info, and the
// target belief now: what a restarted planner asks instead of taking the view again).
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/world_model/cloud_filter.hpp"
#include "vsearch/world_model/coverage.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include "vsearch/probability/target_belief.hpp"

#include <vsearch/msg/recognitionPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <map>
#include <optional>

namespace vsearch::map_server {

struct MapServerConfig {
  world::MapParams map;                 // resolution 5 cm, OctoMap's sensor model
  world::CloudFilterParams filter;      // leaf = resolution, radius outlier removal
  double max_range = 6.0;               // rays cut here (the cloud's own max_range if smaller)
  double min_range = 0.6;               // points nearer the sensor are dropped: stereo mismatches crowd there
  std::size_t max_points = 1000000;     // larger clouds are refused
  double walkable_known_fraction = 0.7; // a column this much seen free (its low band 90 %, nothing
                                        // occupied) is free: world::PartlySeen
  double walk_seen_fraction = 0.5;      // one seen this much, seen free without a gap up to 0.9 m, nothing
                                        // occupied, is kSeen: the body may pass over it (the gateway's check)
  double free_to = 0.9;                 // a kSeen column is seen free without a gap from the band's bottom
                                        // up to this far above the floor (a table top unseen over floor seen
                                        // under it must not pass)
  double z_floor = 0.10;                // 2D projection from this height (below the top of a box of 0.14 m on
                                        // the floor, the target itself: the robot must not kick it)...
  double z_head = 1.55;                 // ...up to the top of the robot's head (robot description: footprint.height),
                                        // both above the floor the ground model finds (world_model/ground.hpp)
  double visual_plane_height = 1.4;     // the camera above the robot's feet: a view's sensor origin less this is
                                        // where the robot stands, the ground model's seed (robot description)
  double step_max = 0.10;               // robot description: walking.step_max
  double body_area = 0.30;              // robot description: the footprint's area (a raised patch smaller is
                                        // an obstacle, not floor: world::GroundParams::body_area)
  int snapshot_every = 5;               // publish a full snapshot every N versions (and on request)
  std::string state_dir;                // persistence (map + version); empty: none
  std::string export_dir;               // where a "save" request may write (empty: state_dir; both empty: nowhere)
  std::vector<double> bounds_min, bounds_max;  // the environment's box [x, y, z] for unknown %; empty: none
  std::string coverage_mask;            // .bt whose occupied voxels are the observable ones; empty: none
  bool target_search = false;           // keep p(v, t) (needs the box)
  probability::TargetBeliefParams target;            // its grid, the detector model (rmin / rmax: the recognizer's range)
  int domain = -1;

  void apply_robot(const core::RobotDescription& robot);

  void validate() const;                // throws core::ConfigError naming the field
  static MapServerConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
};

class MapServerNode {
 public:
  explicit MapServerNode(const MapServerConfig& config);
  void run();  // until core::stop_requested()

 private:
  void integrate(const msg::DepthCloud& cloud);
  bool check(const msg::DepthCloud& cloud, std::string& why, std::string& counter) const;
  void publish_version(const world::MapDelta& delta, bool force_snapshot, std::uint64_t view_id);
  void reset_coverage();  // from the whole map (start, restore, load)
  void publish_snapshot();
  void publish_grid();
  void persist();
  void persist_target();  // target.bel in state_dir (search)
  msg::TargetBelief belief_msg() const;  // the belief's summary as map/target_belief (header not set)
  void restore_target();
  void update_target(const msg::Detections& d);
  void publish_target();
  void restore();
  bus::Reply on_request(const std::string& op, const std::string& body);
  // The absolute path of `asked` (relative: to the export directory) when it lies inside it.
  bool inside_export_dir(const std::string& asked, std::string& path, std::string& why) const;

  MapServerConfig config_;
  core::Counters counters_;
  std::mutex map_mutex_;  // the map is read by request handlers on DDS threads
  std::optional<Eigen::Vector3d> feet_;  // where the robot stood at the last view (map_mutex_)
  world::OccupancyMap map_;
  world::Coverage coverage_;
  core::WorkQueue<msg::DepthCloud> queue_{64};  // clouds waiting; more are dropped and counted
  std::optional<probability::TargetBelief> target_;
  std::mutex detections_mutex_;
  std::vector<msg::Detections> detections_;     // waiting for their view's cloud
  std::uint64_t last_view_ = 0;                 // the latest view integrated
  std::map<std::uint64_t, msg::MapInfo> infos_;  // the last views' map/info, by view id (map_mutex_)
  std::uint64_t seq_ = 0;
  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::MapDeltaPubSubType>> delta_out_;
  std::unique_ptr<bus::Writer<msg::MapSnapshotPubSubType>> snapshot_out_;
  std::unique_ptr<bus::Writer<msg::Grid2DPubSubType>> grid_out_;
  std::unique_ptr<bus::Writer<msg::MapInfoPubSubType>> info_out_;
  std::unique_ptr<bus::Writer<msg::TargetProbabilityPubSubType>> probability_out_;
  std::unique_ptr<bus::Writer<msg::TargetBeliefPubSubType>> belief_out_;
  std::unique_ptr<bus::Reader<msg::DepthCloudPubSubType>> cloud_in_;
  std::unique_ptr<bus::Reader<msg::DetectionsPubSubType>> detections_in_;
  std::unique_ptr<bus::Replier> replier_;
};

}  // namespace vsearch::map_server
