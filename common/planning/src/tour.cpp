// The wide search's order over the places worth a view (see tour.hpp).
#include "vsearch/planning/tour.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace vsearch::planning {
namespace {

double cost_of(const std::vector<std::size_t>& order, const std::vector<double>& gain,
               const std::vector<double>& from_robot, const std::vector<std::vector<double>>& between,
               double view_cost_m) {
  double c = 0, sum = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    c += view_cost_m + (k == 0 ? from_robot[order[k]] : between[order[k - 1]][order[k]]);
    sum += gain[order[k]] * c;
  }
  return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
}

}  // namespace

Tour order_stops(const std::vector<double>& gain, const std::vector<double>& from_robot,
                 const std::vector<std::vector<double>>& between, double view_cost_m) {
  const std::size_t n = gain.size();
  if (from_robot.size() != n || between.size() != n)
    throw std::invalid_argument("order_stops: " + std::to_string(n) + " gains, " +
                                std::to_string(from_robot.size()) + " distances from the robot, " +
                                std::to_string(between.size()) + " rows between");
  for (const auto& row : between)
    if (row.size() != n)
      throw std::invalid_argument("order_stops: a row of distances between stops is not " +
                                  std::to_string(n) + " long");
  if (n > kMaxStops)
    throw std::invalid_argument("order_stops: " + std::to_string(n) + " stops, at most " +
                                std::to_string(kMaxStops));
  for (double g : gain)
    if (!(g >= 0)) throw std::invalid_argument("order_stops: a gain is negative or not a number");
  if (!(view_cost_m > 0)) throw std::invalid_argument("order_stops: view_cost_m must be > 0");
  Tour t;
  if (n == 0) return t;
  // Greedy: from where the robot is, the best gain per cost, in turn.
  std::vector<bool> taken(n, false);
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t best = n;
    double best_ratio = -1;
    for (std::size_t i = 0; i < n; ++i) {
      if (taken[i]) continue;
      const double d = k == 0 ? from_robot[i] : between[t.order.back()][i];
      const double ratio = gain[i] / (view_cost_m + d);
      if (ratio > best_ratio) best = i, best_ratio = ratio;
    }
    if (best == n)
      best = static_cast<std::size_t>(std::find(taken.begin(), taken.end(), false) - taken.begin());
    taken[best] = true;
    t.order.push_back(best);
  }
  t.greedy_cost = cost_of(t.order, gain, from_robot, between, view_cost_m);
  t.cost = t.greedy_cost;
  // Exactly: every order (at most 7! = 5040).
  std::vector<std::size_t> p(n);
  std::iota(p.begin(), p.end(), 0);
  do {
    const double c = cost_of(p, gain, from_robot, between, view_cost_m);
    if (c < t.cost && (!std::isfinite(t.cost) || c < t.cost - 1e-12 * t.cost)) t.cost = c, t.order = p;
  } while (std::next_permutation(p.begin(), p.end()));
  return t;
}

std::vector<std::size_t> tour_stops(const std::vector<Option>& options, double spacing_m,
                                    std::size_t max_stops, double min_fraction) {
  std::vector<std::size_t> stops;
  if (options.empty() || max_stops == 0 || !(options.front().rf > 0)) return stops;
  const double floor_rf = min_fraction * options.front().rf;
  for (std::size_t i = 0; i < options.size() && stops.size() < std::min(max_stops, kMaxStops); ++i) {
    const auto& v = options[i].view;
    if (!(options[i].rf >= floor_rf) || !std::isfinite(v.x) || !std::isfinite(v.y)) continue;
    bool apart = true;
    for (std::size_t s : stops)
      if (std::hypot(v.x - options[s].view.x, v.y - options[s].view.y) < spacing_m) apart = false;
    if (apart) stops.push_back(i);
  }
  return stops;
}

}  // namespace vsearch::planning
