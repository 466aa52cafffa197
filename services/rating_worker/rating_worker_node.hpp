// rating_worker: rates candidate views for the planner (paper §III-C..E). Keeps a replica of the
// map by version (bus::MapReplica), takes rating jobs on its own topic rating/job/<worker id>,
// waits until its replica has the version a job names (at most job_wait_s, then refuses the job
// as naming an unknown version), rates every candidate (DP, Imin, Imax, N, NI; the planner adds
// the motion cost) and answers on rating/result. A heartbeat every heartbeat_ms on
// rating/heartbeat tells the planner it is alive and how many jobs wait. Any number of workers,
// started in any order, on any host: the planner finds them by their heartbeats. Its status
// (vsearch/status) is reported as rating_worker-<worker id>.
// DP's p(v, t): the map server's map/target_probability of the version a job names
// (probability_version; the job waits for it as for its map version), spread evenly over the
// dense view's voxels inside each of its voxels; a job naming version 0 rates with p uniform over
// the voxels that are not occupied (exploration).
#pragma once

#include "vsearch/bus/map_replica.hpp"
#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/probability/target_probability.hpp"
#include "vsearch/rating/rating.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <variant>

namespace vsearch::rating_worker {

struct RatingWorkerConfig {
  std::string worker_id;     // "" = <hostname>-<pid>
  double rmin = 0.5;         // metres (object model)
  double rmax = 3.0;
  double rho_range = 0;      // metres: DP's resolution factor is 1 up to here (0: rmin), the detector's r0
  double elevation_full = M_PI / 2;  // radians: DP's elevation factor, the detector's (pi/2, pi/2: off)
  double elevation_zero = M_PI / 2;
  double hfov_deg = 33.0;    // hfov, vfov, z_head: from the robot description (--robot)
  double vfov_deg = 33.0;
  int rays_x = 0;            // 0: neighbouring rays one voxel apart at rmax
  int rays_y = 0;
  double z_head = 1.4;
  double heartbeat_ms = 100;
  double job_wait_s = 2.0;   // how long a job may wait for its map version
  double job_delay_ms = 0;   // a pause before each job: a slow host, for trying the planner's failover
  // The orientation bins whose ray templates are built while no work waits (the visibility map's
  // candidates look along their centres): 0 = the visibility map's defaults for this camera
  // (VisibilityParams), -1 = none (templates are then built by the jobs that need them).
  int warm_pan_bins = 0;
  int warm_tilt_bins = 0;
  int domain = -1;

  void validate() const;
  void apply_robot(const core::RobotDescription& robot);  // the camera, visual plane, footprint
  static RatingWorkerConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
  rating::RatingParams rating_params() const;
};

class RatingWorkerNode {
 public:
  explicit RatingWorkerNode(const RatingWorkerConfig& config);
  ~RatingWorkerNode();
  void run();  // until core::stop_requested()
  const std::string& id() const { return id_; }

 private:
  using Work = std::variant<msg::MapSnapshot, msg::MapDelta, msg::RatingJob, msg::TargetProbability>;
  struct Pending {
    msg::RatingJob job;
    std::chrono::steady_clock::time_point since;
  };
  void handle(const msg::RatingJob& j);
  void handle(const msg::MapSnapshot& s) { replica_->handle(s); }
  void handle(const msg::MapDelta& d) { replica_->handle(d); }
  void handle(const msg::TargetProbability& t);
  void serve_pending();
  void rate(const msg::RatingJob& j);
  void refuse(const msg::RatingJob& j, int code, const std::string& why, const char* counter);
  msg::RatingResult result_for(const msg::RatingJob& j);
  void heartbeat();  // on heartbeat_thread_
  void make_rater(const rating::RatingParams& params);
  void prepare_templates();
  bool warm_template();  // one more of the warm bins' templates; false when none was built  // for view_ and
                         // probability_, templates_ kept
  void refresh_view(std::uint64_t probability_version, double plane);

  RatingWorkerConfig config_;
  std::string id_;
  core::Counters counters_;
  core::WorkQueue<Work> queue_{256};
  std::deque<Pending> pending_;
  std::unique_ptr<world::DenseView> view_;  // of the replica at view_version_
  std::uint64_t view_version_ = 0;
  std::vector<float> probability_;
  std::uint64_t probability_version_ = 0;            // of probability_ (0: uniform)
  std::optional<probability::ProbabilityGrid> target_;  // the latest map/target_probability...
  std::uint64_t target_version_ = 0;                    // ...and its version
  std::unique_ptr<rating::Rater> rater_;
  // Ray templates outlive the Raters (one per map version): they depend on the parameters only.
  // Missing ones are wanted, not built, by a job (the DDA rates it): prepare_templates builds them.
  std::shared_ptr<rating::RayTemplateCache> templates_ =
      std::make_shared<rating::RayTemplateCache>(std::size_t{512} << 20, false);
  // The visual plane the last job rated at (before any job: config_.z_head): where templates are
  // built while no work waits.
  double plane_of_last_job() const { return last_plane_ ? *last_plane_ : config_.z_head; }
  std::optional<double> last_plane_;
  rating::RateCounts rated_;         // rater_->counts() at the last job (for the counters)
  std::size_t warm_next_ = 0;        // the next warm bin (pan-major)
  double warm_plane_ = 0.0;          // the plane and resolution the warm bins are built for
  double warm_resolution_ = 0.0;
  std::uint64_t seq_ = 0;
  // The heartbeat has a thread of its own: a long job must not look like a dead worker.
  std::atomic<std::uint32_t> queued_{0};
  std::atomic<std::uint64_t> version_{0};
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> heartbeat_seq_{0};
  std::thread heartbeat_thread_;

  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Requester> requester_;
  std::unique_ptr<bus::MapReplica> replica_;
  std::unique_ptr<bus::Writer<msg::RatingResultPubSubType>> result_out_;
  std::unique_ptr<bus::Writer<msg::WorkerHeartbeatPubSubType>> heartbeat_out_;
  std::unique_ptr<bus::Reader<msg::MapSnapshotPubSubType>> snapshot_in_;
  std::unique_ptr<bus::Reader<msg::MapDeltaPubSubType>> delta_in_;
  std::unique_ptr<bus::Reader<msg::RatingJobPubSubType>> job_in_;
  std::unique_ptr<bus::Reader<msg::TargetProbabilityPubSubType>> target_in_;
};

}  // namespace vsearch::rating_worker
