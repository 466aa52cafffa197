// Navigation on the 2D projection (see navigation.hpp): OpenCV's exact Euclidean distance
// transform inflates the obstacles; NF is Dijkstra with a bucket queue (Dial) on the integer
// 3-4 Chamfer weights, so it is exact; A* uses Euclidean steps and the octile heuristic.
#include "vsearch/navigation/navigation.hpp"

#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <tuple>

namespace vsearch::navigation {
namespace {

constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::size_t cell_count(int w, int h) {
  return (w <= 0 || h <= 0) ? 0 : static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
}

void check_grid(const world::Grid2D& g, const char* who) {
  if (g.width < 0 || g.height < 0 || g.cells.size() != cell_count(g.width, g.height))
    throw std::invalid_argument(std::string(who) + ": Grid2D has " + std::to_string(g.cells.size()) +
                                " cells for " + std::to_string(g.width) + " x " + std::to_string(g.height));
  if (!g.cells.empty() && !(g.resolution > 0.0))
    throw std::invalid_argument(std::string(who) + ": Grid2D resolution " + std::to_string(g.resolution) +
                                " is not positive");
}

void check_blocked(const world::Grid2D& g, const std::vector<std::uint8_t>& blocked, const char* who) {
  check_grid(g, who);
  if (blocked.size() != g.cells.size())
    throw std::invalid_argument(std::string(who) + ": blocked mask has " + std::to_string(blocked.size()) +
                                " cells, the grid " + std::to_string(g.cells.size()));
}

// The cell of (x, y) by the voxel-key rule (floor(x / res) - lround(origin / res)); false
// outside the grid or for a non-finite position.
bool cell_of(double res, double origin_x, double origin_y, int w, int h, double x, double y, int& cx,
             int& cy) {
  if (!(res > 0.0) || !std::isfinite(x) || !std::isfinite(y) || w <= 0 || h <= 0) return false;
  const double inv = 1.0 / res;
  // In doubles first: no integer overflow for positions far off the grid.
  const double fx = std::floor(x * inv) - static_cast<double>(std::lround(origin_x * inv));
  const double fy = std::floor(y * inv) - static_cast<double>(std::lround(origin_y * inv));
  if (!(fx >= 0.0 && fy >= 0.0 && fx < w && fy < h)) return false;
  cx = static_cast<int>(fx);
  cy = static_cast<int>(fy);
  return true;
}

bool cell_of(const world::Grid2D& g, double x, double y, int& cx, int& cy) {
  return cell_of(g.resolution, g.origin_x, g.origin_y, g.width, g.height, x, y, cx, cy);
}

constexpr std::array<int, 8> kDx = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr std::array<int, 8> kDy = {0, 0, 1, -1, 1, -1, 1, -1};  // first 4 orthogonal, then diagonal

// The move rule NF and A* share: from cell i, each of the 8 neighbours that is inside the grid and
// unblocked, diagonals only when both orthogonal cells they pass are unblocked (no corner
// cutting); f(j, m, nx, ny) for each, m the move's index in kDx / kDy.
template <typename F>
void for_each_move(const std::vector<std::uint8_t>& blocked, int w, int h, std::size_t i, F&& f) {
  const int x = static_cast<int>(i % static_cast<std::size_t>(w));
  const int y = static_cast<int>(i / static_cast<std::size_t>(w));
  for (std::size_t m = 0; m < 8; ++m) {
    const int nx = x + kDx[m], ny = y + kDy[m];
    if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
    const std::size_t j = static_cast<std::size_t>(ny) * w + nx;
    if (blocked[j]) continue;
    if (m >= 4 && (blocked[static_cast<std::size_t>(y) * w + nx] || blocked[static_cast<std::size_t>(ny) * w + x]))
      continue;
    f(j, m, nx, ny);
  }
}

}  // namespace

std::vector<std::uint8_t> inflate(const world::Grid2D& g, const FootprintParams& fp, double robot_x,
                                  double robot_y) {
  check_grid(g, "inflate");
  const int w = g.width, h = g.height;
  std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  if (blocked.empty()) return blocked;
  const double res = g.resolution;
  auto obstacle = [&](std::uint8_t c) {
    if (c == static_cast<std::uint8_t>(world::Cell2D::kFree)) return false;
    if (c == static_cast<std::uint8_t>(world::Cell2D::kOccupied)) return true;
    return fp.unknown_blocked;  // unknown (any other value reads as unknown)
  };
  // The free disc around the robot (see the header).
  int rx = 0, ry = 0;
  const bool disc = cell_of(g, robot_x, robot_y, rx, ry) && fp.free_radius >= 0.0;
  auto within = [&](int x, int y, double radius) {
    return disc && static_cast<double>(x - rx) * (x - rx) + static_cast<double>(y - ry) * (y - ry) <=
                       (radius / res) * (radius / res);
  };
  // Occupied cells nearer than the footprint's circumscribed radius are the robot itself or sensor
  // artefacts: a real obstacle there would already touch it.
  const double under = std::hypot(fp.half_length, fp.half_width);
  // Obstacle cells = 0, others 255 (cv::distanceTransform measures to the nearest zero).
  cv::Mat src(h, w, CV_8U);
  bool any = false;
  for (int y = 0; y < h; ++y) {
    auto* row = src.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const std::uint8_t c = g.cells[static_cast<std::size_t>(y) * w + x];
      const bool o = c == static_cast<std::uint8_t>(world::Cell2D::kOccupied) && !within(x, y, under);
      row[x] = o ? 0 : 255;
      any = any || o;
    }
  }
  // Unknown cells are not walkable with unknown_blocked, except in the free disc.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t c = g.cells[static_cast<std::size_t>(y) * w + x];
      if (obstacle(c) && c != static_cast<std::uint8_t>(world::Cell2D::kOccupied) && !within(x, y, fp.free_radius) &&
          !(disc && x == rx && y == ry))
        blocked[static_cast<std::size_t>(y) * w + x] = 1;
    }
  if (!any) return blocked;
  cv::Mat dist;
  cv::distanceTransform(src, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);  // exact Euclidean, cells
  const double r = std::max(0.0, std::hypot(fp.half_length, fp.half_width) + fp.safety_margin) / res;
  const float own = disc ? dist.at<float>(ry, rx) : 0.0f;  // the robot's clearance where it stands
  for (int y = 0; y < h; ++y) {
    const auto* s = src.ptr<std::uint8_t>(y);
    const auto* d = dist.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (disc && x == rx && y == ry) continue;
      // Obstacle, or centre nearer than r to the nearest obstacle cell's edge (half a cell
      // nearer than its centre); in the free disc a cell no nearer than the robot's own is open.
      if (s[x] == 0 || (static_cast<double>(d[x]) - 0.5 < r && !(within(x, y, fp.free_radius) && d[x] >= own)))
        blocked[static_cast<std::size_t>(y) * w + x] = 1;
    }
  }
  return blocked;
}

