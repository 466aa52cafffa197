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
// 4. RF = lambda_dp DP + lambda_ni NI - lambda_mc MC (MC from NF here, in grid cells as the
//    paper's wavefront counts them, so its lambda_MC values mean what they meant), the best with an A* path
//    for the footprint wins (else the next best); at decision_deadline_ms the decision is taken
//    with what was rated (by visibility if nothing was), so it never waits forever;
// 5. the next view goes out on planner/next_view with its path.
// A newer candidate set supersedes a decision in progress. Requests: "stats" (the last decision:
// timings, counts, the chosen view, a digest of all ratings), "redecide" (decide again on the
// latest candidate set, e.g. with other workers).
//
// The mission (request "start" {"views": N}; "mission" reports it, "stop" ends it): the planner
// drives the loop of Fig. 3 one view at a time. The rules below are planning::Mission's
// (common/planning/mission.hpp, its ways on the grids ways.hpp); this service feeds it what
// happened on the bus and sends what it answers. It sends the initial view (where the robot
// stands), then for each view: waits for the gateway's view reached, for the map version that
// integrated it (map/info: what it revealed, unknown %), publishes the view's mission/progress,
// then decides on the first candidate set of that version computed where the robot stands. It
// ends the mission, with the reason, when the view budget is spent, when no candidate is left or
// the best one would see fewer than min_expected_voxels unknown voxels (candidates below that are
// skipped: NI's Imin / Imax term alone rates a nearly known view highly; the unknown space
// reachable from the robot is exhausted), when max_nothing_new views in a row revealed fewer
// than min_revealed voxels, or when every candidate is refused. Ended with no view taken, or with
// no candidate left or every one refused before half the budget, the mission "failed" (the
// launcher then exits 1); otherwise "done". It never stalls silently: a goal
// near a view already taken (repeat_distance, repeat_angle_deg) or one that oscillates between
// two places is skipped for the next candidate and counted as a stall; a goal the gateway
// refuses is counted and the next candidate goes. A goal's way is planned on the open mask (floor
// not seen yet walkable: NF, the distance criterion, MC); the walk keeps the whole body on seen
// floor (navigation::walking_footprint, as the gateway's A*). With gateway_looks (the default)
// the gateway looks at a way's unseen floor itself (glances, not views) before it walks it, and
// the walk is planned on the open mask too. Without, when a goal's way crosses unseen
// floor the robot looks first: a view from where the seen floor ends, looking along the way
// (look_ahead_m, look_first_tilt_deg), and the next decision goes on from what it saw; only
// when that goal's RF is look_first_gain times the best goal with a seen way, or none has one.
// With no goal to walk to at all, it looks around from where it stands (8 directions, three
// tilts, views not taken yet) before the mission ends.
//
// The search (request "start" {"views": N, "search": true}; paper §III-B, §III-H): after each
// view's map version the planner also waits for the map server's target belief of that view
// (map/target_belief: detected or not, the best position and its confidence, the probability
// mass within confidence_radius of it). The mission ends "found" when the confidence reaches
// found_confidence. Otherwise the weights follow one rule:
// - wide search (no detection yet): lambda_ni, lambda_dp_wide, and the gain per unit of motion
//   (Ye & Tsotsos' efficiency): RF = (lambda_dp DP + lambda_ni NI) / (1 + NF / cost_length_m).
//   With the map server's support prior p sits on the supports not yet looked at and in unknown
//   space, so DP leads the robot there and NI values making more supports visible. The next view
//   is the first of the best order over the best tour_stops views (planning::order_stops), so
//   that places near each other are taken together;
// - deep search (a detection whose confidence is below found_confidence): first a confirm view,
//   the detected position seen from a ring around it (1.5, 2, 1.2, 2.5 m; the nearest walk, not
//   a view taken already: the same image would say the same), else lambda_ni_deep,
//   lambda_dp_deep: DP rules, to confirm or refute it;
// - when the reachable unknown space is exhausted (the best Imax below min_expected_voxels) a
//   wide search goes on with the deep weights over what is known (p is still high where views
//   saw it badly), instead of ending.
// The jobs name the target probability version they must rate DP with. The strategy
// ("visibility", ours) can be replaced by the baselines of the experiments, with the same
// recognizer, probability and stop rule: "random" (a random candidate, seeded),
// "nearest_frontier" (the nearest candidate by NF that can reveal min_expected_voxels, as
// explore_lite), "imax" (RF = lambda_ni Imax - lambda_mc MC: optimistic gain as nbvplanner);
// and two references: "oracle" (knows the true position, oracle_target, and walks to the nearest
// view of it from the confirm ring: the lower bound on views and distance) and "explore" (ours
// with lambda_dp = 0 in the wide search: exploration only).
// Searching, when every option is skipped as a repeated goal or an oscillation, the options go
// again with repeats allowed: the budget, not the stall rules, ends a search.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/navigation/navigation.hpp"
#include "vsearch/planning/mission.hpp"
#include "vsearch/planning/strategy.hpp"
#include "vsearch/planning/views.hpp"

