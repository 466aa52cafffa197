// The navigation library against hand-computed 3-4 Chamfer values, reference searches on random
// seeded maps (NF: Bellman-Ford on the integer weights; A*: Dijkstra on the Euclidean steps),
// the inflation (door widths, radius, free disc) and the motion cost (weights, pan wrap-around).
#include "vsearch/navigation/navigation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <random>

namespace vsearch::navigation {
namespace {

constexpr double kRes = 0.1;
constexpr float kInfF = std::numeric_limits<float>::infinity();

world::Grid2D make_grid(int w, int h, double res = kRes, double ox = 0.0, double oy = 0.0) {
  world::Grid2D g;
  g.resolution = res;
  g.origin_x = ox;
  g.origin_y = oy;
  g.width = w;
  g.height = h;
  g.cells.assign(static_cast<std::size_t>(w) * h, static_cast<std::uint8_t>(world::Cell2D::kFree));
  return g;
}

double cx(const world::Grid2D& g, int x) { return g.origin_x + (x + 0.5) * g.resolution; }
double cy(const world::Grid2D& g, int y) { return g.origin_y + (y + 0.5) * g.resolution; }

// Expected NF from Chamfer units (res / 3 each).
float units(int k, double res = kRes) { return static_cast<float>(k * res / 3.0); }

void expect_table(const NavigationFunction& nf, const world::Grid2D& g,
                  const std::vector<std::vector<int>>& t) {
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const int k = t[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)];
      const float v = nf.at(cx(g, x), cy(g, y));
      if (k < 0)
        EXPECT_EQ(v, kInfF) << "cell " << x << "," << y;
      else
        EXPECT_NEAR(v, units(k), 1e-6) << "cell " << x << "," << y;
    }
}

TEST(NavigationFunction, EmptyGridFromCorner) {
  const auto g = make_grid(7, 5);
  const std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  const auto nf = navigation_function(g, blocked, cx(g, 0), cy(g, 0));
  // 3 per orthogonal step, 4 per diagonal: 4 min(dx, dy) + 3 (max - min), by hand.
  expect_table(nf, g,
               {{0, 3, 6, 9, 12, 15, 18},
                {3, 4, 7, 10, 13, 16, 19},
                {6, 7, 8, 11, 14, 17, 20},
                {9, 10, 11, 12, 15, 18, 21},
                {12, 13, 14, 15, 16, 19, 22}});
  // In metres: (6, 4) is 4 diagonals (4 * 0.1 * 4/3) + 2 orthogonal (0.2) = 0.7333 m.
  EXPECT_NEAR(nf.at(cx(g, 6), cy(g, 4)), 0.4 * 4.0 / 3.0 + 0.2, 1e-6);
}

TEST(NavigationFunction, EmptyGridFromCentreWithOffsetOrigin) {
  // Origin off the cell grid by less than half a cell: cells still follow the voxel keys.
  const auto g = make_grid(7, 5, 0.05, -0.151, 1.0);
  const std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  const auto nf = navigation_function(g, blocked, cx(g, 3), cy(g, 2));
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) {
      const int dx = std::abs(x - 3), dy = std::abs(y - 2);
      EXPECT_NEAR(nf.at(cx(g, x), cy(g, y)),
                  units(4 * std::min(dx, dy) + 3 * (std::max(dx, dy) - std::min(dx, dy)), 0.05), 1e-6);
    }
  EXPECT_EQ(nf.distance[2 * 7 + 3], 0.0f);
}

TEST(NavigationFunction, WallWithGapGoesAround) {
  auto g = make_grid(7, 5);
  std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  for (int y = 0; y < 4; ++y) blocked[static_cast<std::size_t>(y) * 7 + 3] = 1;  // column 3, gap at y = 4
  const auto nf = navigation_function(g, blocked, cx(g, 0), cy(g, 0));
  // By hand: the gap cell (3, 4) is 14 + 3 (no diagonal into it past the wall), then outwards,
  // diagonals allowed only where neither orthogonal cell is the wall.
  expect_table(nf, g,
               {{0, 3, 6, -1, 32, 33, 34},
                {3, 4, 7, -1, 29, 30, 31},
                {6, 7, 8, -1, 26, 27, 28},
                {9, 10, 11, -1, 23, 24, 27},
                {12, 13, 14, 17, 20, 23, 26}});
}