void block_contacts(const world::Grid2D& g, std::vector<std::uint8_t>& blocked,
                    const std::vector<Eigen::Vector2d>& contacts, double radius, double robot_x, double robot_y) {
  check_blocked(g, blocked, "block_contacts");
  if (blocked.empty() || contacts.empty()) return;
  int rx = -1, ry = -1;
  const bool robot = cell_of(g, robot_x, robot_y, rx, ry);
  const Eigen::Vector2d here(robot_x, robot_y);
  const double res = g.resolution;
  const int reach = static_cast<int>(std::ceil(radius / res)) + 1;
  for (const auto& c : contacts) {
    int cx = 0, cy = 0;
    if (!c.allFinite()) continue;
    // The contact's cell, clamped: a contact just outside the grid still blocks its edge.
    const double fx = std::floor(c.x() / res) - static_cast<double>(std::lround(g.origin_x / res));
    const double fy = std::floor(c.y() / res) - static_cast<double>(std::lround(g.origin_y / res));
    if (!(fx > -reach && fy > -reach && fx < g.width + reach && fy < g.height + reach)) continue;
    cx = static_cast<int>(fx);
    cy = static_cast<int>(fy);
    const double own = robot ? (here - c).norm() : std::numeric_limits<double>::infinity();
    for (int y = std::max(0, cy - reach); y <= std::min(g.height - 1, cy + reach); ++y)
      for (int x = std::max(0, cx - reach); x <= std::min(g.width - 1, cx + reach); ++x) {
        if (robot && x == rx && y == ry) continue;
        const Eigen::Vector2d centre(g.origin_x + (x + 0.5) * res, g.origin_y + (y + 0.5) * res);
        const double d = (centre - c).norm();
        if (d < radius && d <= own) blocked[static_cast<std::size_t>(y) * g.width + x] = 1;
      }
  }
}