#include <vsearch/msg/missionPubSubTypes.h>
#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <deque>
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
  bool mc_in_cells = true;            // MC's NF in grid cells, the paper's wavefront steps (else metres)
  // footprint for NF and A* (the walking bounding box: from the robot description, --robot)
  core::RobotDescription robot;
  double free_radius = 0.4;           // unknown floor this near the robot is walkable: under its body (as the gateway's)
  // the mission
  double initial_tilt_deg = -20;      // the initial view, where the robot stands
  // Voxel counts below are of 5 cm voxels: a map of another resolution scales them to the same
  // volume (PlannerNode::voxels).
  std::uint64_t min_revealed = 200;   // a view revealing fewer voxels revealed nothing new...
  int max_nothing_new = 3;            // ...this many in a row end the mission
  std::uint32_t min_expected_voxels = 200;  // a candidate whose Imax is below this is not worth a view;
                                            // the best one's below it: nothing left to see
  double repeat_distance = 0.3;       // metres: a goal this near a view taken, ...
  double repeat_angle_deg = 20;       // ...looking this near the same way (pan; searching, tilt too), is a repeat
  int max_refusals = 20;              // next views refused in a row (no view reached between) that end the mission
  double view_timeout_s = 120;        // the gateway's answer, the candidates: none by then fails the mission
  double view_data_timeout_s = 10;    // a view's map version or belief not come by then: the view
                                      // revealed nothing (its depth refused or lost), the mission goes on
  // the search
  std::string strategy = "visibility";  // "visibility" (ours), "random", "nearest_frontier", "imax", "oracle"
                                        // (knows oracle_target: the lower bound), "explore" (ours, lambda_dp 0 wide)
  std::vector<double> oracle_target;  // the oracle's true target position [x, y, z]
  std::uint64_t seed = 1;             // the random strategy's
  double lambda_dp_wide = 1e6;        // DP weight in the wide search: DP ~ 1e-3 for a view of unseen space
                                      // under the uniform prior, NI ~ 1 (lambda_ni 1000): comparable terms
  double lambda_ni_deep = 10;         // the deep search's weights: DP ~ 0.01..0.1 for a view of a detection's
  double lambda_dp_deep = 1e6;        // neighbourhood, it rules
  double found_confidence = 0.9;      // the mass near the best detection that ends the search
  double cost_length_m = 5.0;         // wide search (ours): RF = (lambda_dp DP + lambda_ni NI) / (1 + NF / this),
                                      // the gain per unit of motion; 0: eq. 2 with lambda_mc
  // ...and the next view the first of the best order over the best tour_stops views at least
  // tour_spacing_m apart, rated at least tour_min_fraction of the best (planning::order_stops: the
  // expected cost of finding the object, a view costing cost_length_m of walk); 0 or 1: the best RF
  int tour_stops = 6;
  double tour_spacing_m = 1.0;
  double tour_min_fraction = 0.25;
  // Look first: a goal whose way crosses unseen floor is approached by a view from where the seen
  // floor ends, looking along the way look_ahead_m on, tilted look_first_tilt_deg.
  double look_ahead_m = 1.0;
  double look_first_gain = 2.0;       // ...when its RF is this many times the best goal with a seen way
  double look_first_tilt_deg = -60;
  // Views aimed at the belief's most probable places (TargetBelief.places; ours, wide search):
  // the first place_views places, each from the distances where the detector model below is sure
  // of it (planning::sure_distances), place_bearings bearings a ring, rated with the rest.
  int place_views = 4;                // places aimed at (0: none)
  int place_bearings = 12;
  double place_concentration = 4;     // ...each holding at least this many times the mass of an even spread
                                      // (a flat belief's places are anywhere: the visibility map's views serve)
  double detector_rmin = 0.6;         // metres: the detector's range...
  double detector_r0 = 3.0;           // ...and full resolution (the launcher's --range)
  double detector_elevation_full = M_PI / 2;  // radians: views steeper than this detect less (--elevation)
  bool gateway_looks = true;          // the gateway looks at unseen floor on a goal's way (glances: not views)
                                      // before the body goes there: the walk is planned on the open mask
                                      // and no view is spent looking first (false: the views above)
  // Survival: the mission persisted here (mission.json, see mission_checkpoint.cpp; "" = not),
  // and the view in flight sent again when its answer (the gateway's, its map version, its
  // belief) has not come for this long, or when a service on its way restarted.
  std::string state_dir;
  double resend_after_s = 20;
  int domain = -1;

  void validate() const;
  void apply_robot(const core::RobotDescription& robot);  // the camera, visual plane, footprint
  static PlannerConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
  planning::StrategyParams strategy_params() const;
};

