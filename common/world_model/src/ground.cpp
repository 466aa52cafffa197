// The ground model (see ground.hpp): surfaces per column, then a breadth-first growth of the
// floor over 8-connected cells.
#include "vsearch/world_model/ground.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace vsearch::world {

namespace {
constexpr int kKeyCenter = 1 << 15;  // octomap key of coordinate 0
}  // namespace

Surfaces surfaces_of(const DenseView& view) {
  Surfaces s;
  s.resolution = view.resolution();
  const Eigen::Vector3d o = view.origin();
  s.origin_x = o.x();
  s.origin_y = o.y();
  s.nx = view.dims().x();
  s.ny = view.dims().y();
  const int nz = view.dims().z();
  const std::size_t plane = static_cast<std::size_t>(std::max(0, s.nx)) * static_cast<std::size_t>(std::max(0, s.ny));
  s.begin.assign(plane + 1, 0);
  if (plane == 0 || nz <= 0) return s;
  const std::uint8_t* cells = view.cells().data();
  const auto occ = static_cast<std::uint8_t>(VoxelState::kOccupied);
  const auto free = static_cast<std::uint8_t>(VoxelState::kFree);
  // A top face with a known free voxel above: where the robot's camera saw the surface from above.
  // Not a lone voxel either (no occupied 26-neighbour: a stereo mismatch, as the projection's
  // ignore_isolated).
  auto top = [&](std::size_t i, int z) {
    if (cells[static_cast<std::size_t>(z) * plane + i] != occ || z + 1 >= nz ||
        cells[static_cast<std::size_t>(z + 1) * plane + i] != free)
      return false;
    const int x = static_cast<int>(i % static_cast<std::size_t>(s.nx)), y = static_cast<int>(i / static_cast<std::size_t>(s.nx));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if ((dx || dy || dz) && view.at(x + dx, y + dy, z + dz) == VoxelState::kOccupied) return true;
    return false;
  };
  for (int z = 0; z < nz; ++z)
    for (std::size_t i = 0; i < plane; ++i)
      if (top(i, z)) ++s.begin[i + 1];
  for (std::size_t i = 0; i < plane; ++i) s.begin[i + 1] += s.begin[i];
  s.heights.resize(s.begin[plane]);
  std::vector<std::uint32_t> next(s.begin.begin(), s.begin.end() - 1);
  for (int z = 0; z < nz; ++z) {
    const auto h = static_cast<float>(o.z() + (z + 0.5) * s.resolution);  // the top voxel's centre
    for (std::size_t i = 0; i < plane; ++i)
      if (top(i, z)) s.heights[next[i]++] = h;
  }
  return s;
}

