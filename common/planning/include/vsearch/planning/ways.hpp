// Where the body can go in one decision, on the planner's 2D map (navigation.hpp): the Ways of
// the mission (mission.hpp) on two masks of the grid, `walk` (where the body may go: the walk of
// the decision) and `open` (unseen floor walkable too: the way a look first looks along).
// Walks are A* on walk, from where the robot stands to the exact goal (navigation::walk_points,
// as the gateway walks them):
// - path_to: the walk to the goal;
// - look_first: the way to the goal on open, the last point of it the body reaches on walk, the
//   view from there along the way look_ahead_m on, tilted look_first_tilt_deg, one field of view
//   higher while the view was taken already (three tilts at most), with the walk there;
// - view_of: ring_views of the position, the preferred ring first and there the nearest walk on
//   walk (NF plus half the distance to the position: nearer it a little better);
// - look_around: from where the robot stands, tilted as the initial view, at -45 degrees and as a
//   look first, 8 pans (views.hpp: look_around_views).
#pragma once

#include "vsearch/core/robot_description.hpp"
#include "vsearch/navigation/navigation.hpp"
#include "vsearch/planning/mission.hpp"

#include <cstdint>
#include <vector>

namespace vsearch::planning {

struct WaysParams {
  core::RobotDescription robot;  // the head's tilt limits, the camera's vertical field of view
  double look_ahead_m = 1.0;
  double look_first_tilt_deg = -60;
  double initial_tilt_deg = -20;
};

class GridWays : public Ways {
 public:
  // here: where the robot stands and looks (pan in the world frame); z_head: its visual plane.
  // grid, walk and open must outlive this.
  GridWays(const world::Grid2D& grid, const std::vector<std::uint8_t>& walk,
           const std::vector<std::uint8_t>& open, const core::SensorConfiguration& here, double z_head,
           const WaysParams& params);
  std::optional<std::vector<Eigen::Vector2d>> path_to(const core::SensorConfiguration& goal) override;
  std::optional<Walk> look_first(const core::SensorConfiguration& goal, const Fresh& fresh) override;
  std::optional<Walk> view_of(const Eigen::Vector3d& position, const Fresh& fresh) override;
  std::optional<core::SensorConfiguration> look_around(const Fresh& fresh) override;

 private:
  const navigation::NavigationFunction& walk_nf();  // NF on walk from the robot, computed once
  const world::Grid2D& grid_;
  const std::vector<std::uint8_t>& walk_;
  const std::vector<std::uint8_t>& open_;
  core::SensorConfiguration here_;
  double z_head_;
  WaysParams params_;
  navigation::NavigationFunction walk_nf_;
};

}  // namespace vsearch::planning
