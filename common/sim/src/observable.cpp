// The observable part of the truth (see observable.hpp): reachable area by an inflated
// obstacle grid and a flood fill, then rays from a lattice of sensor positions marked into a
// dense voxel bitset, turned into an OcTree at the end.
#include "vsearch/sim/observable.hpp"

#include "vsearch/world_model/ground.hpp"
#include "vsearch/world_model/projection.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace vsearch::sim {
namespace {

constexpr int kMaxVal = 1 << 15;  // octomap's tree_max_val: key = voxel index + kMaxVal
constexpr double kDeg = M_PI / 180.0;

// Voxels inside the bounds: integer voxel indices (floor(coord / resolution)) lo..hi per axis,
// those whose centres are in [bounds_min, bounds_max].
struct Grid {
  double res = 0.05;
  std::array<int, 3> lo{0, 0, 0};
  std::array<int, 3> n{0, 0, 0};
  bool empty() const { return n[0] <= 0 || n[1] <= 0 || n[2] <= 0; }
  double centre(int axis, int i) const { return (lo[static_cast<std::size_t>(axis)] + i + 0.5) * res; }
};

Grid make_grid(const Scene& scene, double res) {
  Grid g;
  g.res = res;
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::size_t>(a);
    const double lo = std::ceil(scene.bounds_min()[a] / res - 0.5);
    const double hi = std::floor(scene.bounds_max()[a] / res - 0.5);
    if (lo < -kMaxVal || hi > kMaxVal - 1) {
      throw std::invalid_argument(
          "observable_voxels: scene bounds too large for an OcTree at this resolution");
    }
    g.lo[k] = static_cast<int>(lo);
    g.n[k] = std::max(0, static_cast<int>(hi - lo) + 1);
  }
  return g;
}

// The 2D grid of voxel columns: blocked cells (within `reach` of an obstacle of the column).
class CellGrid {
 public:
  CellGrid(const Grid& g, double reach) : g_(g), reach_(reach), blocked_(cells(), 0) {}
  std::size_t cells() const { return static_cast<std::size_t>(g_.n[0]) * static_cast<std::size_t>(g_.n[1]); }
  std::size_t index(int i, int k) const { return static_cast<std::size_t>(i) * g_.n[1] + k; }
  bool blocked(int i, int k) const { return blocked_[index(i, k)] != 0; }

  // Blocks the cells whose centres are within reach of the rectangle (centre, yaw, half
  // extents) or, when circle, of the circle of radius hx about the centre.
  void block(double cx, double cy, double yaw, double hx, double hy, bool circle) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double ex = circle ? hx : hx * std::abs(c) + hy * std::abs(s);
    const double ey = circle ? hx : hx * std::abs(s) + hy * std::abs(c);
    int i0, i1, k0, k1;
    range(0, cx - ex - reach_, cx + ex + reach_, i0, i1);
    range(1, cy - ey - reach_, cy + ey + reach_, k0, k1);
    const double r2 = reach_ * reach_;
    for (int i = i0; i <= i1; ++i) {
      const double rx = g_.centre(0, i) - cx;
      for (int k = k0; k <= k1; ++k) {
        const double ry = g_.centre(1, k) - cy;
        double d2;
        if (circle) {
          const double d = std::max(0.0, std::hypot(rx, ry) - hx);
          d2 = d * d;
        } else {
          const double dx = std::max(0.0, std::abs(c * rx + s * ry) - hx);
          const double dy = std::max(0.0, std::abs(-s * rx + c * ry) - hy);
          d2 = dx * dx + dy * dy;
        }
        if (d2 <= r2) blocked_[index(i, k)] = 1;
      }
    }
  }

  // The cell range (clamped to the grid) whose centres are in [x0, x1] along axis.
  void range(int axis, double x0, double x1, int& i0, int& i1) const {
    const auto a = static_cast<std::size_t>(axis);
    const double lo = std::ceil(x0 / g_.res - 0.5) - g_.lo[a];
    const double hi = std::floor(x1 / g_.res - 0.5) - g_.lo[a];
    i0 = static_cast<int>(std::max(lo, 0.0));
    i1 = static_cast<int>(std::min(hi, static_cast<double>(g_.n[a] - 1)));
  }

 private:
  const Grid& g_;
  double reach_;
  std::vector<std::uint8_t> blocked_;
};