Surfaces surfaces_of(const octomap::OcTree& tree, double min_x, double min_y, double min_z, double max_x,
                     double max_y, double max_z, std::size_t max_cells) {
  Surfaces s;
  const double res = tree.getResolution();
  s.resolution = res;
  for (double v : {min_x, min_y, min_z, max_x, max_y, max_z})
    if (!std::isfinite(v)) throw std::invalid_argument("surfaces_of: the box must be finite");
  auto key = [res](double v) { return static_cast<long>(std::floor(v / res)) + kKeyCenter; };
  const long kx0 = std::max(1L, key(min_x)), ky0 = std::max(1L, key(min_y));
  const long kx1 = std::min(long{2 * kKeyCenter - 1}, key(max_x)), ky1 = std::min(long{2 * kKeyCenter - 1}, key(max_y));
  const long kz0 = std::max(1L, key(min_z)), kz1 = std::min(long{2 * kKeyCenter - 1}, key(max_z));
  if (kx1 < kx0 || ky1 < ky0 || kz1 < kz0) {
    s.begin.assign(1, 0);
    return s;
  }
  s.nx = static_cast<int>(kx1 - kx0 + 1);
  s.ny = static_cast<int>(ky1 - ky0 + 1);
  const std::size_t plane = static_cast<std::size_t>(s.nx) * static_cast<std::size_t>(s.ny);
  if (plane > max_cells)
    throw std::length_error("the ground grid would have " + std::to_string(plane) + " cells of " + std::to_string(res) +
                            " m (at most " + std::to_string(max_cells) + "): give a smaller region (--bounds)");
  s.origin_x = static_cast<double>(kx0 - kKeyCenter) * res;
  s.origin_y = static_cast<double>(ky0 - kKeyCenter) * res;
  // Occupied finest voxels as (column, z key), sorted: runs of one column are then contiguous.
  std::vector<std::pair<std::uint32_t, std::uint16_t>> occupied;
  const int depth = static_cast<int>(tree.getTreeDepth());
  const octomap::OcTreeKey lo(static_cast<octomap::key_type>(kx0), static_cast<octomap::key_type>(ky0),
                              static_cast<octomap::key_type>(kz0));
  const octomap::OcTreeKey hi(static_cast<octomap::key_type>(kx1), static_cast<octomap::key_type>(ky1),
                              static_cast<octomap::key_type>(kz1));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const long size = 1L << (depth - static_cast<int>(it.getDepth()));
    const octomap::OcTreeKey k = it.getIndexKey();  // the leaf's min corner key
    for (long x = std::max<long>(k[0], kx0); x <= std::min<long>(k[0] + size - 1, kx1); ++x)
      for (long y = std::max<long>(k[1], ky0); y <= std::min<long>(k[1] + size - 1, ky1); ++y) {
        const auto col = static_cast<std::uint32_t>((y - ky0) * s.nx + (x - kx0));
        for (long z = std::max<long>(k[2], kz0); z <= std::min<long>(k[2] + size - 1, kz1); ++z)
          occupied.emplace_back(col, static_cast<std::uint16_t>(z));
      }
  }
  std::sort(occupied.begin(), occupied.end());
  // A tree that holds free space (a scan: free voxels at least a tenth of the occupied ones)
  // needs a known free voxel above a surface: the top of a ceiling, seen only from below, is then
  // none. A tree of occupied voxels (nearly) only: not occupied above.
  double free_voxels = 0.0;
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it)
    if (!tree.isNodeOccupied(*it)) free_voxels += std::pow(2.0, 3.0 * (depth - static_cast<int>(it.getDepth())));
  const bool has_free = free_voxels >= 0.1 * static_cast<double>(occupied.size());
  s.begin.assign(plane + 1, 0);
  std::vector<std::pair<std::uint32_t, float>> tops;
  for (std::size_t i = 0; i < occupied.size(); ++i) {
    const bool last = i + 1 == occupied.size() || occupied[i + 1].first != occupied[i].first ||
                      occupied[i + 1].second != occupied[i].second + 1;
    if (!last) continue;
    if (has_free) {
      const std::uint32_t col = occupied[i].first;
      const octomap::OcTreeKey above(static_cast<octomap::key_type>(kx0 + col % static_cast<std::uint32_t>(s.nx)),
                                     static_cast<octomap::key_type>(ky0 + col / static_cast<std::uint32_t>(s.nx)),
                                     static_cast<octomap::key_type>(occupied[i].second + 1));
      const octomap::OcTreeNode* node = tree.search(above);
      if (!node || tree.isNodeOccupied(node)) continue;
    }
    tops.emplace_back(occupied[i].first,
                      static_cast<float>((static_cast<long>(occupied[i].second) - kKeyCenter + 0.5) * res));
    ++s.begin[occupied[i].first + 1];
  }
  for (std::size_t i = 0; i < plane; ++i) s.begin[i + 1] += s.begin[i];
  s.heights.resize(tops.size());
  for (std::size_t i = 0; i < tops.size(); ++i) s.heights[i] = tops[i].second;  // tops are in (column, z) order
  return s;
}

void GroundModel::init(const Surfaces& s) {
  resolution_ = s.resolution;
  origin_x_ = s.origin_x;
  origin_y_ = s.origin_y;
  nx_ = s.nx;
  ny_ = s.ny;
  const std::size_t n = static_cast<std::size_t>(std::max(0, nx_)) * static_cast<std::size_t>(std::max(0, ny_));
  height_.assign(n, std::numeric_limits<float>::quiet_NaN());
  gap_.assign(n, 0.0f);
  base_.assign(n, std::numeric_limits<float>::quiet_NaN());  // set where a cell is reached (a seed or spread)
  kind_.assign(n, static_cast<std::uint8_t>(Kind::kNone));
  region_.assign(n, -1);
}

bool GroundModel::cell_of(double x, double y, int& ix, int& iy) const {
  if (empty() || !std::isfinite(x) || !std::isfinite(y)) return false;
  const double fx = std::floor((x - origin_x_) / resolution_), fy = std::floor((y - origin_y_) / resolution_);
  if (fx < 0 || fy < 0 || fx >= nx_ || fy >= ny_) return false;
  ix = static_cast<int>(fx);
  iy = static_cast<int>(fy);
  return true;
}