TEST(NavigationFunction, UnreachableAndOutside) {
  auto g = make_grid(7, 5);
  std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  for (int y = 0; y < 5; ++y) blocked[static_cast<std::size_t>(y) * 7 + 3] = 1;  // closed wall
  auto nf = navigation_function(g, blocked, cx(g, 0), cy(g, 0));
  for (int y = 0; y < 5; ++y)
    for (int x = 3; x < 7; ++x) EXPECT_EQ(nf.at(cx(g, x), cy(g, y)), kInfF);
  EXPECT_NEAR(nf.at(cx(g, 2), cy(g, 4)), units(14), 1e-6);
  EXPECT_EQ(nf.at(-0.01, 0.05), kInfF);  // outside the grid
  EXPECT_EQ(nf.at(0.05, 0.5), kInfF);
  EXPECT_EQ(nf.at(std::nan(""), 0.05), kInfF);
  // Diagonal gap only: two blocked cells touching at a corner close the way.
  std::vector<std::uint8_t> corner(g.cells.size(), 0);
  corner[1 * 7 + 0] = 1;
  corner[0 * 7 + 1] = 1;
  nf = navigation_function(g, corner, cx(g, 0), cy(g, 0));
  EXPECT_EQ(nf.at(cx(g, 1), cy(g, 1)), kInfF);
  // Robot outside the grid, or on a blocked cell: +inf everywhere.
  for (auto [rx, ry] :
       {std::pair{-1.0, 0.2}, std::pair{0.2, 0.55}, std::pair{std::nan(""), 0.2}, std::pair{0.35, 0.05}}) {
    nf = navigation_function(g, blocked, rx, ry);
    ASSERT_EQ(nf.distance.size(), g.cells.size());
    for (float v : nf.distance) EXPECT_EQ(v, kInfF) << rx << "," << ry;
  }
}

TEST(NavigationFunction, EmptyAndInconsistentInput) {
  world::Grid2D empty;
  const auto nf = navigation_function(empty, {}, 0.0, 0.0);
  EXPECT_TRUE(nf.distance.empty());
  EXPECT_EQ(nf.at(0.0, 0.0), kInfF);
  EXPECT_TRUE(inflate(empty, {}, 0.0, 0.0).empty());
  auto g = make_grid(4, 4);
  EXPECT_THROW(navigation_function(g, std::vector<std::uint8_t>(3, 0), 0.1, 0.1), std::invalid_argument);
  EXPECT_THROW(astar(g, std::vector<std::uint8_t>(3, 0), 0.1, 0.1, 0.2, 0.2), std::invalid_argument);
  g.cells.pop_back();
  EXPECT_THROW(inflate(g, {}, 0.1, 0.1), std::invalid_argument);
}

// --- Random seeded maps: NF and A* against reference searches ----------------------------------

struct RandomMap {
  world::Grid2D grid;
  std::vector<std::uint8_t> blocked;
};

RandomMap random_map(std::mt19937& rng, int w, int h) {
  RandomMap m{make_grid(w, h, 0.05, -0.5, 0.25), {}};
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double density = 0.1 + 0.3 * u(rng);
  m.blocked.assign(m.grid.cells.size(), 0);
  for (auto& b : m.blocked) b = u(rng) < density;
  // A few walls too, so that paths have to go around.
  std::uniform_int_distribution<int> px(0, w - 1), py(0, h - 1);
  for (int k = 0; k < 3; ++k) {
    const int x0 = px(rng), y0 = py(rng), len = px(rng);
    const bool horiz = u(rng) < 0.5;
    for (int t = 0; t < len; ++t) {
      const int x = horiz ? x0 + t : x0, y = horiz ? y0 : y0 + t;
      if (x < w && y < h) m.blocked[static_cast<std::size_t>(y) * w + x] = 1;
    }
  }
  return m;
}

bool allowed_step(const std::vector<std::uint8_t>& b, int w, int x, int y, int nx, int ny) {
  if (b[static_cast<std::size_t>(ny) * w + nx]) return false;
  if (nx != x && ny != y)
    return !b[static_cast<std::size_t>(y) * w + nx] && !b[static_cast<std::size_t>(ny) * w + x];
  return true;
}