// Solids meeting [z_lo, z_hi] above the floor under their centre (Scene::floor_at).
void block_solids(const Scene& scene, double z_lo, double z_hi, CellGrid& grid) {
  for (const Solid& s : scene.solids()) {
    const double floor = scene.floor_at(s.center.x(), s.center.y());
    if (s.center.z() + s.half_size.z() < floor + z_lo || s.center.z() - s.half_size.z() > floor + z_hi) continue;
    grid.block(s.center.x(), s.center.y(), s.yaw, s.half_size.x(), s.half_size.y(),
               s.kind == Solid::Kind::kCylinder);
  }
}

// Occupied leaves of a .bt truth meeting the column: their cells (those whose centres the leaf's
// footprint covers, or the one under a leaf smaller than a cell) are obstacles, each blocking
// as a cell-sized square.
void block_voxels(const Scene& scene, const Grid& g, double z_lo, double z_hi, CellGrid& grid) {
  const octomap::OcTree& tree = *scene.octree();
  std::vector<std::uint8_t> obstacle(grid.cells(), 0);
  const double eps = 1e-3 * tree.getResolution();  // floors are float voxel centres (as start.cpp)
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!(it->getOccupancy() > 0.5)) continue;
    const double h = 0.5 * it.getSize();
    const double z = it.getZ() - scene.floor_at(it.getX(), it.getY());  // above the floor under it
    if (z + h <= z_lo + eps || z - h >= z_hi - eps) continue;
    int i0, i1, k0, k1;
    grid.range(0, it.getX() - h, it.getX() + h, i0, i1);
    grid.range(1, it.getY() - h, it.getY() + h, k0, k1);
    if (i0 > i1 || k0 > k1) {  // smaller than a cell: the cell under its centre, if in the grid
      const int i = static_cast<int>(std::floor(it.getX() / g.res)) - g.lo[0];
      const int k = static_cast<int>(std::floor(it.getY() / g.res)) - g.lo[1];
      if (i < 0 || k < 0 || i >= g.n[0] || k >= g.n[1]) continue;
      i0 = i1 = i;
      k0 = k1 = k;
    }
    for (int i = i0; i <= i1; ++i) {
      for (int k = k0; k <= k1; ++k) obstacle[grid.index(i, k)] = 1;
    }
  }
  for (int i = 0; i < g.n[0]; ++i) {
    for (int k = 0; k < g.n[1]; ++k) {
      if (obstacle[grid.index(i, k)])
        grid.block(g.centre(0, i), g.centre(1, k), 0.0, 0.5 * g.res, 0.5 * g.res, false);
    }
  }
}

// The free cell nearest to (si, sk) within radius metres, if any.
std::optional<std::pair<int, int>> nearest_free(const Grid& g, const CellGrid& grid, int si, int sk,
                                                double radius) {
  if (!grid.blocked(si, sk)) return std::make_pair(si, sk);
  const int r = static_cast<int>(std::ceil(radius / g.res));
  std::optional<std::pair<int, int>> best;
  int best_d2 = r * r + 1;
  for (int i = std::max(0, si - r); i <= std::min(g.n[0] - 1, si + r); ++i) {
    for (int k = std::max(0, sk - r); k <= std::min(g.n[1] - 1, sk + r); ++k) {
      const int d2 = (i - si) * (i - si) + (k - sk) * (k - sk);
      if (d2 < best_d2 && !grid.blocked(i, k)) {
        best_d2 = d2;
        best = std::make_pair(i, k);
      }
    }
  }
  return best;
}

// 8-connected flood fill of free cells from seed; the start cell (si, sk) counts even when
// blocked.
std::vector<std::uint8_t> flood_fill(const Grid& g, const CellGrid& grid, int si, int sk,
                                     const std::optional<std::pair<int, int>>& seed, std::size_t& count) {
  std::vector<std::uint8_t> reach(grid.cells(), 0);
  reach[grid.index(si, sk)] = 1;
  count = 1;
  std::vector<std::pair<int, int>> stack{{si, sk}};
  if (seed && !reach[grid.index(seed->first, seed->second)]) {
    reach[grid.index(seed->first, seed->second)] = 1;
    ++count;
    stack.push_back(*seed);
  }
  while (!stack.empty()) {
    const auto [i, k] = stack.back();
    stack.pop_back();
    for (int di = -1; di <= 1; ++di) {
      for (int dk = -1; dk <= 1; ++dk) {
        const int a = i + di, b = k + dk;
        if (a < 0 || b < 0 || a >= g.n[0] || b >= g.n[1]) continue;
        const std::size_t idx = grid.index(a, b);
        if (reach[idx] || grid.blocked(a, b)) continue;
        reach[idx] = 1;
        ++count;
        stack.emplace_back(a, b);
      }
    }
  }
  return reach;
}