std::optional<double> GroundModel::height_at(double x, double y) const {
  int ix, iy;
  if (!cell_of(x, y, ix, iy) || kind(ix, iy) == Kind::kNone) return std::nullopt;
  return height(ix, iy);
}

std::size_t GroundModel::count(Kind k) const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < kind_.size(); ++i)
    if (region_[i] == 0 && kind_[i] == static_cast<std::uint8_t>(k)) ++n;
  return n;
}

double GroundModel::median_floor() const {
  std::vector<float> h;
  for (std::size_t i = 0; i < kind_.size(); ++i)
    if (region_[i] == 0 && kind_[i] == static_cast<std::uint8_t>(Kind::kFloor)) h.push_back(height_[i]);
  if (h.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(h.size() / 2), h.end());
  return h[h.size() / 2];
}

namespace {

// The surface of column i nearest to h, at most up above it and down below it, if any.
std::optional<float> nearest_surface(const Surfaces& s, std::size_t i, double h, double up, double down) {
  std::optional<float> best;
  double best_d = std::max(up, down);
  for (std::uint32_t j = s.begin[i]; j < s.begin[i + 1]; ++j) {
    const double d = std::abs(s.heights[j] - h);
    if (s.heights[j] > h + up || s.heights[j] < h - down) continue;
    if (d <= best_d) {
      best_d = d;
      best = s.heights[j];
    }
  }
  return best;
}

// Whether column i has a surface in (h + above, h + headroom]: something to climb, not to walk under.
bool blocks(const Surfaces& s, std::size_t i, double h, double above, double headroom) {
  for (std::uint32_t j = s.begin[i]; j < s.begin[i + 1]; ++j)
    if (s.heights[j] > h + above && s.heights[j] <= h + headroom) return true;
  return false;
}

constexpr double kHeadroom = 1.6;  // metres: surfaces higher above the floor are walked under
}  // namespace

std::size_t GroundModel::spread(const Surfaces& s, const GroundParams& p, std::vector<std::uint32_t>& queue, int id,
                                double gap_max) {
  std::size_t floors = 0;
  for (const std::uint32_t c : queue)
    if (kind_[c] == static_cast<std::uint8_t>(Kind::kFloor)) ++floors;
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::uint32_t c = queue[head];
    const int cx = static_cast<int>(c % static_cast<std::uint32_t>(nx_)), cy = static_cast<int>(c / static_cast<std::uint32_t>(nx_));
    const double h = height_[c];
    for (int k = 0; k < 8; ++k) {
      const int x = cx + kDx[k], y = cy + kDy[k];
      if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
      const std::size_t n = index(x, y);
      if (kind_[n] != static_cast<std::uint8_t>(Kind::kNone)) continue;
      const double d = (k < 4 ? 1.0 : M_SQRT2) * resolution_;
      const double gap = gap_[c] + d;
      // Down a slope seen again after a gap the step allowed grows; up, never (what stands a step
      // higher after a gap may be an obstacle's top, and taking it for the floor would hide it).
      const double allow = p.step_max + std::min(p.slope_max * gap, p.gap_step_max);
      // Up, a step is measured from here and from the lowest height along the way, risen by
      // grade_max per metre since: a stair of one-voxel steps steeper than that is no floor. The
      // way is any of the cell's neighbours already reached, not only this one: a stair climbed
      // along a box's rim (a row of cells one voxel up) and then onto its top rises slowly along
      // the rim, but the top stands two voxels above the floor beside it.
      double rise = base_[c] + p.grade_max * d;
      for (int j = 0; j < 8; ++j) {
        const int mx = x + kDx[j], my = y + kDy[j];
        if (mx < 0 || my < 0 || mx >= nx_ || my >= ny_) continue;
        const std::size_t m = index(mx, my);
        if (region_[m] != id || (kind_[m] != static_cast<std::uint8_t>(Kind::kFloor) &&
                                 kind_[m] != static_cast<std::uint8_t>(Kind::kInferred)))
          continue;
        rise = std::min(rise, base_[m] + p.grade_max * (j < 4 ? 1.0 : M_SQRT2) * resolution_);
      }
      const double up = std::min(p.step_max, std::max(0.0, p.step_max + rise - h));
      if (const auto f = nearest_surface(s, n, h, up, allow)) {
        kind_[n] = static_cast<std::uint8_t>(Kind::kFloor);
        height_[n] = *f;
        gap_[n] = 0.0f;
        base_[n] = static_cast<float>(std::min<double>(*f, rise));
        ++floors;
      } else if (blocks(s, n, h, up, kHeadroom)) {
        if (region_[n] < 0) {  // a step (unless reached another way): remember the height it faced
          region_[n] = id;
          height_[n] = static_cast<float>(h);
        }
        continue;
      } else {
        if (gap > gap_max) continue;
        kind_[n] = static_cast<std::uint8_t>(Kind::kInferred);
        height_[n] = static_cast<float>(h);
        gap_[n] = static_cast<float>(gap);
        base_[n] = static_cast<float>(std::min(h, rise));
      }
      region_[n] = id;
      queue.push_back(static_cast<std::uint32_t>(n));
    }
  }
  // Cells only ever faced as steps are obstacles of this region.
  for (std::size_t i = 0; i < kind_.size(); ++i)
    if (region_[i] == id && kind_[i] == static_cast<std::uint8_t>(Kind::kNone))
      kind_[i] = static_cast<std::uint8_t>(Kind::kStep);
  return floors;
}

