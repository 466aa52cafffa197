// The mission's state machine on plain data (paper Fig. 3, §III-G, §III-H), without DDS: the
// planner service feeds it what happened (a decision's options, a view reached or refused, what
// the view revealed, the target belief) and does what it answers (a goal to send, the end).
// - Views: each reached view counts once and joins `taken`; the budget ends the mission.
// - Repeats and stalls: a goal near a view taken (the repeat rule, views.hpp; searching, tilt
//   counts: a table top and the floor below it are two views) or one going back to where it was
//   two views ago (A -> B -> A -> B) is skipped as a stall; a goal refused once is not sent again.
//   Searching, when every option was skipped so, the options go again with repeats allowed: the
//   budget, not the stall rules, ends a search.
// - Options: a rated option whose Imax is below min_expected_voxels is not worth a view, except
//   when a search goes on over what is known (deep, sweep) or when the chance of detecting the
//   target is most of its gain (a view of a place seen already, holding p); a goal without a walk on seen
//   floor is kept as the best beyond unseen floor and looked at first (a view from where the seen floor ends)
//   when the strategy finds it worth it (Strategy::worth_looking_first), else when nothing else has a walk;
//   with no goal at all the robot looks around where it stands.
// - Searching: wide (no detection: the strategy's lambda_dp_wide, lambda_ni), deep (a detection
//   short of found_confidence: first a confirm view of it from its ring, then lambda_dp_deep,
//   lambda_ni_deep), sweep (the reachable unknown exhausted, the best Imax below
//   min_expected_voxels: the deep weights over what is known, instead of ending); found at
//   found_confidence. The oracle first walks to a view of the true position.
// - The end: exploring, the unknown space in reach exhausted or max_nothing_new views in a row
//   that revealed fewer than min_revealed voxels; max_refusals refusals in a row fail it; stuck
//   (no goal) before half the budget fails it, after it is done; no view taken fails it.
#pragma once

#include "vsearch/core/counters.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/planning/strategy.hpp"
#include "vsearch/planning/views.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::planning {

struct MissionRules {
  std::uint32_t budget = 50;  // views
  bool search = false;        // a search (the target belief decides) or an exploration
  RepeatRule repeat;          // tilt is set from search by Mission::begin
  double min_revealed =
      200;  // voxels (of the map's resolution): a view revealing fewer revealed nothing new...
  int max_nothing_new = 3;           // ...this many in a row end an exploration
  double min_expected_voxels = 200;  // an option whose Imax is below this is not worth a view
  int max_refusals = 20;             // refusals in a row (no view reached between) that fail the mission
  double found_confidence = 0.9;     // the belief's confidence that ends a search, found
  double lambda_ni = 1000, lambda_dp_wide = 1e6;  // the wide search's weights (lambda_dp: the strategy's say)
  double lambda_ni_deep = 10, lambda_dp_deep = 1e6;  // deep and sweep
  double look_first_gain = 2;                        // see Strategy::worth_looking_first
};

// One option of a decision: a candidate view with its score, best first in the list.
struct Option {
  std::uint32_t index = 0;  // into the decision's candidates
  core::SensorConfiguration view;
  double rf = 0;
  std::uint32_t i_max = 0;
  bool rated = false;  // false: ranked by visibility (nothing was rated)
  double gain = 0;     // the strategy's gain (Strategy::gain), for the order over places
  double detection =
      0;  // the part of gain that is the chance of detecting the target (Strategy::detection_gain)
};

// A view and the walk there (points on the floor, from the robot; empty: where it stands).
struct Walk {
  core::SensorConfiguration view;
  std::vector<Eigen::Vector2d> path;
};

// Where the body can go in this decision: the planner's grids (GridWays, ways.hpp).
using Fresh = std::function<bool(const core::SensorConfiguration&)>;
class Ways {
 public:
  virtual ~Ways() = default;
  // The walk to goal keeping the body where it may go; nullopt: none.
  virtual std::optional<std::vector<Eigen::Vector2d>> path_to(const core::SensorConfiguration& goal) = 0;
  // A view from where the seen floor ends on the way to goal, looking along it (the first fresh
  // of a few tilts, else the last), with the walk there; nullopt when the way is seen all along
  // or there is none.
  virtual std::optional<Walk> look_first(const core::SensorConfiguration& goal, const Fresh& fresh) = 0;
  // A fresh view of position from its ring (ring_views), the preferred distance first and there
  // the nearest walk; nullopt: none.
  virtual std::optional<Walk> view_of(const Eigen::Vector3d& position, const Fresh& fresh) = 0;
  // The first fresh look-around view from where the robot stands; nullopt: none.
  virtual std::optional<core::SensorConfiguration> look_around(const Fresh& fresh) = 0;
};

