// Navigation on the 2D projection of the map (paper §III-F, Fig. 5): the obstacle grid inflated
// for the robot's footprint, the navigation function NF (wavefront propagation of the Chamfer
// distance from the robot's cell), A* for the footprint, and the motion cost MC.
//
// Cells: a position (x, y) is in cell (floor(x / res) - lround(origin_x / res), same in y), the
// voxel-column (OctoMap key) rule of the reachable area; a cell's centre is origin + (i + 0.5) res.
// Moves (NF and A* alike): 8-connected over unblocked cells; a diagonal move only when both
// orthogonal cells it passes are unblocked too (no corner cutting).
// Metrics:
// - NF: the 3-4 Chamfer distance scaled to metres, orthogonal step res, diagonal step res * 4/3,
//   computed exactly (integer weights 3 / 4, Dijkstra with a bucket queue): NF is the length of
//   the shortest allowed path under those weights, k * res / 3 for an integer k.
// - A*: Euclidean steps, res and res * sqrt(2); its length L to a goal is the shortest under
//   those weights, so NF(goal) <= L <= (3 sqrt(2) / 4) NF(goal) (about 1.061 NF): the 3-4 mask
//   underestimates a diagonal by 5.7 %, never overestimates.
// Inconsistent input (Grid2D.cells or the blocked mask not width * height long) throws
// std::invalid_argument; an empty grid gives empty results.
#pragma once

#include "vsearch/core/geometry.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/world_model/projection.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::navigation {

struct FootprintParams {
  double half_length = 0.30;  // metres: half the walking bounding box along the body's x
  double half_width = 0.25;   // ... and y
  double safety_margin = 0.10;
  bool unknown_blocked = false;  // unknown cells are not walkable (else only occupied ones block)
  double free_radius = 0.35;     // cells this near the robot are free (it stands there)
};

// The robot's walking footprint and margin from its description, walking on known floor and on
// the unknown floor within free_radius (unknown_blocked): what the planner's NF and the
// gateway's A* plan with.
FootprintParams walking_footprint(const core::RobotDescription& robot, double free_radius);

// Cells the robot's centre may not enter: within the footprint's circumscribed radius + margin
// of an obstacle cell (the bounding box turns while walking). 1 = blocked, per cell of the grid.
// Exactly: r = hypot(half_length, half_width) + safety_margin; obstacle cells are the occupied
// ones; a cell is blocked when it is an obstacle, or unknown with unknown_blocked (not walkable,
// but not inflated either: the reachable area's rule), or its centre is nearer than r to the
// nearest obstacle cell's edge, taken as the Euclidean
// centre-to-centre distance (OpenCV's exact distance transform) minus half a cell (exact along
// rows and columns; along a diagonal it overstates the clearance by at most 0.21 cell).
// Free disc (the robot stands there; its camera cannot see under its own body): unknown cells
// whose centre is within free_radius of the robot's cell's centre are walkable, occupied
// cells within hypot(half_length, half_width) are no obstacles (the robot itself or sensor
// artefacts: a real obstacle there would touch the robot already, which the driver reports as a
// collision); the robot's own cell is never blocked; and a cell of the disc is
// open when it is no nearer to the nearest obstacle than the robot's own cell, so a robot that
// stands too near an obstacle may step away (or along), never nearer. The robot's own cell is
// free even when the map says occupied: the robot stands there, so it is an artefact (a view
// straight down, a stereo mismatch), as reachable_area takes it. Outside the grid there is no
// free disc.
std::vector<std::uint8_t> inflate(const world::Grid2D& grid, const FootprintParams& fp, double robot_x,
                                  double robot_y);

// Contacts (points where the body touched the world, from the driver) are obstacles the map may
// not show (a table's edge in the blind zone): cells whose centre is nearer than radius to a
// contact are blocked, except those no nearer to it than the robot itself (it may step away,
// never nearer) and the robot's own cell.
void block_contacts(const world::Grid2D& grid, std::vector<std::uint8_t>& blocked,
                    const std::vector<Eigen::Vector2d>& contacts, double radius, double robot_x, double robot_y);

// The mask the planner and the gateway walk on, from the robot at (x, y): inflate() with
// walking_footprint(robot, free_radius), unseen floor walkable or not, then the contacts blocked
// (block_contacts, the footprint's radius and margin).
std::vector<std::uint8_t> walk_mask(const world::Grid2D& grid, const core::RobotDescription& robot, double free_radius,
                                    bool unseen_walkable, const std::vector<Eigen::Vector2d>& contacts, double x,
                                    double y);

