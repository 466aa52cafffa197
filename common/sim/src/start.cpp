// The robot's start (see start.hpp): blocked columns relative to the ground model, a summed-area
// table for the body's square, the largest connected set of cells where it fits, its innermost cell.
#include "vsearch/sim/start.hpp"

#include "vsearch/world_model/ground.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace vsearch::sim {

std::optional<Contact> body_contact(const Scene& scene, const core::RobotDescription& robot, double x, double y,
                                    double yaw, double body_z_min) {
  // (A micrometre above: floors are float voxel centres, a body starting on a voxel's top face
  // must not meet it by rounding.)
  const double floor = scene.floor_under(x, y, robot.footprint_radius());
  return body_collision(scene, x, y, yaw, robot.half_length, robot.half_width,
                        floor + std::max(body_z_min, robot.step_max) + 1e-6, floor + robot.body_height);
}

StartChoice choose_start(const Scene& scene, const core::RobotDescription& robot, double body_z_min) {
  StartChoice out;
  out.start = scene.robot_start();
  if (!scene.octree()) return out;
  using Kind = world::GroundModel::Kind;
  const octomap::OcTree& tree = *scene.octree();
  const world::GroundModel& g = *scene.ground();
  const int nx = g.nx(), ny = g.ny();
  const double res = g.resolution();
  const std::size_t n = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  // Blocked columns: an occupied voxel in the body's band above the column's floor, or a step.
  std::vector<std::uint8_t> blocked(n, 0);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const Kind k = g.kind(x, y);
      if (k == Kind::kStep || g.region(x, y) != 0) blocked[g.index(x, y)] = 1;
    }
  const double lo_z = scene.bounds_min().z(), hi_z = scene.bounds_max().z();
  const octomap::OcTreeKey klo = tree.coordToKey(scene.bounds_min().x(), scene.bounds_min().y(), lo_z);
  const octomap::OcTreeKey khi = tree.coordToKey(scene.bounds_max().x(), scene.bounds_max().y(), hi_z);
  double free_voxels = 0.0, occupied_voxels = 0.0;
  for (auto it = tree.begin_leafs_bbx(klo, khi), end = tree.end_leafs_bbx(); it != end; ++it) {
    const double volume = std::pow(it.getSize() / res, 3.0);
    if (!tree.isNodeOccupied(*it)) {
      free_voxels += volume;
      continue;
    }
    occupied_voxels += volume;
    const double h = 0.5 * it.getSize();
    for (double u = it.getX() - h + 0.5 * res; u < it.getX() + h; u += res)
      for (double v = it.getY() - h + 0.5 * res; v < it.getY() + h; v += res) {
        int ix, iy;
        if (!g.cell_of(u, v, ix, iy)) continue;
        const double f = g.height(ix, iy);
        if (!std::isfinite(f)) continue;
        // A thousandth of a voxel of tolerance: floors are float voxel centres, and a map moved by
        // whole voxels must give the same start.
        const double tol = 1e-3 * res;
        if (it.getZ() + h > f + std::max(body_z_min, robot.step_max) + tol && it.getZ() - h < f + robot.body_height - tol)
          blocked[g.index(ix, iy)] = 1;
      }
  }
  // Mapped: known free above the floor (a scan's inside, not the unmapped world around it), in a
  // tree that holds free space (as ground.hpp: at least a tenth of its occupied voxels).
  const bool has_free = free_voxels >= 0.1 * occupied_voxels;
  std::vector<std::uint8_t> fits(n, 0);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const std::size_t i = g.index(x, y);
      const Kind k = g.kind(x, y);
      if (blocked[i] || (k != Kind::kFloor && k != Kind::kInferred)) continue;
      if (g.height(x, y) + robot.body_height > hi_z) continue;  // the body inside the map's box
      if (has_free) {
        int known = 0;
        const double cx = g.origin_x() + (x + 0.5) * res, cy = g.origin_y() + (y + 0.5) * res;
        for (const double dz : {0.5, 1.0, 1.4}) {
          const octomap::OcTreeNode* node = tree.search(cx, cy, g.height(x, y) + dz);
          if (node && !tree.isNodeOccupied(node)) ++known;
        }
        if (known < 2) continue;
      } else if (k != Kind::kFloor) {
        continue;
      }
      fits[i] = 1;
    }
  // The body's square: no blocked or unfit column within r (a summed-area table of "not fits").
  const int r = static_cast<int>(std::ceil((robot.footprint_radius() + robot.safety_margin) / res));
  std::vector<std::uint32_t> sat((nx + 1) * static_cast<std::size_t>(ny + 1), 0);
  auto at = [&](int x, int y) -> std::uint32_t& { return sat[static_cast<std::size_t>(y) * (nx + 1) + x]; };
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      at(x + 1, y + 1) = (fits[g.index(x, y)] ? 0u : 1u) + at(x, y + 1) + at(x + 1, y) - at(x, y);
  std::vector<std::uint8_t> ok(n, 0);
  for (int y = r; y + r < ny; ++y)
    for (int x = r; x + r < nx; ++x) {
      const std::uint32_t bad = at(x + r + 1, y + r + 1) - at(x - r, y + r + 1) - at(x + r + 1, y - r) + at(x - r, y - r);
      ok[g.index(x, y)] = bad == 0;
    }
  // The largest 8-connected set.
  std::vector<std::int32_t> comp(n, -1);
  std::vector<std::uint32_t> queue;
  std::size_t best_size = 0;
  int best = -1, id = 0;
  for (std::size_t s = 0; s < n; ++s) {
    if (!ok[s] || comp[s] >= 0) continue;
    queue.assign(1, static_cast<std::uint32_t>(s));
    comp[s] = id;
    for (std::size_t h = 0; h < queue.size(); ++h) {
      const int cx = static_cast<int>(queue[h] % nx), cy = static_cast<int>(queue[h] / nx);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
          const std::size_t i = g.index(x, y);
          if (!ok[i] || comp[i] >= 0) continue;
          comp[i] = id;
          queue.push_back(static_cast<std::uint32_t>(i));
        }
    }
    if (queue.size() > best_size) {
      best_size = queue.size();
      best = id;
    }
    ++id;
  }
  if (best < 0)
    throw std::runtime_error("'" + scene.name() + "': no place where the robot's body (" +
                             std::to_string(2 * (robot.footprint_radius() + robot.safety_margin)) + " m square, " +
                             std::to_string(robot.body_height) + " m high) fits on the floor the map shows");
  // Its innermost cell: distance (in cells, 8-connected steps) to the set's edge, capped at 1 m.
  const int cap = std::max(1, static_cast<int>(std::lround(1.0 / res)));
  std::vector<int> dist(n, -1);
  queue.clear();
  double sx = 0, sy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (comp[i] != best) continue;
    sx += static_cast<double>(i % nx);
    sy += static_cast<double>(i / nx);
    const int x = static_cast<int>(i % nx), y = static_cast<int>(i / nx);
    bool edge = false;
    for (int dy = -1; dy <= 1 && !edge; ++dy)
      for (int dx = -1; dx <= 1 && !edge; ++dx) {
        const int a = x + dx, b = y + dy;
        edge = a < 0 || b < 0 || a >= nx || b >= ny || comp[g.index(a, b)] != best;
      }
    if (edge) {
      dist[i] = 0;
      queue.push_back(static_cast<std::uint32_t>(i));
    }
  }
  for (std::size_t h = 0; h < queue.size(); ++h) {
    const int cx = static_cast<int>(queue[h] % nx), cy = static_cast<int>(queue[h] / nx);
    const int d = dist[queue[h]];
    if (d >= cap) continue;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
        const std::size_t i = g.index(x, y);
        if (comp[i] != best || dist[i] >= 0) continue;
        dist[i] = d + 1;
        queue.push_back(static_cast<std::uint32_t>(i));
      }
  }
  sx /= static_cast<double>(best_size);
  sy /= static_cast<double>(best_size);
  std::size_t pick = n;
  int pick_d = -1;
  double pick_c = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (comp[i] != best) continue;
    const int d = dist[i] < 0 ? cap : std::min(dist[i], cap);
    const double c = std::hypot(static_cast<double>(i % nx) - sx, static_cast<double>(i / nx) - sy);
    if (d > pick_d || (d == pick_d && c < pick_c)) {
      pick = i;
      pick_d = d;
      pick_c = c;
    }
  }
  out.start = {g.origin_x() + (static_cast<double>(pick % nx) + 0.5) * res,
               g.origin_y() + (static_cast<double>(pick / nx) + 0.5) * res, 0.0};
  out.floor_cells = best_size;
  out.clearance = pick_d * res;
  return out;
}

}  // namespace vsearch::sim