// Dense voxel bitset over the grid, marked by 3D DDA along rays.
class VoxelMask {
 public:
  explicit VoxelMask(const Grid& g)
      : g_(g),
        stride_{static_cast<std::int64_t>(g.n[1]) * g.n[2], g.n[2], 1},
        bits_((static_cast<std::size_t>(g.n[0]) * g.n[1] * g.n[2] + 63) / 64, 0) {}

  // Marks the voxels the ray o + t d (d unit) enters for t in [0, length].
  void mark_ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double length) {
    const double res = g_.res;
    std::array<int, 3> v{}, step{};
    std::array<double, 3> t_max{}, t_delta{};
    std::int64_t idx = 0;
    for (int a = 0; a < 3; ++a) {
      const auto k = static_cast<std::size_t>(a);
      const int vi = static_cast<int>(std::floor(o[a] / res)) - g_.lo[k];
      if (vi < 0 || vi >= g_.n[k]) return;  // origin outside the bounds
      v[k] = vi;
      idx += vi * stride_[k];
      const double edge = (vi + g_.lo[k]) * res;
      if (d[a] > 0.0) {
        step[k] = 1;
        t_max[k] = (edge + res - o[a]) / d[a];
        t_delta[k] = res / d[a];
      } else if (d[a] < 0.0) {
        step[k] = -1;
        t_max[k] = (edge - o[a]) / d[a];
        t_delta[k] = -res / d[a];
      } else {
        step[k] = 0;
        t_max[k] = std::numeric_limits<double>::infinity();
        t_delta[k] = 0.0;
      }
    }
    set(idx);
    for (;;) {
      std::size_t a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
      if (t_max[a] > length) return;
      v[a] += step[a];
      if (v[a] < 0 || v[a] >= g_.n[a]) return;  // left the (convex) bounds for good
      idx += step[a] * stride_[a];
      t_max[a] += t_delta[a];
      set(idx);
    }
  }

  void merge(const VoxelMask& other) {
    for (std::size_t i = 0; i < bits_.size(); ++i) bits_[i] |= other.bits_[i];
  }

  // Calls f(ix, iy, iz) (voxel indices) for every marked voxel.
  template <typename F>
  void for_each(F f) const {
    std::size_t idx = 0;
    for (int i = 0; i < g_.n[0]; ++i) {
      for (int k = 0; k < g_.n[1]; ++k) {
        for (int m = 0; m < g_.n[2]; ++m, ++idx) {
          if ((bits_[idx >> 6] >> (idx & 63)) & 1u) f(i + g_.lo[0], k + g_.lo[1], m + g_.lo[2]);
        }
      }
    }
  }

 private:
  void set(std::int64_t idx) {
    const auto u = static_cast<std::uint64_t>(idx);
    bits_[u >> 6] |= std::uint64_t{1} << (u & 63);
  }

  const Grid& g_;
  std::array<std::int64_t, 3> stride_;
  std::vector<std::uint64_t> bits_;
};

// Unit ray directions at one position (before its turn about z).
std::vector<Eigen::Vector3d> ray_directions(const core::RobotDescription& robot, double step_deg) {
  const double lo = std::max(-90.0, (robot.tilt_min - 0.5 * robot.vfov) / kDeg);
  const double hi = std::min(90.0, (robot.tilt_max + 0.5 * robot.vfov) / kDeg);
  std::vector<Eigen::Vector3d> dirs;
  if (hi < lo) return dirs;
  const double span = hi - lo;
  const int n_el = span > 0.0 ? static_cast<int>(std::ceil(span / step_deg - 1e-9)) + 1 : 1;
  for (int j = 0; j < n_el; ++j) {
    const double el = (n_el == 1 ? lo : lo + j * span / (n_el - 1)) * kDeg;
    const double ce = std::cos(el), se = std::sin(el);
    const int n_az = std::max(1, static_cast<int>(std::ceil(360.0 * ce / step_deg - 1e-9)));
    for (int m = 0; m < n_az; ++m) {
      const double az = 2.0 * M_PI * m / n_az;
      dirs.emplace_back(ce * std::cos(az), ce * std::sin(az), se);
    }
  }
  return dirs;
}