// NF: the 3-4 Chamfer distance (metres; orthogonal step res, diagonal step res * 4/3, see the
// top of this file) from the robot's cell through unblocked cells; +inf where unreachable.
// The robot outside the grid (or at a non-finite position) or on a blocked cell: +inf
// everywhere (inflate() keeps the robot's cell free).
struct NavigationFunction {
  int width = 0, height = 0;
  double resolution = 0.0, origin_x = 0.0, origin_y = 0.0;  // as the Grid2D
  std::vector<float> distance;                              // row-major, +inf = unreachable
  float at(double x, double y) const;  // the value of (x, y)'s cell; +inf outside the grid
};
NavigationFunction navigation_function(const world::Grid2D& grid, const std::vector<std::uint8_t>& blocked,
                                       double robot_x, double robot_y);

struct Path {
  std::vector<Eigen::Vector2d> points;  // cell centres from start to goal (metres)
  double length = 0.0;                  // metres
};
// A* over unblocked cells (8-connected, no corner cutting past blocked cells; steps res and
// res * sqrt(2), octile heuristic, so the path is a shortest one); nullopt if the start or the
// goal cell is outside the grid or blocked, or no path joins them. Start = goal: one point,
// length 0.
std::optional<Path> astar(const world::Grid2D& grid, const std::vector<std::uint8_t>& blocked, double from_x,
                          double from_y, double to_x, double to_y);
// The points a walk follows along an A* path from `from` to `to`: the path's cell centres with the
// first and the last replaced by the exact start and goal (a first step to the centre of the
// body's own cell could sweep a cell beside the body that no glance sees). A one-point path (start
// and goal in one cell) stays as it is.
std::vector<Eigen::Vector2d> walk_points(const Path& path, const Eigen::Vector2d& from,
                                         const Eigen::Vector2d& to);

// What the body's box covers along a motion, in the robot's map: the poses (x, y, yaw: the
// samples of a time-parametrised motion, as the simulator checks them), each body box (half_length
// along the yaw, half_width across) grown by margin. A cell counts as covered when the grown box
// meets its square. Cells covered so (the grown box) at the poses of `clear` (where the body
// stands now, where it has walked) are free whatever the map says: the body was there. The motion
// is clear when it covers only free cells (kFree, kSeen); else the check lists the covered cells that are not
// (each once, in the order the motion first covers them, at most 4096) and counts them.
struct SweptCheck {
  struct Cell {
    std::size_t pose = 0;  // index of the first pose that covers it
    Eigen::Vector2d centre{0, 0};
    world::Cell2D state = world::Cell2D::kUnknown;
  };
  bool clear = true;
  std::vector<Cell> cells;
  std::size_t unknown_cells = 0, occupied_cells = 0;
};
struct BodyBox {
  double half_length = 0.30, half_width = 0.25, margin = 0.0;
};
SweptCheck check_swept(const world::Grid2D& grid, const std::vector<Eigen::Vector3d>& poses, const BodyBox& body,
                       const std::vector<Eigen::Vector3d>& clear);

// Whether a map of this resolution can show the body's way clear: up to 0.1 m. Coarser (0.2 m
// outdoor maps) a cell is a third of the body wide and the voxel above the floor holds the
// floor's own surface steps: the gateway walks such maps as before the check (unseen floor near
// the body walkable, contacts as obstacles) and the planner looks first with views.
inline bool way_checkable(double resolution) { return resolution <= 0.1 + 1e-9; }

struct MotionWeights {
  double alpha_nf = 1.0;  // all >= 0
  double alpha_p = 0.0;
  double alpha_t = 0.0;
  double nf_unit = 1.0;   // metres per unit of NF in MC: 1 = metres; the map resolution = grid
                          // cells, the paper's wavefront steps (its lambda_MC values assume them)
};
// MC = alpha_nf NF(x, y) / nf_unit + sqrt(alpha_p dpan^2 + alpha_t dtilt^2) (paper eq. 5), with NF taken
// at (to.x, to.y) (nf was computed from `from`'s position), dpan = wrap_angle(to.pan - from.pan)
// (radians, in (-pi, pi]) and dtilt = to.tilt - from.tilt. NF = +inf (unreachable) gives +inf,
// whatever alpha_nf.
double motion_cost(const NavigationFunction& nf, const core::SensorConfiguration& from,
                   const core::SensorConfiguration& to, const MotionWeights& w);

}  // namespace vsearch::navigation
