// planner: chooses the next view (paper §III-G, Fig. 3). For each candidate set of the
// visibility map (one per map version) it makes one decision:
// 1. candidate examination: the navigation function NF from the robot (wavefront, Chamfer, on
//    map/grid2d inflated for the footprint) drops candidates farther than max_distance or
//    unreachable, then the best K by visibility stay;
// 2. rating jobs of batch_size candidates go to the rating workers alive (those whose heartbeat
//    came within heartbeat_timeout_ms), the least loaded first, each on its own topic, tagged with
//    the decision, a job id and the map version;
// 3. results are gathered: a duplicate is discarded, a result for a job the worker was not given
//    is refused; a job whose worker vanished or that missed job_deadline_ms goes to another worker;
// 4. RF = lambda_dp DP + lambda_ni NI - lambda_mc MC (MC from NF here), the best with an A* path
//    for the footprint wins (else the next best); at decision_deadline_ms the decision is taken
//    with what was rated (by visibility if nothing was), so it never waits forever;
// 5. the next view goes out on planner/next_view with its path.
// A newer candidate set supersedes a decision in progress. Requests: "stats" (the last decision:
// timings, counts, the chosen view, a digest of all ratings), "redecide" (decide again on the
// latest candidate set, e.g. with other workers).
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/navigation/navigation.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <variant>

namespace vsearch::planner {

struct PlannerConfig {
  std::size_t max_candidates = 1000;  // K: the best by visibility after the distance criterion
  double max_distance = 1e9;          // metres of NF (the distance criterion); default: no limit
  std::size_t batch_size = 50;        // candidates per rating job
  double heartbeat_timeout_ms = 500;  // a worker without heartbeat this long has vanished
  double job_deadline_ms = 1000;      // a job not answered this long goes to another worker
  double decision_deadline_ms = 3000; // the decision is taken by then with what was rated
  // RF weights: the paper's exploration setting
  double lambda_dp = 0.0, lambda_ni = 1000.0, lambda_mc = 0.1;
  double alpha_avg = 1.0, alpha_err = 1.0, alpha_nf = 1.0, alpha_p = 0.0, alpha_t = 0.0;
  // footprint for NF and A* (the HRP-2's walking bounding box)
  double half_length = 0.30, half_width = 0.25, safety_margin = 0.10;
  double free_radius = 1.5;           // unknown floor this near the robot is walkable (as the reachable area)
  int domain = -1;

  void validate() const;
  static PlannerConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
  navigation::FootprintParams footprint() const;
};

class PlannerNode {
 public:
  explicit PlannerNode(const PlannerConfig& config);
  void run();  // until core::stop_requested()

 private:
  using Clock = std::chrono::steady_clock;
  struct Redecide {};  // the "redecide" request: decide again on the latest candidate set
  using Work = std::variant<msg::CandidateSet, msg::Grid2D, msg::RobotState, msg::WorkerHeartbeat, msg::RatingResult,
                            Redecide>;
  struct Worker {
    Clock::time_point last_heartbeat;
    std::uint32_t queued = 0;
    std::uint64_t replica_version = 0;
    bool alive = true;
    std::unique_ptr<bus::Writer<msg::RatingJobPubSubType>> jobs;
  };
  struct Job {
    std::vector<std::uint32_t> indices;  // into the decision's candidates
    std::string worker;                  // "" = waiting for one
    std::set<std::string> given_to;      // every worker it was sent to
    Clock::time_point sent;
    bool done = false;
  };
  struct Rated {
    double dp = 0, ni = 0, rf_worker = 0;
    std::uint32_t i_min = 0, i_max = 0, n = 0;
    int error = 0;
  };
  struct Decision {
    std::uint64_t id = 0;
    std::uint64_t map_version = 0;
    Clock::time_point started;
    msg::CandidateSet set;
    std::vector<std::uint32_t> chosen;  // candidate indices after examination, best visibility first
    std::vector<std::optional<Rated>> ratings;  // by candidate index
    std::map<std::uint64_t, Job> jobs;
    world::Grid2D grid;
    std::vector<std::uint8_t> blocked;
    navigation::NavigationFunction nf;
    core::SensorConfiguration current;
    std::size_t reissued = 0;
  };

  void handle(const msg::CandidateSet& c);
  void handle(const msg::Grid2D& g);
  void handle(const msg::RobotState& r);
  void handle(const msg::WorkerHeartbeat& h);
  void handle(const msg::RatingResult& r);
  void handle(const Redecide&);
  void check_workers();
  void dispatch();
  void send(std::uint64_t job_id, Job& job, const std::string& worker);
  void finish(const char* why);
  bus::Reply on_request(const std::string& op, const std::string& body);
  std::size_t outstanding(const std::string& worker) const;

  PlannerConfig config_;
  core::Counters counters_;
  core::WorkQueue<Work> queue_{1024};
  std::map<std::string, Worker> workers_;
  std::optional<world::Grid2D> grid_;
  std::uint64_t grid_version_ = 0;
  std::optional<msg::RobotState> robot_;
  std::optional<Decision> decision_;
  std::optional<msg::CandidateSet> latest_;  // the latest candidate set
  std::uint64_t next_decision_ = 1, next_job_ = 1, seq_ = 0;
  mutable std::mutex stats_mutex_;
  nlohmann::json last_decision_ = nlohmann::json::object();

  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::NextViewPubSubType>> next_view_out_;
  std::unique_ptr<bus::Reader<msg::CandidateSetPubSubType>> candidates_in_;
  std::unique_ptr<bus::Reader<msg::Grid2DPubSubType>> grid_in_;
  std::unique_ptr<bus::Reader<msg::RobotStatePubSubType>> robot_in_;
  std::unique_ptr<bus::Reader<msg::WorkerHeartbeatPubSubType>> heartbeat_in_;
  std::unique_ptr<bus::Reader<msg::RatingResultPubSubType>> result_in_;
  std::unique_ptr<bus::Replier> replier_;
};

}  // namespace vsearch::planner