FootprintParams walking_footprint(const core::RobotDescription& robot, double free_radius) {
  FootprintParams f;
  f.half_length = robot.half_length;
  f.half_width = robot.half_width;
  f.safety_margin = robot.safety_margin;
  f.unknown_blocked = true;
  // Unknown cells are not inflated: keeping the whole body on seen floor (blocking centres within
  // the body's radius of unknown cells) was tried and measured: in the lab, office and small room
  // no view left the start, even with three looks (-60, -35, -10 degrees) a way, since a head at
  // 1.4 m with a 25 x 33 degree field of view sees a column near the body in slices only. Contacts
  // (block_contacts) cover what the blind disc hides.
  f.free_radius = free_radius;
  return f;
}

std::vector<std::uint8_t> walk_mask(const world::Grid2D& grid, const core::RobotDescription& robot, double free_radius,
                                    bool unseen_walkable, const std::vector<Eigen::Vector2d>& contacts, double x,
                                    double y) {
  FootprintParams fp = walking_footprint(robot, free_radius);
  fp.unknown_blocked = !unseen_walkable;
  auto mask = inflate(grid, fp, x, y);
  block_contacts(grid, mask, contacts, robot.footprint_radius() + robot.safety_margin, x, y);
  return mask;
}

float NavigationFunction::at(double x, double y) const {
  int cx = 0, cy = 0;
  if (distance.size() != cell_count(width, height) ||
      !cell_of(resolution, origin_x, origin_y, width, height, x, y, cx, cy))
    return kInfF;
  return distance[static_cast<std::size_t>(cy) * width + cx];
}

NavigationFunction navigation_function(const world::Grid2D& g, const std::vector<std::uint8_t>& blocked,
                                       double robot_x, double robot_y) {
  check_blocked(g, blocked, "navigation_function");
  NavigationFunction nf;
  nf.width = g.width;
  nf.height = g.height;
  nf.resolution = g.resolution;
  nf.origin_x = g.origin_x;
  nf.origin_y = g.origin_y;
  nf.distance.assign(g.cells.size(), kInfF);
  int sx = 0, sy = 0;
  if (!cell_of(g, robot_x, robot_y, sx, sy)) return nf;
  const int w = g.width, h = g.height;
  const std::size_t start = static_cast<std::size_t>(sy) * w + sx;
  if (blocked[start]) return nf;
  // Dijkstra with Dial's bucket queue on the integer 3-4 weights: with weights 3 and 4 a cell
  // settled at distance k only pushes into buckets k + 3 and k + 4, so 5 circular buckets hold
  // every pending entry and the one being emptied never grows. Stale entries are skipped.
  constexpr std::int32_t kUnset = std::numeric_limits<std::int32_t>::max();
  constexpr std::array<std::int32_t, 8> kW = {3, 3, 3, 3, 4, 4, 4, 4};
  std::vector<std::int32_t> d(g.cells.size(), kUnset);
  std::array<std::vector<std::uint32_t>, 5> bucket;
  d[start] = 0;
  bucket[0].push_back(static_cast<std::uint32_t>(start));
  std::size_t pending = 1;
  for (std::int32_t k = 0; pending > 0; ++k) {
    auto& b = bucket[static_cast<std::size_t>(k % 5)];
    while (!b.empty()) {
      const std::uint32_t i = b.back();
      b.pop_back();
      --pending;
      if (d[i] != k) continue;  // settled earlier at a smaller distance
      for_each_move(blocked, w, h, i, [&](std::size_t j, std::size_t m, int, int) {
        const std::int32_t nd = k + kW[m];
        if (nd < d[j]) {
          d[j] = nd;
          bucket[static_cast<std::size_t>(nd % 5)].push_back(static_cast<std::uint32_t>(j));
          ++pending;
        }
      });
    }
  }
  const double unit = g.resolution / 3.0;  // one Chamfer unit: res / 3 (orthogonal 3, diagonal 4)
  for (std::size_t i = 0; i < d.size(); ++i)
    if (d[i] != kUnset) nf.distance[i] = static_cast<float>(d[i] * unit);
  return nf;
}

