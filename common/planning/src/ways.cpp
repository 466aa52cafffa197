// The mission's ways on the planner's 2D map (see ways.hpp).
#include "vsearch/planning/ways.hpp"

#include <algorithm>
#include <cmath>

namespace vsearch::planning {

GridWays::GridWays(const world::Grid2D& grid, const std::vector<std::uint8_t>& walk,
                   const std::vector<std::uint8_t>& open, const core::SensorConfiguration& here,
                   double z_head, const WaysParams& params)
    : grid_(grid), walk_(walk), open_(open), here_(here), z_head_(z_head), params_(params) {}

const navigation::NavigationFunction& GridWays::walk_nf() {
  if (walk_nf_.distance.empty()) walk_nf_ = navigation::navigation_function(grid_, walk_, here_.x, here_.y);
  return walk_nf_;
}

std::optional<std::vector<Eigen::Vector2d>> GridWays::path_to(const core::SensorConfiguration& goal) {
  if (walk_.size() != grid_.cells.size()) return std::nullopt;
  const auto path = navigation::astar(grid_, walk_, here_.x, here_.y, goal.x, goal.y);
  if (!path) return std::nullopt;
  return navigation::walk_points(*path, {here_.x, here_.y}, {goal.x, goal.y});
}

std::optional<Walk> GridWays::look_first(const core::SensorConfiguration& goal, const Fresh& fresh) {
  if (open_.size() != grid_.cells.size() || walk_.size() != grid_.cells.size()) return std::nullopt;
  const auto way = navigation::astar(grid_, open_, here_.x, here_.y, goal.x, goal.y);
  if (!way || way->points.size() < 2) return std::nullopt;
  const auto& nf = walk_nf();
  // The last point of the way the body can reach on walk.
  std::size_t last = 0;
  while (last + 1 < way->points.size() &&
         std::isfinite(nf.at(way->points[last + 1].x(), way->points[last + 1].y())))
    ++last;
  if (last + 1 >= way->points.size())
    return std::nullopt;  // all of it walkable: A* failed for another reason
  const Eigen::Vector2d from = way->points[last];
  // Look along the way ahead, look_ahead_m on (or to the goal).
  std::size_t k = last;
  while (k + 1 < way->points.size() && (way->points[k + 1] - from).norm() <= params_.look_ahead_m) ++k;
  const Eigen::Vector2d to = way->points[std::max(k, last + 1)];
  Walk out;
  // Near the body one look sees only a slice of each column: the next look goes one field of view
  // higher, until the columns ahead are seen (or three looks were taken there).
  const double pan = std::atan2(to.y() - from.y(), to.x() - from.x());
  for (int i = 0; i < 3; ++i) {
    const double tilt = std::clamp(params_.look_first_tilt_deg * M_PI / 180.0 + i * params_.robot.vfov,
                                   params_.robot.tilt_min, params_.robot.tilt_max);
    out.view = {from.x(), from.y(), pan, tilt};
    if (fresh(out.view)) break;
  }
  const auto walk = navigation::astar(grid_, walk_, here_.x, here_.y, from.x(), from.y());
  if (!walk) return std::nullopt;
  out.path = navigation::walk_points(*walk, {here_.x, here_.y}, from);
  return out;
}

std::optional<Walk> GridWays::view_of(const Eigen::Vector3d& position, const Fresh& fresh) {
  if (walk_.size() != grid_.cells.size()) return std::nullopt;
  const auto& nf = walk_nf();
  const RingView* best = nullptr;
  double best_cost = 0;
  const auto rings = ring_views(position, z_head_, params_.robot.tilt_min, params_.robot.tilt_max);
  for (const auto& r : rings) {
    if (best && r.ring != best->ring) break;  // the preferred distance first
    const float d = nf.at(r.view.x, r.view.y);
    if (!std::isfinite(d) || !fresh(r.view)) continue;
    const double cost = d + 0.5 * r.distance;  // nearer the position a little better
    if (!best || cost < best_cost) {
      best = &r;
      best_cost = cost;
    }
  }
  if (!best) return std::nullopt;
  const auto walk = navigation::astar(grid_, walk_, here_.x, here_.y, best->view.x, best->view.y);
  if (!walk) return std::nullopt;
  return Walk{best->view, navigation::walk_points(*walk, {here_.x, here_.y}, {best->view.x, best->view.y})};
}

std::optional<core::SensorConfiguration> GridWays::look_around(const Fresh& fresh) {
  std::vector<double> tilts;
  for (double deg : {params_.initial_tilt_deg, -45.0, params_.look_first_tilt_deg})
    tilts.push_back(std::clamp(deg * M_PI / 180.0, params_.robot.tilt_min, params_.robot.tilt_max));
  const core::SensorConfiguration here{here_.x, here_.y, here_.pan, 0};
  for (const auto& v : look_around_views(here, tilts))
    if (fresh(v)) return v;
  return std::nullopt;
}

}  // namespace vsearch::planning