// Bellman-Ford (sweeps to a fixed point) on the integer 3-4 weights.
std::vector<int> reference_chamfer(const RandomMap& m, int sx, int sy) {
  const int w = m.grid.width, h = m.grid.height;
  constexpr int kU = std::numeric_limits<int>::max() / 2;
  std::vector<int> d(m.grid.cells.size(), kU);
  if (m.blocked[static_cast<std::size_t>(sy) * w + sx]) return d;
  d[static_cast<std::size_t>(sy) * w + sx] = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        if (d[i] == kU) continue;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            if (!allowed_step(m.blocked, w, x, y, nx, ny)) continue;
            const int nd = d[i] + ((dx != 0 && dy != 0) ? 4 : 3);
            auto& dj = d[static_cast<std::size_t>(ny) * w + nx];
            if (nd < dj) {
              dj = nd;
              changed = true;
            }
          }
      }
  }
  return d;
}

// Plain Dijkstra on the Euclidean steps (res, res sqrt 2).
double reference_shortest(const RandomMap& m, int sx, int sy, int gx, int gy) {
  const int w = m.grid.width, h = m.grid.height;
  const double res = m.grid.resolution;
  std::vector<double> d(m.grid.cells.size(), std::numeric_limits<double>::infinity());
  using E = std::pair<double, std::size_t>;
  std::priority_queue<E, std::vector<E>, std::greater<E>> q;
  d[static_cast<std::size_t>(sy) * w + sx] = 0.0;
  q.emplace(0.0, static_cast<std::size_t>(sy) * w + sx);
  while (!q.empty()) {
    auto [c, i] = q.top();
    q.pop();
    if (c > d[i]) continue;
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        if (!allowed_step(m.blocked, w, x, y, nx, ny)) continue;
        const double nc = c + ((dx != 0 && dy != 0) ? res * std::sqrt(2.0) : res);
        const std::size_t j = static_cast<std::size_t>(ny) * w + nx;
        if (nc < d[j]) {
          d[j] = nc;
          q.emplace(nc, j);
        }
      }
  }
  return d[static_cast<std::size_t>(gy) * w + gx];
}

TEST(NavigationFunction, ExactOnRandomMaps) {
  std::mt19937 rng(20240517);
  for (int map = 0; map < 50; ++map) {
    const auto m = random_map(rng, 37, 23);
    std::uniform_int_distribution<int> px(0, 36), py(0, 22);
    const int sx = px(rng), sy = py(rng);
    const auto ref = reference_chamfer(m, sx, sy);
    const auto nf = navigation_function(m.grid, m.blocked, cx(m.grid, sx), cy(m.grid, sy));
    for (std::size_t i = 0; i < ref.size(); ++i) {
      if (ref[i] == std::numeric_limits<int>::max() / 2)
        ASSERT_EQ(nf.distance[i], kInfF) << "map " << map << " cell " << i;
      else
        ASSERT_NEAR(nf.distance[i], units(ref[i], 0.05), 1e-5) << "map " << map << " cell " << i;
    }
  }
}

