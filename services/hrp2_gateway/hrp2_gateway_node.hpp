// hrp2_gateway: the only service that knows it drives an HRP-2 (paper Fig. 3, "next view" ->
// walk + head motion). For each next view of the planner it:
// 1. checks the goal: finite, on the current 2D map (map/grid2d), tilt within the head's limits;
// 2. plans the body path with A* on that map, obstacles inflated for the walking footprint and
//    safety margin (unknown floor counts as walkable only within free_radius of the robot, as
//    the planner's navigation function; with no such path, over floor not seen yet);
// 2b. checks the body's way (check_way): every pose of the motion, 5 cm / 5 degrees apart, the
//    body box grown by clear_margin, may cover only cells the map has seen free (kFree, kSeen) or
//    where the body has been (its trail; where it starts it may turn: the launcher checks it).
//    What it covers unseen it glances at first: the head turned there, a depth cloud for the map
//    (map_only: no image, not a view), the lowest edge of the view at the nearest such cell, then
//    90 % of a field of view higher (three glances a direction, glances_max a next view), and it
//    waits for the 2D map of it. When the head cannot see it from where the body stands it turns
//    to face the way first if that turn alone is clear, or takes the other gait (no turn on the
//    way: HRP-2 steps sideways and backwards). A way that stays unseen is refused
//    (rejected.unseen_way). Maps coarser than 0.1 m are walked as before (navigation::way_checkable);
// 3. chooses the body's final yaw and the head pan so that the body turns least and the head
//    stays within its limits, and time-parametrises the motion (turn, walk, turn, then head) from
//    the robot description's speeds;
// 4. has the driver execute it and take a view on arrival, then publishes gateway/view_reached:
//    reached with the view id, or refused / stopped with the reason and the counter it counts.
// After a contact it retraces the last backoff_s of the motion (the way it came is free).
// A next view sent again (the planner's view in flight, after a restart somewhere on its way) is
// answered again, never walked twice; a view the planner takes again comes as a new decision where
// the robot stands (no walk).
// It accounts views reached and refused (by reason), collisions, distance walked, body turning,
// head rotation and motion time (request "stats"). The driver is an interface (robot_driver.hpp);
// SimDriver drives sim_plant over DDS.
#pragma once

#include "robot_driver.hpp"

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/work_queue.hpp"
#include "vsearch/navigation/navigation.hpp"
#include "vsearch/robot/motion.hpp"
#include "vsearch/world_model/projection.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <variant>

namespace vsearch::hrp2_gateway {

struct GatewayConfig {
  core::RobotDescription robot;   // from --robot
  double free_radius = 0.4;       // unknown floor this near the robot is walkable: under its body (as the planner's)
  double motion_timeout_s = 30;   // the driver's answer may take the motion's duration plus this
  double backoff_s = 2;           // after a contact, retrace this much of the motion (0: stay)
  bool check_way = true;          // the body's way must cover only floor seen free or where it has been (false: as before
                                  // issue 13, unseen floor walked, for comparison)
  int glances_max = 8;            // looks at the way per next view before a way not seen free is refused
  double glance_wait_s = 3;       // the 2D map of a glance may take this long
  double clear_margin = 0.03;     // metres the body box grows in the check of the way
  int domain = -1;

  void apply_robot(const core::RobotDescription& r) { robot = r; }
  void validate() const;
  static GatewayConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
};

class GatewayNode {
 public:
  GatewayNode(const GatewayConfig& config);
  void run();  // until core::stop_requested()

 private:
  using Work = std::variant<msg::NextView, msg::Grid2D>;
  void handle(const msg::NextView& nv);
  void handle(const msg::Grid2D& g);
  // Answers nv refused; where: a point the refusal is about (the first cell of a way not seen free),
  // sent in ViewReached.contact.
  void refuse(const msg::NextView& nv, const std::string& counter, const std::string& why,
              const std::optional<Eigen::Vector2d>& where = std::nullopt);
  void answer(const msg::ViewReached& r);  // publishes gateway/view_reached and keeps it (last_answer_)
  // A next view the planner sent again (the same decision id as the last answered: answered
  // again) or an older one (ignored): true; false for a new decision.
  bool answered_again(const msg::NextView& nv);
  void back_off(const robot::Trajectory& t, double stopped_at);
  void escape();  // a side-step when there is nothing to retrace
  std::vector<std::pair<double, double>> escape_steps(const robot::RobotPose& start) const;  // (direction, metres)
  bus::Reply on_request(const std::string& op, const std::string& body);
  void remember_way(const robot::Trajectory& t);
  navigation::SweptCheck check_way(const robot::Trajectory& t, const robot::BodyPose& from) const;
  struct Glance {
    double azimuth = 0, distance = 0;  // the line of sight's world azimuth, the nearest cell of the way there
    int stage = 0;                     // glances that way before: the view goes 90 % of a field of view higher each
    double lowest = 0;                 // the depression of the first glance's lower edge that way (the later
                                       // ones go on from it: the column is seen without gaps)
  };
  std::optional<Glance> glance_target(const navigation::SweptCheck& way, const robot::RobotPose& at,
                                      const std::vector<Glance>& looked) const;
  bool glance(const Glance& g, const robot::RobotPose& at);
  std::size_t out_of_sight(const navigation::SweptCheck& way, const robot::RobotPose& at) const;

  GatewayConfig config_;
  core::Counters counters_;
  core::WorkQueue<Work> queue_{256};
  std::optional<world::Grid2D> grid_;
  std::uint64_t grid_version_ = 0, seq_ = 0;
  mutable std::mutex stats_mutex_;
  double distance_ = 0, turning_ = 0, head_rotation_ = 0, motion_time_ = 0;
  std::uint64_t glances_ = 0;
  std::vector<Eigen::Vector3d> trail_;      // where the body has been (x, y, yaw): free
  std::deque<msg::NextView> deferred_;      // next views that came during a glance
  std::vector<Glance> looked_;              // the glances from where the robot stands
  Eigen::Vector2d looked_from_{std::nan(""), std::nan("")};
  std::vector<Eigen::Vector2d> contacts_;  // where the body touched the world (obstacles from then on)
  // The cells ways were refused on from where the robot stands (glances did not see them free):
  // obstacles for the walks planned from here, as contacts, so the next way goes round them.
  std::vector<Eigen::Vector2d> unseen_refused_;
  std::optional<msg::ViewReached> last_answer_;          // the last decision's answer...
  bus::Participant participant_;
  bus::StatusReporter status_;
  std::unique_ptr<RobotDriver> driver_;
  std::unique_ptr<bus::Writer<msg::ViewReachedPubSubType>> reached_out_;
  std::unique_ptr<bus::Reader<msg::NextViewPubSubType>> next_view_in_;
  std::unique_ptr<bus::Reader<msg::Grid2DPubSubType>> grid_in_;
  std::unique_ptr<bus::Replier> replier_;
};

}  // namespace vsearch::hrp2_gateway