void GroundModel::settle(const Surfaces& s, const GroundParams& p) {
  // Tiles of 1 m (4 cells at least). Each tile's reference is a plane fitted to the floor cells
  // within 0.5 m of it, least squares, then again to those not more than 5 cm above the last
  // plane (four times): furniture tops, a minority, drop out, and the plane settles on the floor
  // however it slopes.
  const int t = std::max(4, static_cast<int>(std::lround(1.0 / resolution_)));
  const int halo = std::max(1, t / 2);
  const int tx = (nx_ + t - 1) / t, ty = (ny_ + t - 1) / t;
  struct Plane {
    double a = 0, b = 0, c = 0;  // z = a + b (x - x0) + c (y - y0), cells
    bool ok = false;
  };
  std::vector<Plane> planes(static_cast<std::size_t>(tx) * ty);
  std::vector<Eigen::Vector3d> pts, kept;
  for (int ty0 = 0; ty0 < ty; ++ty0)
    for (int tx0 = 0; tx0 < tx; ++tx0) {
      const int x0 = tx0 * t, y0 = ty0 * t;
      pts.clear();
      for (int y = std::max(0, y0 - halo); y < std::min(ny_, y0 + t + halo); ++y)
        for (int x = std::max(0, x0 - halo); x < std::min(nx_, x0 + t + halo); ++x) {
          const std::size_t i = index(x, y);
          if (region_[i] == 0 && kind_[i] == static_cast<std::uint8_t>(Kind::kFloor))
            pts.emplace_back(x - x0, y - y0, height_[i]);
        }
      if (pts.size() < 10) continue;
      Plane pl;
      kept = pts;
      for (int iter = 0; iter < 5 && kept.size() >= 3; ++iter) {
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
        for (const auto& q : kept) {
          const Eigen::Vector3d r(1.0, q.x(), q.y());
          A += r * r.transpose();
          rhs += r * q.z();
        }
        const Eigen::Vector3d sol = A.ldlt().solve(rhs);
        if (!sol.allFinite()) break;
        pl = {sol[0], sol[1], sol[2], true};
        if (iter == 4) break;
        kept.clear();
        for (const auto& q : pts)
          if (q.z() <= pl.a + pl.b * q.x() + pl.c * q.y() + 0.05) kept.push_back(q);
      }
      planes[static_cast<std::size_t>(ty0) * tx + tx0] = pl;
    }
  // Cells standing higher above their tile's plane than step_max + 2 slope_max: the surface
  // nearest to the plane, else inferred at it.
  const double tol = p.step_max + 2.0 * p.slope_max;
  for (int y = 0; y < ny_; ++y)
    for (int x = 0; x < nx_; ++x) {
      const std::size_t i = index(x, y);
      if (region_[i] != 0) continue;
      const auto k = static_cast<Kind>(kind_[i]);
      if (k != Kind::kFloor && k != Kind::kInferred) continue;
      const Plane& pl = planes[static_cast<std::size_t>(y / t) * tx + x / t];
      if (!pl.ok) continue;
      const double r = pl.a + pl.b * (x - (x / t) * t) + pl.c * (y - (y / t) * t);
      if (!std::isfinite(r) || height_[i] <= r + tol) continue;
      if (const auto f = nearest_surface(s, i, r, tol, tol)) {
        kind_[i] = static_cast<std::uint8_t>(Kind::kFloor);
        height_[i] = *f;
      } else {
        kind_[i] = static_cast<std::uint8_t>(Kind::kInferred);
        height_[i] = static_cast<float>(r);
      }
    }
}