TEST(AStar, RandomMapsNoBlockedCellNoCornerCutShortest) {
  std::mt19937 rng(7);
  const double kRatio = 3.0 * std::sqrt(2.0) / 4.0;  // sqrt 2 / (4/3): worst diagonal ratio
  int found = 0, none = 0;
  for (int map = 0; map < 50; ++map) {
    const auto m = random_map(rng, 41, 29);
    const int w = m.grid.width;
    std::uniform_int_distribution<int> px(0, w - 1), py(0, m.grid.height - 1);
    int sx, sy, gx, gy;
    do {
      sx = px(rng), sy = py(rng);
    } while (m.blocked[static_cast<std::size_t>(sy) * w + sx]);
    do {
      gx = px(rng), gy = py(rng);
    } while (m.blocked[static_cast<std::size_t>(gy) * w + gx]);
    const auto path =
        astar(m.grid, m.blocked, cx(m.grid, sx), cy(m.grid, sy), cx(m.grid, gx), cy(m.grid, gy));
    const auto nf = navigation_function(m.grid, m.blocked, cx(m.grid, sx), cy(m.grid, sy));
    const float nf_goal = nf.at(cx(m.grid, gx), cy(m.grid, gy));
    const double ref = reference_shortest(m, sx, sy, gx, gy);
    if (!path) {
      ++none;
      EXPECT_TRUE(std::isinf(ref)) << "map " << map;
      EXPECT_EQ(nf_goal, kInfF) << "map " << map;  // same connectivity
      continue;
    }
    ++found;
    const double res = m.grid.resolution;
    ASSERT_GE(path->points.size(), 1u);
    EXPECT_NEAR(path->points.front().x(), cx(m.grid, sx), 1e-9);
    EXPECT_NEAR(path->points.front().y(), cy(m.grid, sy), 1e-9);
    EXPECT_NEAR(path->points.back().x(), cx(m.grid, gx), 1e-9);
    EXPECT_NEAR(path->points.back().y(), cy(m.grid, gy), 1e-9);
    double sum = 0.0;
    for (std::size_t k = 0; k < path->points.size(); ++k) {
      const auto& p = path->points[k];
      const int x = static_cast<int>(std::floor((p.x() - m.grid.origin_x) / res));
      const int y = static_cast<int>(std::floor((p.y() - m.grid.origin_y) / res));
      ASSERT_FALSE(m.blocked[static_cast<std::size_t>(y) * w + x])
          << "map " << map << " enters a blocked cell";
      if (k == 0) continue;
      const auto& q = path->points[k - 1];
      const int qx = static_cast<int>(std::floor((q.x() - m.grid.origin_x) / res));
      const int qy = static_cast<int>(std::floor((q.y() - m.grid.origin_y) / res));
      ASSERT_LE(std::abs(x - qx), 1);
      ASSERT_LE(std::abs(y - qy), 1);
      ASSERT_TRUE(x != qx || y != qy);
      ASSERT_TRUE(allowed_step(m.blocked, w, qx, qy, x, y)) << "map " << map << " cuts a corner";
      sum += (p - q).norm();
    }
    EXPECT_NEAR(path->length, sum, 1e-9);
    EXPECT_GE(path->length + 1e-9, (path->points.back() - path->points.front()).norm());
    EXPECT_NEAR(path->length, ref, 1e-9) << "map " << map << ": not a shortest path";
    // NF (diagonal 4/3 res) <= A* length (diagonal sqrt 2 res) <= 3 sqrt 2 / 4 NF.
    ASSERT_TRUE(std::isfinite(nf_goal));
    EXPECT_LE(nf_goal, path->length + 1e-5) << "map " << map;
    EXPECT_LE(path->length, kRatio * nf_goal + 1e-5) << "map " << map;
  }
  std::printf("A*: %d paths found, %d maps without a path\n", found, none);
  EXPECT_GT(found, 25);
}

TEST(AStar, EdgeCases) {
  auto g = make_grid(7, 5);
  std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  auto p = astar(g, blocked, cx(g, 2), cy(g, 2), cx(g, 2), cy(g, 2));
  ASSERT_TRUE(p);
  EXPECT_EQ(p->points.size(), 1u);
  EXPECT_EQ(p->length, 0.0);
  p = astar(g, blocked, cx(g, 0), cy(g, 0), cx(g, 6), cy(g, 4));
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->length, 4 * kRes * std::sqrt(2.0) + 2 * kRes, 1e-12);
  EXPECT_EQ(p->points.size(), 7u);
  EXPECT_FALSE(astar(g, blocked, -0.05, 0.05, 0.25, 0.25));  // start outside
  EXPECT_FALSE(astar(g, blocked, 0.05, 0.05, 0.25, 0.55));   // goal outside
  blocked[2 * 7 + 2] = 1;
  EXPECT_FALSE(astar(g, blocked, cx(g, 2), cy(g, 2), cx(g, 0), cy(g, 0)));  // start blocked
  EXPECT_FALSE(astar(g, blocked, cx(g, 0), cy(g, 0), cx(g, 2), cy(g, 2)));  // goal blocked
  for (int y = 0; y < 5; ++y) blocked[static_cast<std::size_t>(y) * 7 + 4] = 1;
  EXPECT_FALSE(astar(g, blocked, cx(g, 0), cy(g, 0), cx(g, 6), cy(g, 0)));  // walled off
}

