// The wide search's order over the places worth a view (issue 13, item 5; as FUEL orders its
// frontiers globally): the next view is the first of the best order over a few distinct good
// views, not only the best ratio of gain to cost from here, so that two places near each other
// are taken together and the robot does not walk back and forth.
//
// The order minimises the expected cost of finding the object over the stops, sum_i g_i C_i (g_i
// a stop's gain: the chance of detecting the object there, and what it makes visible; C_i the
// cost when stop i is taken: the metres walked to it plus view_cost_m for it and every stop
// before it). With one stop it is the wide search's own rule (the gain per unit of motion,
// strategy.hpp: g / (1 + NF / view_cost_m)); with travel between stops it is the travelling
// repairman's problem, solved exactly for the few stops taken (at most kMaxStops).
#pragma once

#include "vsearch/planning/mission.hpp"

#include <cstddef>
#include <vector>

namespace vsearch::planning {

constexpr std::size_t kMaxStops = 7;

struct Tour {
  std::vector<std::size_t> order;  // into the stops
  double cost = 0;                 // sum_i g_i C_i of the order
  double greedy_cost = 0;          // the same of the order by gain per cost from each stop in turn
};

// from_robot[i]: metres of walk from the robot to stop i; between[i][j]: from stop i to stop j
// (+inf: no way, such an order is not taken). Throws std::invalid_argument for sizes that do not
// agree, more than kMaxStops stops, a negative or NaN gain or a view_cost_m <= 0.
Tour order_stops(const std::vector<double>& gain, const std::vector<double>& from_robot,
                 const std::vector<std::vector<double>>& between, double view_cost_m);

// The stops among options sorted best first (rf): the best, then each next one at least
// spacing_m from those taken and rated at least min_fraction of the best's rf, at most max_stops.
// Returns indices into options.
std::vector<std::size_t> tour_stops(const std::vector<Option>& options, double spacing_m,
                                    std::size_t max_stops, double min_fraction);

}  // namespace vsearch::planning