void GroundModel::drop_bumps(const GroundParams& p) {
  if (!(p.body_area > 0.0) || empty()) return;
  // A cell of region 0's floor (a surface seen; inferred heights are carried, not seen) is raised
  // when it stands more than a step above the median floor within half the footprint's side
  // around it: the median, not the lowest, so that a floor seen with noise (voxels on both sides
  // of its surface) raises nothing, and a platform's edge (half its window on the platform) is no
  // bump. The lowest floor there (a min filter along x, then y) picks the few cells to look at.
  const int k = std::max(1, static_cast<int>(std::ceil(0.5 * std::sqrt(p.body_area) / resolution_ - 1e-9)));
  const float inf = std::numeric_limits<float>::infinity();
  const std::size_t n = height_.size();
  auto floor_cell = [&](std::size_t i) {
    return region_[i] == 0 && kind_[i] == static_cast<std::uint8_t>(Kind::kFloor);
  };
  std::vector<float> low(n, inf), rows(n, inf);
  for (std::size_t i = 0; i < n; ++i)
    if (floor_cell(i)) low[i] = height_[i];
  // out(x, y) = the least of in within k cells along the axis (0: x, 1: y).
  auto min_along = [&](const std::vector<float>& in, std::vector<float>& out, int axis) {
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x) {
        const int c = axis == 0 ? x : y, size = axis == 0 ? nx_ : ny_;
        float m = inf;
        for (int d = std::max(0, c - k); d <= std::min(size - 1, c + k); ++d)
          m = std::min(m, in[axis == 0 ? index(d, y) : index(x, d)]);
        out[index(x, y)] = m;
      }
  };
  min_along(low, rows, 0);
  min_along(rows, low, 1);
  std::vector<std::uint8_t> raised(n, 0);
  std::vector<float> around;
  for (int y = 0; y < ny_; ++y)
    for (int x = 0; x < nx_; ++x) {
      const std::size_t i = index(x, y);
      if (!floor_cell(i) || !(height_[i] > low[i] + p.step_max)) continue;
      around.clear();
      for (int wy = std::max(0, y - k); wy <= std::min(ny_ - 1, y + k); ++wy)
        for (int wx = std::max(0, x - k); wx <= std::min(nx_ - 1, x + k); ++wx)
          if (floor_cell(index(wx, wy))) around.push_back(height_[index(wx, wy)]);
      auto mid = around.begin() + static_cast<std::ptrdiff_t>(around.size() / 2);
      std::nth_element(around.begin(), mid, around.end());
      if (height_[i] > *mid + p.step_max) {
        raised[i] = 1;
        low[i] = *mid;
      }
    }
  // Raised cells, 8-connected into patches; a patch smaller than the footprint is an obstacle.
  const double max_cells = p.body_area / (resolution_ * resolution_);
  std::vector<std::uint32_t> patch;
  for (std::size_t s0 = 0; s0 < n; ++s0) {
    if (raised[s0] != 1) continue;
    patch.assign(1, static_cast<std::uint32_t>(s0));
    raised[s0] = 2;
    for (std::size_t head = 0; head < patch.size(); ++head) {
      const int cx = static_cast<int>(patch[head] % static_cast<std::uint32_t>(nx_));
      const int cy = static_cast<int>(patch[head] / static_cast<std::uint32_t>(nx_));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
          const std::size_t m = index(x, y);
          if (raised[m] != 1) continue;
          raised[m] = 2;
          patch.push_back(static_cast<std::uint32_t>(m));
        }
    }
    if (static_cast<double>(patch.size()) >= max_cells) continue;
    for (const std::uint32_t c : patch) {
      kind_[c] = static_cast<std::uint8_t>(Kind::kStep);
      height_[c] = low[c];  // the floor it stands above, as spread() keeps the height a step faced
    }
  }
}