// --- Inflation --------------------------------------------------------------------------------

// A 3 x 3 m room at 5 cm, a 2-cell wall at y = 1.5 m with a centred door of door_m metres.
world::Grid2D door_room(double door_m) {
  auto g = make_grid(60, 60, 0.05);
  const int door = static_cast<int>(std::lround(door_m / 0.05));
  const int x0 = (60 - door) / 2;
  for (int y = 30; y < 32; ++y)
    for (int x = 0; x < 60; ++x)
      if (x < x0 || x >= x0 + door) g.cells[static_cast<std::size_t>(y) * 60 + x] = 1;
  return g;
}

TEST(Inflate, DoorWidths) {
  FootprintParams fp;  // 0.6 x 0.5 m footprint: radius hypot(0.3, 0.25) = 0.39 m, + 0.1 m margin
  fp.half_length = 0.3;
  fp.half_width = 0.25;
  fp.safety_margin = 0.1;
  for (auto [door, open] : {std::pair{0.4, false}, std::pair{1.2, true}}) {
    const auto g = door_room(door);
    const auto blocked = inflate(g, fp, 1.5, 0.5);
    const std::size_t centre = static_cast<std::size_t>(30) * 60 + 30;  // the door's middle
    EXPECT_EQ(blocked[centre] == 0, open) << door << " m door";
    const auto nf = navigation_function(g, blocked, 1.5, 0.5);
    EXPECT_EQ(std::isfinite(nf.at(1.5, 2.5)), open) << door << " m door";
    EXPECT_EQ(astar(g, blocked, 1.5, 0.5, 1.5, 2.5).has_value(), open) << door << " m door";
    if (open) {
      // Through the door: at least the straight 2 m, the wavefront bends around nothing here.
      EXPECT_NEAR(nf.at(1.525, 2.525), 2.0, 1e-5);
    }
  }
}

TEST(Inflate, RadiusUnknownAndFreeDisc) {
  // One occupied cell at (30, 30), 5 cm cells: r = 0.4905 m = 9.81 cells; a cell is blocked when
  // its centre distance - 0.5 < 9.81, so 10 cells along a row is blocked, 11 is not.
  auto g = make_grid(61, 61, 0.05);
  g.cells[30 * 61 + 30] = 1;
  FootprintParams fp;
  const double far = 0.2;  // the robot in the corner: its free disc does not reach the cell
  auto b = inflate(g, fp, far, far);
  EXPECT_EQ(b[30 * 61 + 30], 1);
  EXPECT_EQ(b[30 * 61 + 40], 1);
  EXPECT_EQ(b[30 * 61 + 41], 0);
  EXPECT_EQ(b[40 * 61 + 30], 1);
  EXPECT_EQ(b[19 * 61 + 30], 0);
  // Diagonal (7, 7): 9.90 - 0.5 = 9.40 < 9.81 blocked; (8, 7): 10.63 - 0.5 >= 9.81 free.
  EXPECT_EQ(b[37 * 61 + 37], 1);
  EXPECT_EQ(b[37 * 61 + 38], 0);
  int count = 0;
  for (auto v : b) count += v;
  EXPECT_GT(count, 300);
  EXPECT_LT(count, 400);  // about pi (10.31)^2 = 334 cells
  // Unknown cells: walkable by default; with unknown_blocked not walkable, but not inflated.
  auto u = make_grid(61, 61, 0.05);
  u.cells[30 * 61 + 30] = 2;
  EXPECT_EQ(inflate(u, fp, far, far)[30 * 61 + 30], 0);
  fp.unknown_blocked = true;
  const auto ub = inflate(u, fp, far, far);
  EXPECT_EQ(ub[30 * 61 + 30], 1);
  EXPECT_EQ(ub[30 * 61 + 31], 0);
  EXPECT_EQ(std::accumulate(ub.begin(), ub.end(), 0), 1);
  // ... except within free_radius of the robot: it cannot see under its own body.
  fp.free_radius = 0.5;
  EXPECT_EQ(inflate(u, fp, cx(u, 34), cy(u, 30))[30 * 61 + 30], 0);
  fp.free_radius = FootprintParams{}.free_radius;
  fp.unknown_blocked = false;
  // Free disc: the occupied cell 0.2 m from the robot is under it: ignored, nothing blocked.
  b = inflate(g, fp, cx(g, 34), cy(g, 30));
  for (auto v : b) EXPECT_EQ(v, 0);
  // ... and the robot standing on it: its own cell is an artefact too (it stands there), free,
  // with its disc: nothing blocked, as the reachable area takes it.
  b = inflate(g, fp, cx(g, 30), cy(g, 30));
  EXPECT_EQ(b[30 * 61 + 30], 0);
  for (auto v : b) EXPECT_EQ(v, 0);
  // Robot near a wall (0.3 m): its disc stays free, so the NF lets it step away from the wall.
  auto w = make_grid(61, 61, 0.05);
  for (int x = 0; x < 61; ++x) w.cells[30 * 61 + x] = 1;
  const double rx = cx(w, 30), ry = cy(w, 24);
  b = inflate(w, fp, rx, ry);
  EXPECT_EQ(b[24 * 61 + 30], 0);
  EXPECT_EQ(b[24 * 61 + 40], 1);  // same distance to the wall, outside the disc
  EXPECT_EQ(b[26 * 61 + 30], 1);  // in the disc but nearer the wall than the robot: never nearer
  EXPECT_EQ(b[22 * 61 + 30], 0);  // in the disc and farther: the way out
  const auto nf = navigation_function(w, b, rx, ry);
  EXPECT_TRUE(std::isfinite(nf.at(cx(w, 30), cy(w, 5))));
  EXPECT_EQ(nf.at(cx(w, 30), cy(w, 50)), kInfF);  // the far side of the wall
  // Occupied cells inside the disc do not open the wall: the wall beyond it still inflates.
  EXPECT_EQ(nf.at(cx(w, 30), cy(w, 32)), kInfF);
}