// The truth's reachable area (see observable.hpp): the cells joined to the start, and their count.
std::vector<std::uint8_t> truth_reachable(const Scene& scene, const core::RobotDescription& robot,
                                          const ObservableParams& params, const Grid& g, CellGrid& cells,
                                          std::size_t& count) {
  const double res = params.resolution;
  if (scene.octree()) {
    // Relative to the floor under each voxel, from the robot's step height up (it steps over what
    // is lower: a scanned floor's voxels a few centimetres high among them; a step it cannot
    // climb has voxels above that).
    block_voxels(scene, g, std::max({params.z_floor, robot.step_max, 0.5 * scene.octree()->getResolution()}),
                 robot.visual_plane_height, cells);
  }
  block_solids(scene, params.z_floor, robot.visual_plane_height, cells);
  const RobotStart& start = scene.robot_start();
  const int si = std::clamp(static_cast<int>(std::floor(start.x / res)) - g.lo[0], 0, g.n[0] - 1);
  const int sk = std::clamp(static_cast<int>(std::floor(start.y / res)) - g.lo[1], 0, g.n[1] - 1);
  const double reach_r = robot.footprint_radius() + robot.safety_margin;
  return flood_fill(g, cells, si, sk, nearest_free(g, cells, si, sk, 2.0 * reach_r), count);
}

}  // namespace

world::Grid2D truth_outline(const Scene& scene, const core::RobotDescription& robot, double resolution) {
  if (!(resolution > 0.0)) throw std::invalid_argument("truth_outline: resolution must be positive");
  const Grid g = make_grid(scene, resolution);
  world::Grid2D out;
  out.resolution = resolution;
  out.origin_x = g.lo[0] * resolution;
  out.origin_y = g.lo[1] * resolution;
  out.width = g.n[0];
  out.height = g.n[1];
  out.z_min = 0.05;
  out.z_max = robot.visual_plane_height;
  if (g.empty() || static_cast<double>(g.n[0]) * g.n[1] > 1e8) {
    out.width = out.height = 0;
    return out;
  }
  CellGrid cells(g, 0.0);
  if (scene.octree())
    block_voxels(scene, g, std::max({0.05, robot.step_max, 0.5 * scene.octree()->getResolution()}),
                 robot.visual_plane_height, cells);
  block_solids(scene, 0.05, robot.visual_plane_height, cells);
  out.cells.resize(static_cast<std::size_t>(g.n[0]) * g.n[1]);
  for (int i = 0; i < g.n[0]; ++i)
    for (int k = 0; k < g.n[1]; ++k)
      out.cells[static_cast<std::size_t>(k) * g.n[0] + i] =
          static_cast<std::uint8_t>(cells.blocked(i, k) ? world::Cell2D::kOccupied : world::Cell2D::kFree);
  return out;
}

std::size_t reachable_cells(const Scene& scene, const core::RobotDescription& robot, const ObservableParams& params) {
  if (!(params.resolution > 0.0)) throw std::invalid_argument("reachable_cells: resolution must be positive");
  const Grid g = make_grid(scene, params.resolution);
  if (g.empty()) return 0;
  CellGrid cells(g, robot.footprint_radius() + robot.safety_margin);
  std::size_t count = 0;
  truth_reachable(scene, robot, params, g, cells, count);
  return count;
}