namespace {
// Surface heights are voxel centres: a step measured as k voxels may truly be up to one voxel
// more, so the steps allowed are those the robot climbs whatever the quantisation (step_max less
// a voxel: at 5 cm one voxel, not two; a 13.8 cm box measured as a 10 cm step is no floor). And a
// step of one voxel between neighbouring columns is what any slope looks like at that resolution:
// the step allowed is never less than a voxel.
GroundParams at_resolution(GroundParams p, double resolution) {
  p.step_max = std::max(p.step_max - resolution, 0.0) + 1e-3 * resolution;
  p.step_max = std::max(p.step_max, 1.001 * resolution);
  return p;
}
}  // namespace

GroundModel GroundModel::grow(const Surfaces& s, double x, double y, double z, const GroundParams& params) {
  const GroundParams p = at_resolution(params, s.resolution);
  GroundModel g;
  g.init(s);
  int ix, iy;
  if (!g.cell_of(x, y, ix, iy) || !std::isfinite(z)) {
    g = GroundModel();
    return g;
  }
  const std::size_t c = g.index(ix, iy);
  const auto f = nearest_surface(s, c, z, p.step_max, p.step_max);
  g.kind_[c] = static_cast<std::uint8_t>(f ? Kind::kFloor : Kind::kInferred);
  g.height_[c] = f ? *f : static_cast<float>(z);
  g.base_[c] = g.height_[c];
  g.region_[c] = 0;
  std::vector<std::uint32_t> queue{static_cast<std::uint32_t>(c)};
  g.spread(s, p, queue, 0, std::numeric_limits<double>::infinity());
  g.settle(s, p);
  g.drop_bumps(p);
  return g;
}

GroundModel GroundModel::largest(const Surfaces& s, const GroundParams& params) {
  const GroundParams p = at_resolution(params, s.resolution);
  // The seed: a floor is the largest level surface, so the most common surface height (in bins
  // of step_max) is on it, however tilted or uneven the floor is elsewhere; there, the first cell
  // whose 8 neighbours all hold a surface within step_max (a patch of floor, not a stray voxel).
  GroundModel g;
  g.init(s);
  const std::size_t n = g.kind_.size();
  if (s.heights.empty()) return g;
  const float lo = *std::min_element(s.heights.begin(), s.heights.end());
  const float hi = *std::max_element(s.heights.begin(), s.heights.end());
  const double bin = std::max(p.step_max, s.resolution);
  std::vector<std::size_t> hist(static_cast<std::size_t>((hi - lo) / bin) + 1, 0);
  for (const float h : s.heights) ++hist[static_cast<std::size_t>((h - lo) / bin)];
  const std::size_t peak = static_cast<std::size_t>(std::max_element(hist.begin(), hist.end()) - hist.begin());
  const double peak_lo = lo + static_cast<double>(peak) * bin, peak_hi = peak_lo + bin;
  std::size_t seed = n;
  float seed_h = 0.0f;
  int best_neighbours = -1;
  for (int y = 1; y + 1 < s.ny && best_neighbours < 8; ++y)
    for (int x = 1; x + 1 < s.nx && best_neighbours < 8; ++x) {
      const std::size_t c = g.index(x, y);
      for (std::uint32_t j = s.begin[c]; j < s.begin[c + 1]; ++j) {
        const float h = s.heights[j];
        if (h < peak_lo || h >= peak_hi) continue;
        int neighbours = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if ((dx || dy) && nearest_surface(s, g.index(x + dx, y + dy), h, p.step_max, p.step_max)) ++neighbours;
        if (neighbours > best_neighbours) {
          best_neighbours = neighbours;
          seed = c;
          seed_h = h;
        }
      }
    }
  if (seed == n) return g;
  // The floor from the seed, then the surfaces it did not reach (a platform, a crate's top),
  // each as a region of its own from its lowest surface.
  int id = 0;
  auto from = [&](std::size_t c, float h) {
    g.kind_[c] = static_cast<std::uint8_t>(Kind::kFloor);
    g.height_[c] = h;
    g.base_[c] = h;
    g.region_[c] = id;
    std::vector<std::uint32_t> queue{static_cast<std::uint32_t>(c)};
    g.spread(s, p, queue, id, std::numeric_limits<double>::infinity());
    ++id;
  };
  from(seed, seed_h);
  g.settle(s, p);
  g.drop_bumps(p);
  for (std::size_t c = 0; c < n; ++c)
    if (s.begin[c] != s.begin[c + 1] && g.kind_[c] == static_cast<std::uint8_t>(Kind::kNone) && g.region_[c] < 0)
      from(c, s.heights[s.begin[c]]);
  return g;
}

}  // namespace vsearch::world