// --- Motion cost ------------------------------------------------------------------------------

TEST(MotionCost, WeightsAndPanWrap) {
  const auto g = make_grid(7, 5);
  const std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  const auto nf = navigation_function(g, blocked, cx(g, 0), cy(g, 0));
  const double deg = M_PI / 180.0;
  core::SensorConfiguration from{cx(g, 0), cy(g, 0), 170 * deg, 10 * deg};
  core::SensorConfiguration to{cx(g, 6), cy(g, 4), -170 * deg, -20 * deg};
  const double nf_to = nf.at(to.x, to.y);
  EXPECT_NEAR(nf_to, units(22), 1e-6);
  MotionWeights w;  // alpha_nf 1, pan/tilt 0 (the paper's exploration)
  EXPECT_NEAR(motion_cost(nf, from, to, w), nf_to, 1e-12);
  w = {2.0, 1.0, 0.0};  // pan 170 -> -170 degrees is 20 degrees, not 340
  EXPECT_NEAR(motion_cost(nf, from, to, w), 2.0 * nf_to + 20 * deg, 1e-9);
  w = {0.0, 0.0, 4.0};  // tilt 10 -> -20: 30 degrees, sqrt(4) * 30 degrees
  EXPECT_NEAR(motion_cost(nf, from, to, w), 2.0 * 30 * deg, 1e-9);
  w = {0.5, 3.0, 2.0};
  EXPECT_NEAR(motion_cost(nf, from, to, w),
              0.5 * nf_to + std::sqrt(3.0 * std::pow(20 * deg, 2) + 2.0 * std::pow(30 * deg, 2)), 1e-9);
  // The other way round wraps the same way.
  EXPECT_NEAR(motion_cost(nf, to, from, {0.0, 1.0, 0.0}), 20 * deg, 1e-9);
  // Unreachable (outside the grid) stays +inf, even with alpha_nf = 0.
  to.x = 5.0;
  EXPECT_EQ(motion_cost(nf, from, to, {0.0, 1.0, 1.0}), std::numeric_limits<double>::infinity());
}