enum class GoalKind { kOption, kLookFirst, kConfirm, kOracle, kLookAround };
struct Goal {
  GoalKind kind = GoalKind::kOption;
  Walk walk;
  double rating = 0;
  std::string reason;
};

struct End {
  std::string state;  // "done" or "failed"
  std::string reason;
};

// What the mission needs of a view's target belief.
struct BeliefSummary {
  bool detected = false;
  bool has_position = false;  // a detection whose position the belief holds
  double confidence = 0;
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
};

std::string describe(const core::SensorConfiguration& c);  // "(x, y, pan P, tilt T)", degrees

// The mission's state: public, as the planner persists it (mission.json) and restores it.
class Mission {
 public:
  MissionRules rules;
  std::uint32_t views = 0, refused = 0, refused_in_row = 0, stalls = 0, nothing_new = 0;
  std::map<std::string, std::uint64_t> stall_reasons;
  std::vector<core::SensorConfiguration> taken;          // views reached
  std::vector<core::SensorConfiguration> refused_goals;  // goals the gateway refused
  std::vector<Option> options;                           // the last decision's, best first
  std::size_t next_option = 0;
  bool allow_repeats = false;  // the second pass over the options (searching)
  // the search
  std::string mode = "wide";            // "wide", "deep", "sweep"
  bool exhausted = false;               // the reachable unknown space (sweep once no detection holds)
  double lambda_dp = 0, lambda_ni = 0;  // the weights of the decision under way
  bool found = false;
  std::int64_t first_detection_view = -1;

  // A new mission under rules, scored by strategy (which must outlive it).
  void begin(const MissionRules& r, Strategy& strategy);
  void set_strategy(Strategy& strategy) { strategy_ = &strategy; }  // a restored mission's
  // The weights of the next decision: the mission's in a search, else the exploration's.
  Weights weights(const Weights& exploring) const;

  // A decision's options, best first. Exploring, with the unknown in reach exhausted (a rated
  // best Imax below min_expected_voxels): the end. Searching (the best over the options not taken
  // or refused yet), the search goes on by DP (sweep).
  std::optional<End> decided(std::vector<Option> list);
  // The next goal from the options (see the header's rules); nullopt: none left. detection: the
  // latest belief's position, if any (a deep search confirms it first).
  std::optional<Goal> next_goal(Ways& ways, const std::optional<Eigen::Vector3d>& detection,
                                core::Counters& counters);
  // The view sent was reached where c says.
  void reached(const core::SensorConfiguration& c);
  // The goal sent was refused: the end after max_refusals in a row.
  std::optional<End> refused_goal(const core::SensorConfiguration& goal, const std::string& why);
  // What the view revealed (counted = false: a view taken again, whose first take was integrated).
  void integrated(std::uint64_t revealed, bool counted, core::Counters& counters);
  // The view's map version (and belief, searching) came: found, the budget, nothing new; else
  // nullopt: decide the next view. A belief also sets the search mode and its weights.
  std::optional<End> after_view(const std::optional<BeliefSummary>& belief);
  // No goal left: "failed" before half the budget ("stuck after N of B views ..."), else "done".
  End stuck(const std::string& reason) const;
  // An end as it stands: "done" with no view taken becomes "failed" ("no view taken: ...").
  End end(const std::string& state, const std::string& reason) const;

 private:
  bool fresh(const core::SensorConfiguration& v) const;  // neither taken nor refused
  bool same_as_any(const core::SensorConfiguration& v,
                   const std::vector<core::SensorConfiguration>& seen) const;
  void stall(const std::string& kind, const core::SensorConfiguration& c, core::Counters& counters);
  std::optional<Goal> look_first(Ways& ways, const Option& o, core::Counters& counters);
  Strategy* strategy_ = nullptr;
};

}  // namespace vsearch::planning