std::vector<Eigen::Vector2d> walk_points(const Path& path, const Eigen::Vector2d& from,
                                         const Eigen::Vector2d& to) {
  std::vector<Eigen::Vector2d> pts = path.points;
  if (pts.size() >= 2) {
    pts.front() = from;
    pts.back() = to;
  }
  return pts;
}

std::optional<Path> astar(const world::Grid2D& g, const std::vector<std::uint8_t>& blocked, double from_x,
                          double from_y, double to_x, double to_y) {
  check_blocked(g, blocked, "astar");
  int sx = 0, sy = 0, gx = 0, gy = 0;
  if (!cell_of(g, from_x, from_y, sx, sy) || !cell_of(g, to_x, to_y, gx, gy)) return std::nullopt;
  const int w = g.width, h = g.height;
  const std::size_t start = static_cast<std::size_t>(sy) * w + sx;
  const std::size_t goal = static_cast<std::size_t>(gy) * w + gx;
  if (blocked[start] || blocked[goal]) return std::nullopt;
  const double res = g.resolution;
  const double diag = res * std::sqrt(2.0);
  const std::array<double, 8> cost = {res, res, res, res, diag, diag, diag, diag};
  auto heuristic = [&](int x, int y) {  // octile: exact on an empty grid, so admissible and consistent
    const int ax = std::abs(x - gx), ay = std::abs(y - gy);
    return res * std::max(ax, ay) + (diag - res) * std::min(ax, ay);
  };
  std::vector<double> gcost(g.cells.size(), kInf);
  std::vector<std::int64_t> parent(g.cells.size(), -1);
  // (f, -g, cell): smallest f first, deeper first among equal f.
  using Entry = std::tuple<double, double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  gcost[start] = 0.0;
  open.emplace(heuristic(sx, sy), -0.0, start);
  bool found = false;
  while (!open.empty()) {
    const auto [f, ng, i] = open.top();
    open.pop();
    (void)f;
    if (-ng > gcost[i]) continue;  // stale
    if (i == goal) {
      found = true;
      break;
    }
    for_each_move(blocked, w, h, i, [&](std::size_t j, std::size_t m, int nx, int ny) {
      const double c = gcost[i] + cost[m];
      if (c < gcost[j]) {
        gcost[j] = c;
        parent[j] = static_cast<std::int64_t>(i);
        open.emplace(c + heuristic(nx, ny), -c, j);
      }
    });
  }
  if (!found) return std::nullopt;
  std::vector<std::size_t> cells;
  for (std::int64_t i = static_cast<std::int64_t>(goal); i >= 0; i = parent[static_cast<std::size_t>(i)])
    cells.push_back(static_cast<std::size_t>(i));
  Path p;
  p.points.reserve(cells.size());
  for (auto it = cells.rbegin(); it != cells.rend(); ++it) {
    const int x = static_cast<int>(*it % static_cast<std::size_t>(w));
    const int y = static_cast<int>(*it / static_cast<std::size_t>(w));
    p.points.emplace_back(g.origin_x + (x + 0.5) * res, g.origin_y + (y + 0.5) * res);
  }
  // Length = the sum of the steps (res or res * sqrt(2) each).
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const bool orth = cells[k] % static_cast<std::size_t>(w) == cells[k - 1] % static_cast<std::size_t>(w) ||
                      cells[k] / static_cast<std::size_t>(w) == cells[k - 1] / static_cast<std::size_t>(w);
    p.length += orth ? res : diag;
  }
  return p;
}