// A contact blocks the cells near it that are no farther from it than the robot: the robot may
// step away from what it touched, never nearer, and its own cell stays open.
TEST(BlockContacts, NearerThanTheRobotBlocked) {
  const auto g = make_grid(40, 20, 0.05);  // 2 x 1 m, all free
  const auto cell = [&](double x, double y) {
    return static_cast<std::size_t>(std::floor(y / 0.05)) * 40 + static_cast<std::size_t>(std::floor(x / 0.05));
  };
  std::vector<std::uint8_t> blocked(g.cells.size(), 0);
  const double rx = 0.825, ry = 0.525;  // 0.2 m from the contact
  block_contacts(g, blocked, {Eigen::Vector2d(1.025, 0.525)}, 0.5, rx, ry);
  EXPECT_EQ(blocked[cell(rx, ry)], 0);            // the robot's own cell
  EXPECT_EQ(blocked[cell(0.925, 0.525)], 1);      // 0.1 m from the contact: nearer than the robot
  EXPECT_EQ(blocked[cell(1.175, 0.525)], 1);      // beyond it, 0.15 m: nearer than the robot too
  EXPECT_EQ(blocked[cell(0.675, 0.525)], 0);      // 0.35 m, farther than the robot: it may step away
  EXPECT_EQ(blocked[cell(1.625, 0.525)], 0);      // 0.6 m: beyond the radius
  std::size_t n = 0;
  for (auto b : blocked) n += b;
  EXPECT_GT(n, 10u);
  // No contact, no change; a mask of the wrong size is refused.
  std::vector<std::uint8_t> none(g.cells.size(), 0);
  block_contacts(g, none, {}, 0.5, rx, ry);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
  std::vector<std::uint8_t> wrong(3, 0);
  EXPECT_THROW(block_contacts(g, wrong, {Eigen::Vector2d(1, 0.5)}, 0.5, rx, ry), std::invalid_argument);
}

// A walk starts where the body stands, not at its cell's centre: a body 1 cm east of its cell's
// centre, walking east, with an unknown cell just behind its grown box, reaches that cell only
// when the walk first steps back to the centre.
TEST(WalkPoints, StartAndGoalExactlyNotTheirCellsCentres) {
  world::Grid2D g = make_grid(60, 40, 0.05);  // 3 x 2 m
  const Eigen::Vector2d from(1.035, 0.975), to(2.01, 0.98);
  auto path = astar(g, std::vector<std::uint8_t>(g.cells.size(), 0), from.x(), from.y(), to.x(), to.y());
  ASSERT_TRUE(path);
  ASSERT_GE(path->points.size(), 3u);
  EXPECT_NEAR(path->points.front().x(), 1.025, 1e-9);  // the cell's centre
  const auto pts = walk_points(*path, from, to);
  ASSERT_EQ(pts.size(), path->points.size());
  EXPECT_EQ(pts.front(), from);
  EXPECT_EQ(pts.back(), to);
  for (std::size_t k = 1; k + 1 < pts.size(); ++k) EXPECT_EQ(pts[k], path->points[k]);
  // The unknown cell [0.65, 0.70] x [0.95, 1.00], behind the body (its box grown by 3 cm reaches
  // back to x = 0.705 where it stands, to 0.695 at its cell's centre).
  g.cells[static_cast<std::size_t>(19) * 60 + 13] = static_cast<std::uint8_t>(world::Cell2D::kUnknown);
  const BodyBox body{0.30, 0.25, 0.03};
  auto sweep = [&](const std::vector<Eigen::Vector2d>& points) {
    std::vector<Eigen::Vector3d> poses;
    for (std::size_t k = 0; k + 1 < points.size(); ++k)  // a walk along the points, yaw 0, 1 cm samples
      for (int i = 0; i < 10; ++i) {
        const Eigen::Vector2d p = points[k] + (points[k + 1] - points[k]) * (i / 10.0);
        poses.emplace_back(p.x(), p.y(), 0.0);
      }
    return check_swept(g, poses, body, {Eigen::Vector3d(from.x(), from.y(), 0.0)});
  };
  EXPECT_FALSE(sweep(path->points).clear) << "the step back to the cell's centre reaches it";
  EXPECT_TRUE(sweep(pts).clear);
  // One cell: as it is.
  const auto one =
      walk_points(*astar(g, std::vector<std::uint8_t>(g.cells.size(), 0), 1.0, 0.98, 1.01, 0.99), from, to);
  EXPECT_EQ(one.size(), 1u);
}