Observable observable_voxels(const Scene& scene, const core::RobotDescription& robot,
                             const ObservableParams& params) {
  if (!(params.resolution > 0.0) || !(params.position_step > 0.0) || !(params.angle_step_deg > 0.0)) {
    throw std::invalid_argument(
        "observable_voxels: resolution, position_step and angle_step_deg must be positive");
  }
  const double res = params.resolution;
  Observable out;
  out.voxels = std::make_shared<octomap::OcTree>(res);
  const Grid g = make_grid(scene, res);
  if (g.empty()) return out;
  const double voxels = static_cast<double>(g.n[0]) * g.n[1] * g.n[2];
  const unsigned want = params.threads ? params.threads : std::max(1u, std::thread::hardware_concurrency());
  if (voxels / 8.0 * want > params.max_mask_bytes) {
    throw std::runtime_error("the observable voxels of a " + std::to_string(g.n[0]) + " x " + std::to_string(g.n[1]) +
                             " x " + std::to_string(g.n[2]) + " voxel box need " +
                             std::to_string(static_cast<long long>(voxels / 8.0 * want / 1e6)) + " MB (at most " +
                             std::to_string(static_cast<long long>(params.max_mask_bytes / 1e6)) +
                             "): give a smaller region (--bounds) or --no-observable");
  }

  // Reachable area.
  CellGrid cells(g, robot.footprint_radius() + robot.safety_margin);
  const std::vector<std::uint8_t> reach = truth_reachable(scene, robot, params, g, cells, out.reachable_cells);
  const RobotStart& start = scene.robot_start();

  // Sensor positions: the start, then the lattice; the head above the floor under each.
  auto head = [&](double x, double y) { return scene.floor_at(x, y) + robot.visual_plane_height; };
  std::vector<Eigen::Vector3d> positions{{start.x, start.y, head(start.x, start.y)}};
  const int stride = std::max(1, static_cast<int>(std::lround(params.position_step / res)));
  for (int i = stride / 2; i < g.n[0]; i += stride) {
    for (int k = stride / 2; k < g.n[1]; k += stride) {
      if (reach[cells.index(i, k)])
        positions.emplace_back(g.centre(0, i), g.centre(1, k), head(g.centre(0, i), g.centre(1, k)));
    }
  }
  out.positions = positions.size();

  // Rays, the positions shared among threads (each its own mask, merged at the end).
  const std::vector<Eigen::Vector3d> dirs = ray_directions(robot, params.angle_step_deg);
  const unsigned threads = std::max(1u, std::min<unsigned>(params.threads ? params.threads : std::thread::hardware_concurrency(),
                                                           static_cast<unsigned>(positions.size())));
  std::vector<VoxelMask> masks;
  masks.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) masks.emplace_back(g);
  const double past = 1e-4 * res;
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> over_time{false};
  double projected_s = 0.0;  // set by the thread that stops the others
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto work = [&](unsigned t) {
    for (std::size_t p; !over_time && (p = next++) < positions.size();) {
      const Eigen::Vector3d& o = positions[p];
      const double turn = 2.0 * M_PI * std::fmod(golden * static_cast<double>(p), 1.0);
      const double c = std::cos(turn), s = std::sin(turn);
      for (const Eigen::Vector3d& d0 : dirs) {
        const Eigen::Vector3d d(c * d0.x() - s * d0.y(), s * d0.x() + c * d0.y(), d0.z());
        const std::optional<double> hit = scene.raycast(o, d, robot.max_range);
        // A hit: just past the surface, so that the voxel behind a face on a voxel boundary is
        // entered despite rounding.
        masks[t].mark_ray(o, d, hit ? *hit + past : robot.max_range);
      }
      const std::size_t d = ++done;
      if (params.max_seconds > 0) {
        // Past the limit, or bound to pass it by the rate so far (after 5 s): stop now.
        const double e = elapsed();
        const double projected = e * static_cast<double>(positions.size()) / static_cast<double>(d);
        if (e > params.max_seconds || (e > 5.0 && projected > params.max_seconds)) {
          if (!over_time.exchange(true)) projected_s = projected;
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, t);
  if (params.progress) {
    std::thread watcher([&] {
      double last = 0.0;
      while (done < positions.size() && !over_time) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (elapsed() - last >= params.progress_every_s) {
          last = elapsed();
          params.progress(done, positions.size(), last);
        }
      }
    });
    work(0);
    watcher.join();
  } else {
    work(0);
  }
  for (auto& th : pool) th.join();
  if (over_time) {
    throw std::runtime_error("the observable voxels would take about " + std::to_string(std::lround(projected_s)) +
                             " s, over the limit of " + std::to_string(std::lround(params.max_seconds)) + " s (" +
                             std::to_string(done.load()) + " of " + std::to_string(positions.size()) + " positions in " +
                             std::to_string(std::lround(elapsed())) +
                             " s): give a smaller region (--bounds), a longer --observable-limit or --no-observable");
  }
  for (unsigned t = 1; t < threads; ++t) masks[0].merge(masks[t]);
  const VoxelMask& mask = masks[0];

  // The tree: one occupied leaf per marked voxel, inner nodes updated once at the end.
  octomap::OcTree& tree = *out.voxels;
  const float value = tree.getClampingThresMaxLog();
  mask.for_each([&](int i, int k, int m) {
    const octomap::OcTreeKey key(static_cast<octomap::key_type>(i + kMaxVal),
                                 static_cast<octomap::key_type>(k + kMaxVal),
                                 static_cast<octomap::key_type>(m + kMaxVal));
    tree.setNodeValue(key, value, /*lazy_eval=*/true);
    ++out.voxel_count;
  });
  tree.updateInnerOccupancy();
  return out;
}

}  // namespace vsearch::sim