namespace {

// Cells whose square meets the box centred on (x, y), turned by yaw, of half extents (hl, hw):
// f(cx, cy) for each cell of the grid it meets (separating axes: the box's two and the grid's two).
// The centre of cell (cx, cy) by the voxel-key rule (the cell spans [(cx + lround(origin / res)) res, + res)).
Eigen::Vector2d cell_centre(const world::Grid2D& g, int cx, int cy) {
  const double res = g.resolution;
  return {(cx + static_cast<double>(std::lround(g.origin_x / res)) + 0.5) * res,
          (cy + static_cast<double>(std::lround(g.origin_y / res)) + 0.5) * res};
}

template <typename F>
void for_each_cell_of_box(const world::Grid2D& g, double x, double y, double yaw, double hl, double hw, F&& f) {
  const double res = g.resolution, c = std::cos(yaw), s = std::sin(yaw);
  const double ex = std::abs(c) * hl + std::abs(s) * hw, ey = std::abs(s) * hl + std::abs(c) * hw;
  const double ox = static_cast<double>(std::lround(g.origin_x / res)), oy = static_cast<double>(std::lround(g.origin_y / res));
  const int x0 = std::max(0, static_cast<int>(std::floor((x - ex) / res) - ox));
  const int x1 = std::min(g.width - 1, static_cast<int>(std::floor((x + ex) / res) - ox));
  const int y0 = std::max(0, static_cast<int>(std::floor((y - ey) / res) - oy));
  const int y1 = std::min(g.height - 1, static_cast<int>(std::floor((y + ey) / res) - oy));
  const double half = res / 2, cell_r = half * (std::abs(c) + std::abs(s));  // a cell's half extent on the box's axes
  for (int cy = y0; cy <= y1; ++cy)
    for (int cx = x0; cx <= x1; ++cx) {
      const double px = (cx + ox + 0.5) * res - x, py = (cy + oy + 0.5) * res - y;
      if (std::abs(px) > ex + half || std::abs(py) > ey + half) continue;
      if (std::abs(c * px + s * py) >= hl + cell_r || std::abs(-s * px + c * py) >= hw + cell_r) continue;
      f(cx, cy);
    }
}

}  // namespace

SweptCheck check_swept(const world::Grid2D& g, const std::vector<Eigen::Vector3d>& poses, const BodyBox& body,
                       const std::vector<Eigen::Vector3d>& clear) {
  check_grid(g, "check_swept");
  SweptCheck out;
  if (g.cells.empty() || poses.empty()) return out;
  std::vector<std::uint8_t> mark(g.cells.size(), 0);  // 1: under the body once, 2: listed
  for (const auto& c : clear)
    if (c.allFinite())
      for_each_cell_of_box(g, c.x(), c.y(), c.z(), body.half_length + body.margin, body.half_width + body.margin,
                           [&](int cx, int cy) { mark[static_cast<std::size_t>(cy) * g.width + cx] = 1; });
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const auto& p = poses[k];
    if (!p.allFinite()) throw std::invalid_argument("check_swept: pose " + std::to_string(k) + " is not finite");
    for_each_cell_of_box(g, p.x(), p.y(), p.z(), body.half_length + body.margin, body.half_width + body.margin,
                         [&](int cx, int cy) {
                           const std::size_t i = static_cast<std::size_t>(cy) * g.width + cx;
                           const auto c = static_cast<world::Cell2D>(g.cells[i]);
                           if (c == world::Cell2D::kFree || c == world::Cell2D::kSeen || mark[i]) return;
                           mark[i] = 2;
                           const bool occ = c == world::Cell2D::kOccupied;
                           (occ ? out.occupied_cells : out.unknown_cells)++;
                           out.clear = false;
                           if (out.cells.size() < 4096)
                             out.cells.push_back({k, cell_centre(g, cx, cy), occ ? world::Cell2D::kOccupied : world::Cell2D::kUnknown});
                         });
  }
  return out;
}

double motion_cost(const NavigationFunction& nf, const core::SensorConfiguration& from,
                   const core::SensorConfiguration& to, const MotionWeights& w) {
  const float d = nf.at(to.x, to.y);
  if (!std::isfinite(d)) return kInf;  // unreachable stays unreachable, even with alpha_nf = 0
  const double dpan = core::wrap_angle(to.pan - from.pan);
  const double dtilt = to.tilt - from.tilt;
  return w.alpha_nf * static_cast<double>(d) / w.nf_unit +
         std::sqrt(w.alpha_p * dpan * dpan + w.alpha_t * dtilt * dtilt);
}

}  // namespace vsearch::navigation