// The body's way: a straight walk along x past an unknown cell beside it, a turn on the spot
// that sweeps the corners, the cells where the body was taken as free, kSeen as clear.
TEST(CheckSwept, WalkTurnAndWhereTheBodyWas) {
  world::Grid2D g = make_grid(60, 40, 0.05);  // 3 x 2 m
  const BodyBox body{0.30, 0.25, 0.0};
  std::vector<Eigen::Vector3d> walk;
  for (int k = 0; k <= 20; ++k) walk.emplace_back(0.5 + 0.05 * k, 1.0, 0.0);  // (0.5, 1) to (1.5, 1), yaw 0
  EXPECT_TRUE(check_swept(g, walk, body, {}).clear);
  // An unknown cell 0.27 m beside the way's middle: the body (0.25 half-width) does not reach it...
  auto at = [&](double x, double y) -> std::uint8_t& {
    return g.cells[static_cast<std::size_t>(std::floor(y / 0.05)) * 60 + static_cast<std::size_t>(std::floor(x / 0.05))];
  };
  at(1.0, 1.29) = static_cast<std::uint8_t>(world::Cell2D::kUnknown);  // cell [1.0, 1.05] x [1.25, 1.30]
  EXPECT_TRUE(check_swept(g, walk, body, {}).clear);
  // ...the body grown by 2 cm does, from the pose whose box first meets the cell.
  const SweptCheck grown = check_swept(g, walk, {0.30, 0.25, 0.02}, {});
  ASSERT_FALSE(grown.clear);
  ASSERT_EQ(grown.cells.size(), 1u);
  EXPECT_EQ(grown.unknown_cells, 1u);
  EXPECT_NEAR(grown.cells[0].centre.x(), 1.025, 1e-9);
  EXPECT_NEAR(grown.cells[0].centre.y(), 1.275, 1e-9);
  EXPECT_EQ(grown.cells[0].pose, 4u);  // x = 0.70: the grown front at 1.02 (at 0.65: 0.97), the cell from 1.0
  // A cell the box would cover, seen in part (kSeen): clear; occupied: counted as such.
  at(1.2, 1.1) = static_cast<std::uint8_t>(world::Cell2D::kSeen);
  EXPECT_TRUE(check_swept(g, walk, body, {}).clear);
  at(1.2, 1.1) = static_cast<std::uint8_t>(world::Cell2D::kOccupied);
  const SweptCheck occ = check_swept(g, walk, body, {});
  EXPECT_FALSE(occ.clear);
  EXPECT_EQ(occ.occupied_cells, 1u);
  EXPECT_EQ(occ.cells[0].state, world::Cell2D::kOccupied);
  // ...unless the body stood there (a pose of `clear` covers it).
  EXPECT_TRUE(check_swept(g, walk, body, {Eigen::Vector3d(1.2, 1.0, 0.0)}).clear);
  at(1.2, 1.1) = static_cast<std::uint8_t>(world::Cell2D::kFree);
  // A turn on the spot at (2.0, 1.0) by 90 degrees sweeps the corners' circle (0.39 m): on a 2 cm
  // grid, the unknown cell [2.26, 2.28] x [1.26, 1.28] lies outside the box at both ends (yaw 0: y
  // up to 1.25, yaw 90: x up to 2.25), and the front corner passes through it.
  g = make_grid(150, 100, 0.02);
  g.cells[static_cast<std::size_t>(63) * 150 + 113] = static_cast<std::uint8_t>(world::Cell2D::kUnknown);
  std::vector<Eigen::Vector3d> turn;
  for (int k = 0; k <= 18; ++k) turn.emplace_back(2.0, 1.0, k * M_PI / 36);
  EXPECT_TRUE(check_swept(g, {turn.front()}, body, {}).clear);
  EXPECT_TRUE(check_swept(g, {turn.back()}, body, {}).clear);
  const SweptCheck t = check_swept(g, turn, body, {});
  EXPECT_FALSE(t.clear);
  EXPECT_GT(t.cells[0].pose, 0u);
  EXPECT_LT(t.cells[0].pose, turn.size() - 1);
  // Off the grid: nothing to cover; a non-finite pose is an error.
  EXPECT_TRUE(check_swept(g, {Eigen::Vector3d(-5, -5, 0)}, body, {}).clear);
  EXPECT_THROW(check_swept(g, {Eigen::Vector3d(std::nan(""), 1, 0)}, body, {}), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::navigation