class PlannerNode {
 public:
  explicit PlannerNode(const PlannerConfig& config);
  void run();  // until core::stop_requested()

 private:
  using Clock = std::chrono::steady_clock;
  struct Redecide {};  // the "redecide" request: decide again on the latest candidate set
  struct Start {
    std::uint32_t views;
    bool search = false;
  };
  struct Stop {  // request "stop": ends the mission with this state and reason
    std::string state = "done", reason = "stopped on request";
  };
  using Work = std::variant<msg::CandidateSet, msg::Grid2D, msg::RobotState, msg::WorkerHeartbeat, msg::RatingResult,
                            Redecide, msg::ViewReached, msg::MapInfo, Start, Stop, msg::TargetBelief>;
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
    std::vector<std::uint8_t> blocked;  // the walk: the body on seen floor (the open mask when the gateway looks)
    std::vector<std::uint8_t> seen;     // the body on seen floor
    std::vector<std::uint8_t> open;     // NF: unseen floor walkable
    navigation::NavigationFunction nf;  // on open
    core::SensorConfiguration current;
    std::size_t reissued = 0;
  };

  void handle(const msg::CandidateSet& c);
  void handle(const msg::Grid2D& g);
  void handle(const msg::RobotState& r);
  void handle(const msg::WorkerHeartbeat& h);
  void handle(const msg::RatingResult& r);
  void handle(const Redecide&);
  void handle(const Start& s);
  void handle(const Stop&);
  void handle(const msg::ViewReached& v);
  void handle(const msg::MapInfo& m);
  void handle(const msg::TargetBelief& b);
  void await_map_info(std::uint64_t view_id);  // a view taken: wait for its map version
  void wait_for_candidates();         // the view is done: wait for the next decision's candidates
  void decide_on_early_candidates();  // candidates that waited for the robot's state or the map
  void add_place_views(Decision& d);
  void view_data_missing();
  void after_view();  // the view's map version (and belief, searching) came: end or decide
  // The rules of a mission of budget views (a search or not) from the configuration.
  planning::MissionRules mission_rules(std::uint32_t budget, bool search) const;
  // Sends the mission's next goal (planning::Mission::next_goal on the last decision's grids);
  // false when none is left.
  bool send_next_goal();
  void send_next_view(const core::SensorConfiguration& c, const std::vector<Eigen::Vector2d>& path, double rating,
                      const std::string& reason, std::uint64_t map_version);
  void send_initial_view();
  // Ends the mission; "done" with no view taken becomes "failed" ("no view taken: ...").
  void end_mission(const std::string& state, const std::string& reason);
  // No candidate, or every one refused or without a path: "failed" before half the view budget
  // ("stuck after N of B views ..."), else "done".
  void end_stuck(const std::string& reason);
  // A count of 5 cm voxels in the map's own (the obstacle grid's resolution): the same volume.
  double voxels(double at_5cm) const;
  void publish_progress(const std::string& state, const std::string& reason);
  void check_mission_timeout();
  void check_workers();
  void dispatch();
  void send(std::uint64_t job_id, Job& job, const std::string& worker);
  void finish(const char* why);
  // The wide search: the first of the best order over the best few places first (tour.hpp);
  // returns the milliseconds it took.
  double order_places(const Decision& d, std::vector<planning::Option>& options, double view_cost_m);
  bus::Reply on_request(const std::string& op, const std::string& body);
  bus::Reply answer(const std::string& op);  // stats, redecide, mission
  void update_mission_json();                // the "mission" request's answer, on the planner's thread
  std::size_t outstanding(const std::string& worker) const;
  // Survival (mission_checkpoint.cpp): the mission to and from state_dir; the view in flight again.
  std::string checkpoint_path() const;
  void save_checkpoint() const;
  bool restore_checkpoint();
  // The view in flight across failures on its way (view_recovery.cpp): watches the services'
  // incarnations and the answer's delay; recovers the view (sent again, its info asked of the map
  // server, or, when lost says it may be lost and the map server lacks it, taken again).
  void watch_restarts();
  void recover_view(const std::string& why, bool lost);
  void retake_view(const std::string& why);

  PlannerConfig config_;
  std::unique_ptr<planning::Strategy> strategy_;  // by config_.strategy, anew for each mission
  core::Counters counters_;
  core::WorkQueue<Work> queue_{1024};
  std::map<std::string, Worker> workers_;
  std::optional<world::Grid2D> grid_;
  std::uint64_t grid_version_ = 0;
  std::optional<msg::RobotState> robot_;
  std::optional<Decision> decision_;
  std::optional<msg::CandidateSet> latest_;  // the latest candidate set
  std::deque<msg::MapInfo> early_info_;      // map/info that came before its view's gateway answer
  std::uint64_t next_decision_ = 1, next_job_ = 1, seq_ = 0;
  mutable std::mutex stats_mutex_;
  nlohmann::json last_decision_ = nlohmann::json::object();
  nlohmann::json mission_json_ = nlohmann::json::object();

  enum class Phase { kIdle, kWaitView, kWaitMapInfo, kWaitBelief, kWaitCandidates, kDeciding, kDone };
  // The state machine's state (views, repeats, stalls, options, the search's mode) and what the
  // service adds: where the mission waits, the view under way, the last decision's grids.
  struct Mission : planning::Mission {
    Phase phase = Phase::kIdle;
    bool initial_pending = false;         // started before the robot's state came
    std::uint32_t collisions = 0;
    std::uint64_t next_view_id = 0;       // the NextView's decision id awaited from the gateway
    std::uint64_t awaited_view = 0;       // the view whose map version is awaited
    std::uint64_t min_version = 0;        // candidates of at least this version
    std::uint64_t map_version = 0;
    double decision_ms = 0;               // of the decision that chose the view under way
    double last_unknown = -1, last_observable_unknown = -1;
    std::uint64_t last_revealed = 0;
    core::SensorConfiguration pending;      // the view under way
    std::vector<Eigen::Vector2d> contacts;  // where the body touched the world (obstacles from then on)
    msg::CandidateSet set;                // the last decision's candidates
    std::uint64_t reachable_cells = 0;    // their reachable area's
    world::Grid2D grid;
    std::vector<std::uint8_t> blocked, open, seen;  // the last decision's (see Decision)
    Clock::time_point phase_since;
    std::string end_state, end_reason;
    // the search
    std::vector<Eigen::Vector2d> unseen_cells;  // this decision's first cells of ways refused as unseen
    std::optional<msg::TargetBelief> belief;  // the latest, of the last view
    std::vector<msg::TargetBelief> beliefs;   // one per view
    bool taken_again = false;             // the view in flight was taken again (view_recovery.cpp)
    bool resent = false;                  // ...or its NextView sent again
  };
  Mission mission_;
  bool mission_active() const { return mission_.phase != Phase::kIdle && mission_.phase != Phase::kDone; }
  bool waits_for_view() const {
    return mission_.phase == Phase::kWaitView || mission_.phase == Phase::kWaitMapInfo || mission_.phase == Phase::kWaitBelief;
  }

  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<bus::Writer<msg::NextViewPubSubType>> next_view_out_;
  std::unique_ptr<bus::Writer<msg::MissionProgressPubSubType>> progress_out_;
  std::unique_ptr<bus::Reader<msg::ViewReachedPubSubType>> reached_in_;
  std::unique_ptr<bus::Reader<msg::MapInfoPubSubType>> info_in_;
  std::unique_ptr<bus::Reader<msg::TargetBeliefPubSubType>> belief_in_;
  std::unique_ptr<bus::Reader<msg::CandidateSetPubSubType>> candidates_in_;
  std::unique_ptr<bus::Reader<msg::Grid2DPubSubType>> grid_in_;
  std::unique_ptr<bus::Reader<msg::RobotStatePubSubType>> robot_in_;
  std::unique_ptr<bus::Reader<msg::WorkerHeartbeatPubSubType>> heartbeat_in_;
  std::unique_ptr<bus::Reader<msg::RatingResultPubSubType>> result_in_;
  std::unique_ptr<bus::Replier> replier_;
  std::optional<msg::NextView> in_flight_;        // the view under way, as sent
  Clock::time_point in_flight_sent_;              // when it was last sent
  std::optional<Clock::time_point> resend_at_;    // send it again then (restored, or a restart seen)
  std::string resend_waits_for_;                  // ...once this restarted service runs
  bool resend_lost_ = false;                      // ...and what it saw may be lost there
  int followups_ = 0;                             // resends of the view in flight since it was sent
  Clock::time_point reached_at_ = Clock::now();   // when the view in flight was reached (or taken again)
  std::unique_ptr<bus::Requester> requester_;     // asks the map server about a view
  std::map<std::string, std::uint64_t> incarnations_;  // of the services on the view's way
  std::unique_ptr<bus::StatusMonitor> monitor_;
  Clock::time_point started_ = Clock::now();
};

}  // namespace vsearch::planner
