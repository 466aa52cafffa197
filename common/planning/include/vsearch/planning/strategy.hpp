// Next-view strategies (paper §III-C, §III-G): how a rated candidate view is scored, behind one
// interface, chosen by name once at the planner's start-up (never a name compared in a loop).
// - "visibility" (ours): RF = lambda_dp DP + lambda_ni NI - lambda_mc MC (eq. 2); in the wide
//   search, with cost_length_m > 0, the gain per unit of motion (Ye & Tsotsos' efficiency):
//   RF = (lambda_dp DP + lambda_ni NI) / (1 + NF / cost_length_m);
//   ours also rates views aimed at the most probable places (aims_at_places);
// - "explore": ours with lambda_dp = 0 in the wide search (exploration only, a reference row);
// - "random": a uniform score from a seeded generator (the same sequence for the same seed);
// - "nearest_frontier": -NF, the nearest candidate first (as explore_lite);
// - "imax": lambda_ni Imax - lambda_mc MC, the optimistic gain (as nbvplanner);
// - "oracle": knows the target's true position: -(horizontal distance from the view to it); the
//   planner first tries a view of the position itself (views.hpp: ring_views), a reference row
//   for the lower bound on views and distance.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::planning {

// What a worker rated and what the planner knows of a candidate.
struct RatedView {
  double x = 0, y = 0;   // the view's position on the visual plane
  double dp = 0, ni = 0;
  std::uint32_t i_max = 0;
  double nf = 0;         // metres of NF from the robot
  double mc = 0;         // the motion cost (eq. 5)
};

// The weights of the decision under way.
struct Weights {
  double lambda_dp = 0, lambda_ni = 1000, lambda_mc = 0.1;
  double lambda_ni_explore = 1000;  // the exploration's lambda_ni (imax's weight in every mode)
  bool wide = false;          // a wide search (no detection yet)
  double cost_length_m = 0;   // > 0: the wide search's gain per unit of motion
};

struct StrategyParams {
  std::uint64_t seed = 1;                    // random's
  std::optional<Eigen::Vector3d> target;     // oracle's true position
};

class Strategy {
 public:
  virtual ~Strategy() = default;
  virtual const char* name() const = 0;
  // The score of one candidate; higher is better. Called once per rated candidate per decision,
  // in the decision's order (random's sequence depends on it).
  virtual double rate(const RatedView& v, const Weights& w) = 0;
  // lambda_dp for a wide search given the configured one (explore: 0).
  virtual double wide_lambda_dp(double configured) const { return configured; }
  // Whether a goal scored `beyond` whose way crosses unseen floor is worth a look first rather than
  // the best goal with a seen way, scored `reachable`: by default when both are positive and
  // beyond > gain * reachable (the oracle: when beyond is nearer the target by 0.5 m or more).
  virtual bool worth_looking_first(double beyond, double reachable, double gain) const {
    return reachable > 0 && beyond > gain * reachable;
  }
  // The position to look at first, without a detection (oracle: the true one).
  virtual std::optional<Eigen::Vector3d> known_target() const { return std::nullopt; }
  // Whether the wide search adds views aimed at the belief's most probable places to the
  // visibility map's candidates (ours; explore has no DP to aim with, the baselines none).
  virtual bool aims_at_places() const { return false; }
  // Whether the wide search takes the first view of the best order over a few good places
  // (tour.hpp) rather than the best score alone (ours and explore), and a view's gain for that
  // order: what the score divides by the cost.
  virtual bool orders_places() const { return false; }
  virtual double gain(const RatedView&, const Weights&) const { return 0; }
  // The part of gain that is the chance of detecting the target (ours: lambda_dp DP; 0 for a
  // strategy that does not rate by DP): a view worth mostly that is worth taking although it
  // reveals little (Mission::next_goal).
  virtual double detection_gain(const RatedView&, const Weights&) const { return 0; }
};

// The strategies by name, ours first.
const std::vector<std::string>& strategy_names();
// Throws std::invalid_argument naming the known ones for an unknown name, and for "oracle"
// without a finite target.
std::unique_ptr<Strategy> make_strategy(const std::string& name, const StrategyParams& params = {});

}  // namespace vsearch::planning
