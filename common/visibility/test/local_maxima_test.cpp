// Local maxima against the window-scanning reference, the pan wrap-around of the window, the
// reachable area (inflation, robot outside the map or in an obstacle), the boundary tracker
// against a full rescan, and the pictures.
#include "vsearch/visibility/boundary_tracker.hpp"
#include "vsearch/visibility/local_maxima.hpp"
#include "vsearch/visibility/pictures.hpp"
#include "vsearch/visibility/reachable.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <tuple>

namespace vsearch::visibility {
namespace {

constexpr int kZero = 32768;

ConfigGrid grid(int nx, int ny) {
  ConfigGrid g;
  g.resolution = 0.05;
  g.key_x0 = kZero;
  g.key_y0 = kZero;
  g.nx = nx;
  g.ny = ny;
  return g;
}

VisibilityParams params() {
  VisibilityParams p;
  p.rmin = 0.1;
  p.rmax = 0.5;
  p.z_head = 0.5;
  p.n_pan = 12;
  p.n_tilt = 6;
  return p;
}

bool same(const std::vector<Candidate>& a, const std::vector<Candidate>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tie(a[i].ix, a[i].iy, a[i].k, a[i].j, a[i].visibility) !=
        std::tie(b[i].ix, b[i].iy, b[i].k, b[i].j, b[i].visibility))
      return false;
  return true;
}

TEST(LocalMaxima, EqualsReferenceOnRandomMaps) {
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    const ConfigGrid g = grid(26, 19);
    std::uniform_int_distribution<int> x(kZero - 5, kZero + 30), y(kZero - 5, kZero + 23), z(kZero, kZero + 18);
    std::vector<VoxelKey> voxels;
    for (int i = 0; i < 120; ++i) voxels.push_back({x(rng), y(rng), z(rng)});
    VisibilityMap m(params(), g);
    m.compute(voxels);
    std::vector<std::uint8_t> reachable(g.cells(), 1);
    if (seed > 1)
      for (std::size_t c = 0; c < reachable.size(); ++c) reachable[c] = (rng() % 5) != 0;
    const auto fast = local_maxima(m, reachable);
    const auto ref = local_maxima_reference(m, reachable);
    EXPECT_TRUE(same(fast, ref)) << "seed " << seed << ": " << fast.size() << " vs " << ref.size();
    ASSERT_FALSE(fast.empty());
    for (std::size_t i = 1; i < fast.size(); ++i) EXPECT_GE(fast[i - 1].visibility, fast[i].visibility);
    for (const auto& c : fast) {
      EXPECT_TRUE(reachable[static_cast<std::size_t>(c.iy) * g.nx + c.ix]);
      EXPECT_GT(c.visibility, 0u);
    }
    // Wider windows take the general path.
    LocalMaximaParams wide;
    wide.window_xy = 5;
    wide.window_orientation = 5;
    EXPECT_TRUE(same(local_maxima(m, reachable, wide), local_maxima_reference(m, reachable, wide))) << "seed " << seed;
    // Far fewer candidates than configurations.
    EXPECT_LT(fast.size() * 20, m.configurations());
  }
}

// The rows cut into shares for 1, 2, 3 or 8 threads (shares of one window's rows and fewer
// threads than asked where the box is short): the reference's candidates, in its order.
TEST(LocalMaxima, EveryThreadCountGivesTheReferencesCandidates) {
  std::mt19937 rng(4);
  for (int ny : {12, 47}) {
    const ConfigGrid g = grid(21, ny);
    std::uniform_int_distribution<int> x(kZero - 5, kZero + 25), y(kZero - 5, kZero + ny + 4),
        z(kZero, kZero + 18);
    std::vector<VoxelKey> voxels;
    for (int i = 0; i < 40 * ny / 4; ++i) voxels.push_back({x(rng), y(rng), z(rng)});
    VisibilityMap m(params(), g);
    m.compute(voxels);
    std::vector<std::uint8_t> reachable(g.cells(), 1);
    for (std::size_t c = 0; c < reachable.size(); ++c) reachable[c] = (rng() % 4) != 0;
    const auto ref = local_maxima_reference(m, reachable);
    ASSERT_GT(ref.size(), 10u);
    for (int threads : {1, 2, 3, 8}) {
      LocalMaximaParams p;
      p.threads = threads;
      EXPECT_TRUE(same(local_maxima(m, reachable, p), ref)) << threads << " threads, " << ny << " rows";
    }
  }
  LocalMaximaParams bad;
  bad.threads = -1;
  VisibilityMap m(params(), grid(3, 3));
  EXPECT_THROW(local_maxima(m, {}, bad), std::invalid_argument);
}

// One voxel on the +x axis: its four configurations tie (pan bins 0 and n - 1 across the wrap,
// two tilt bins); with a 3-bin window one survives per cell, in index order.
TEST(LocalMaxima, PanWindowWrapsAround) {
  VisibilityParams p = params();
  const ConfigGrid g = grid(1, 1);
  VisibilityMap m(p, g);
  m.compute({{kZero + 6, kZero, kZero + 9}});
  const auto c = local_maxima(m, {});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].k, 0);  // bins 0 and 11 tie; 11 is in 0's window only through the wrap
  LocalMaximaParams one;
  one.window_orientation = 1;
  EXPECT_EQ(local_maxima(m, {}, one).size(), 4u);
  EXPECT_TRUE(same(local_maxima_reference(m, {}), c));
}

// Visibilities over 16 bits take the 32-bit path: the same candidates as the reference.
TEST(LocalMaxima, LargeVisibilitiesTakeTheWidePath) {
  const ConfigGrid g = grid(12, 9);
  VisibilityMap m(params(), g);
  std::vector<VoxelKey> voxels(70000, VoxelKey{kZero + 6, kZero + 4, kZero + 9});  // one voxel, counted 70000 times
  voxels.push_back({kZero + 1, kZero + 1, kZero + 5});
  m.compute(voxels);
  const auto c = local_maxima(m, {});
  ASSERT_FALSE(c.empty());
  EXPECT_GE(c.front().visibility, 70000u);
  EXPECT_TRUE(same(c, local_maxima_reference(m, {})));
}

TEST(LocalMaxima, ClustersSumOrientationsOverTheReachableArea) {
  const ConfigGrid g = grid(8, 5);
  VisibilityMap m(params(), g);
  m.compute({{kZero + 4, kZero + 2, kZero + 9}, {kZero + 1, kZero + 4, kZero + 4}});
  std::vector<std::uint8_t> reachable(g.cells(), 1);
  reachable[3] = 0;
  const auto cl = clusters(m, reachable);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      std::uint64_t sum = 0;
      for (int k = 0; k < m.pan_bins(); ++k)
        for (int j = 0; j < m.tilt_bins(); ++j) sum += m.at(ix, iy, k, j);
      const std::size_t cell = static_cast<std::size_t>(iy) * g.nx + ix;
      EXPECT_EQ(cl[cell], reachable[cell] ? sum : 0u);
    }
}

// A 2D map 40 x 20 cells at 5 cm: free, a wall across x = 20 with a door of `door` cells.
world::Grid2D room(int door) {
  world::Grid2D g;
  g.resolution = 0.05;
  g.origin_x = 0.0;
  g.origin_y = 0.0;
  g.width = 40;
  g.height = 20;
  g.cells.assign(800, 0);
  for (int y = 0; y < 20; ++y)
    if (y < 8 || y >= 8 + door) g.cells[y * 40 + 20] = 1;
  return g;
}

TEST(Reachable, InflationClosesNarrowDoors) {
  const ConfigGrid cg = ConfigGrid::covering(0.05, 0.025, 0.025, 1.975, 0.975);
  ASSERT_EQ(cg.nx, 40);
  ReachableParams p;
  p.footprint_radius = 0.1;
  p.safety_margin = 0.05;  // 0.15 m clear of the wall cells' edges: a 0.25 m door is too narrow
  const auto wide = reachable_area(room(10), cg, 0.3, 0.5, p);
  ASSERT_TRUE(wide.ok()) << wide.error;
  const auto narrow = reachable_area(room(5), cg, 0.3, 0.5, p);
  ASSERT_TRUE(narrow.ok()) << narrow.error;
  auto at = [&](const ReachableArea& a, double x, double y) {
    int ix, iy;
    EXPECT_TRUE(cg.cell_of(x, y, ix, iy));
    return a.mask[static_cast<std::size_t>(iy) * cg.nx + ix] != 0;
  };
  EXPECT_TRUE(at(wide, 1.6, 0.5)) << "through the wide door";
  EXPECT_FALSE(at(narrow, 1.6, 0.5)) << "the narrow door is closed by the inflation";
  EXPECT_TRUE(at(narrow, 0.6, 0.5));
  EXPECT_FALSE(at(wide, 1.0, 0.2)) << "the wall itself";
  EXPECT_FALSE(at(wide, 0.93, 0.2)) << "within the inflation of the wall";
  EXPECT_LT(narrow.cells, wide.cells);
}

TEST(Reachable, RobotOutsideTheMapIsAnErrorOnAnOccupiedCellItIsNot) {
  const ConfigGrid cg = ConfigGrid::covering(0.05, 0.025, 0.025, 1.975, 0.975);
  const auto out = reachable_area(room(10), cg, 5.0, 0.5);
  EXPECT_FALSE(out.ok());
  EXPECT_EQ(out.kind, ReachableArea::Error::kOutsideMap);
  EXPECT_NE(out.error.find("outside the map"), std::string::npos) << out.error;
  EXPECT_EQ(out.cells, 0u);
  const auto nan = reachable_area(room(10), cg, std::nan(""), 0.5);
  EXPECT_NE(nan.error.find("outside the map"), std::string::npos) << nan.error;
  // Standing on a cell the map says occupied (the wall's row): the robot is there, so the cell is
  // an artefact: reachable, with the cells it can step to.
  const auto wall = reachable_area(room(10), cg, 1.025, 0.1);
  ASSERT_TRUE(wall.ok()) << wall.error;
  EXPECT_GE(wall.cells, 1u);
}

// Unknown cells are walkable within the blind radius around the robot only (or everywhere
// with unknown_walkable).
TEST(Reachable, UnknownIsWalkableOnlyWhereTheRobotCannotSee) {
  world::Grid2D g = room(10);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 40; ++x)
      if (std::abs(x - 6) <= 1 && std::abs(y - 10) <= 1) g.cells[y * 40 + x] = 2;
  for (int y = 0; y < 20; ++y) g.cells[y * 40 + 12] = 2;  // an unknown strip
  const ConfigGrid cg = ConfigGrid::covering(0.05, 0.025, 0.025, 1.975, 0.975);
  ReachableParams known_only;
  known_only.footprint_radius = 0.1;
  known_only.safety_margin = 0.05;
  known_only.blind_radius = 0.1;
  const auto a = reachable_area(g, cg, 0.325, 0.525, known_only);
  ASSERT_TRUE(a.ok()) << a.error;
  EXPECT_TRUE(a.mask[10 * 40 + 6]);
  EXPECT_TRUE(a.mask[10 * 40 + 3]);
  EXPECT_FALSE(a.mask[10 * 40 + 15]) << "beyond the unknown strip";
  // Only obstacles block: the strip is crossed; or the strip is in the blind radius.
  ReachableParams p = known_only;
  p.unknown_walkable = true;
  const auto b = reachable_area(g, cg, 0.325, 0.525, p);
  ASSERT_TRUE(b.ok()) << b.error;
  EXPECT_TRUE(b.mask[10 * 40 + 15]);
  p = known_only;
  p.blind_radius = 0.5;
  const auto c = reachable_area(g, cg, 0.325, 0.525, p);
  EXPECT_TRUE(c.mask[10 * 40 + 15]);
  EXPECT_FALSE(c.mask[1 * 40 + 12]) << "the strip beyond the blind radius";
}

// Floor merely shadowed (a band of unknown or partly seen cells) does not close the way to the
// free floor beyond with a bridge: the free cells beyond join the area, the band's cells do not,
// a band wider than two bridges still closes it, and a band through an obstacle's inflation is
// no way either.
TEST(Reachable, ABridgeCrossesShadowedFloorToTheFreeFloorBeyond) {
  const ConfigGrid cg = ConfigGrid::covering(0.05, 0.025, 0.025, 1.975, 0.975);
  ReachableParams p;
  p.footprint_radius = 0.1;
  p.safety_margin = 0.05;
  p.blind_radius = 0.1;
  auto banded = [](int from, int to, world::Cell2D kind) {
    world::Grid2D g = room(20);  // the wall's door spans the whole height: no wall
    for (int y = 0; y < 20; ++y) {
      g.cells[y * 40 + 20] = 0;
      for (int x = from; x <= to; ++x) g.cells[y * 40 + x] = static_cast<std::uint8_t>(kind);
    }
    return g;
  };
  const auto narrow = banded(12, 15, world::Cell2D::kUnknown);  // 0.2 m of unknown
  EXPECT_FALSE(reachable_area(narrow, cg, 0.325, 0.525, p).mask[10 * 40 + 30]) << "no bridge: closed";
  p.bridge = 0.3;
  const auto a = reachable_area(narrow, cg, 0.325, 0.525, p);
  ASSERT_TRUE(a.ok()) << a.error;
  EXPECT_TRUE(a.mask[10 * 40 + 30]) << "the free floor beyond the band";
  EXPECT_FALSE(a.mask[10 * 40 + 13]) << "the band itself is no candidate's place";
  EXPECT_TRUE(reachable_area(banded(12, 15, world::Cell2D::kSeen), cg, 0.325, 0.525, p).mask[10 * 40 + 30])
      << "partly seen floor is bridged as unknown is";
  EXPECT_FALSE(
      reachable_area(banded(10, 25, world::Cell2D::kUnknown), cg, 0.325, 0.525, p).mask[10 * 40 + 30])
      << "0.8 m of unknown is more than two bridges of 0.3 m";
  // An obstacle in the band (a table leg seen): the band is crossed where it is clear of it only.
  world::Grid2D leg = narrow;
  for (int y = 0; y < 20; ++y) leg.cells[y * 40 + 14] = 1;  // a wall inside the band, the whole height
  EXPECT_FALSE(reachable_area(leg, cg, 0.325, 0.525, p).mask[10 * 40 + 30]) << "through an obstacle";
}

// Obstacle cells under the robot's footprint are sensor artefacts: ignored (its own cell too).
TEST(Reachable, ObstaclesUnderTheRobotAreIgnored) {
  world::Grid2D g = room(10);
  g.cells[10 * 40 + 8] = 1;  // 0.1 m from the robot at cell (6, 10)
  const ConfigGrid cg = ConfigGrid::covering(0.05, 0.025, 0.025, 1.975, 0.975);
  ReachableParams p;
  p.footprint_radius = 0.15;
  p.safety_margin = 0.05;
  const auto a = reachable_area(g, cg, 0.325, 0.525, p);
  ASSERT_TRUE(a.ok()) << a.error;
  EXPECT_TRUE(a.mask[10 * 40 + 8]);
  EXPECT_TRUE(a.mask[10 * 40 + 16]) << "not inflated either";
  g.cells[10 * 40 + 6] = 1;  // its own cell
  const auto b = reachable_area(g, cg, 0.325, 0.525, p);
  ASSERT_TRUE(b.ok()) << b.error;
  EXPECT_EQ(b.mask, a.mask) << "the robot's own cell is an artefact like the others under it";
}

// A robot in the first column of the 2D map whose origin's metres round above its position
// (1.2000000000000002 for key 24 at 5 cm): still that column.
TEST(Reachable, TheRobotsCellComesFromTheVoxelColumnNotFromRounding) {
  world::Grid2D g = room(10);
  g.origin_x = 24 * 0.05;
  g.origin_y = 60 * 0.05;
  ASSERT_GT(g.origin_x, 1.2);
  const ConfigGrid cg = ConfigGrid::covering(0.05, 1.225, 3.025, 3.175, 3.975);
  ReachableParams p;
  p.footprint_radius = 0.05;
  p.safety_margin = 0.0;
  const auto a = reachable_area(g, cg, 1.2, 3.5, p);
  ASSERT_TRUE(a.ok()) << a.error;
  EXPECT_EQ(a.mask[0], 1) << "config cell (0, 0) is 2D cell (0, 0)";
}

// A tracker's boundary voxels in key order, and those of a full rescan of the map.
std::vector<VoxelKey> sorted_voxels(const BoundaryTracker& t) {
  auto v = t.voxels();
  std::sort(v.begin(), v.end(), [](const VoxelKey& p, const VoxelKey& q) {
    return std::tie(p.x, p.y, p.z) < std::tie(q.x, q.y, q.z);
  });
  return v;
}
std::vector<VoxelKey> full_rescan(const world::OccupancyMap& map) {
  BoundaryTracker full;
  full.reset(map);
  return sorted_voxels(full);
}

TEST(BoundaryTracker, UpdatesEqualAFullRescan) {
  world::OccupancyMap map;
  BoundaryTracker tracker;
  tracker.reset(map);
  EXPECT_EQ(tracker.size(), 0u);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int view = 0; view < 6; ++view) {
    std::vector<Eigen::Vector3f> pts;
    for (int i = 0; i < 400; ++i) pts.push_back({2.0f + 0.3f * u(rng), 1.5f * u(rng), 1.0f + u(rng)});
    const auto delta = map.insert_cloud({0.2 * view, 0.1 * view, 1.0}, pts, 5.0);
    const std::size_t before = tracker.size();
    const auto change = tracker.update(map, delta);
    EXPECT_EQ(tracker.size(), before + change.added.size() - change.removed.size());
    const auto a = sorted_voxels(tracker), b = full_rescan(map);
    ASSERT_EQ(a.size(), b.size()) << "view " << view;
    EXPECT_TRUE(a == b) << "view " << view;
  }
  EXPECT_GT(tracker.size(), 100u);
}

// A delta scattered over 150 x 150 m (its box far larger than it) takes the octree's states: the
// same set as a full rescan, as a compact delta's dense copy gives.
TEST(BoundaryTracker, AScatteredDeltaEqualsAFullRescan) {
  world::OccupancyMap map;
  BoundaryTracker tracker;
  tracker.reset(map);
  for (int step = 0; step < 3; ++step) {
    world::MapDelta d;
    d.base_version = map.version();
    d.version = map.version() + 1;
    d.resolution = map.resolution();
    for (int i = 0; i < 40; ++i) {
      world::VoxelUpdate v;
      const int spread = step == 1 ? 3000 : 20;  // step 1: 150 m apart at 5 cm
      v.key = octomap::OcTreeKey(static_cast<octomap::key_type>(32768 + (i % 2) * spread + i % 5),
                                 static_cast<octomap::key_type>(32768 + (i / 2 % 2) * spread + i % 3),
                                 static_cast<octomap::key_type>(32768 + i % 4));
      v.state = i % 3 == 0 ? world::VoxelState::kOccupied : world::VoxelState::kFree;
      v.log_odds = octomap::logodds(v.state == world::VoxelState::kOccupied ? map.params().clamp_max
                                                                            : map.params().clamp_min);
      d.voxels.push_back(v);
    }
    map.apply_delta(d);
    tracker.update(map, d);
    const auto a = sorted_voxels(tracker), b = full_rescan(map);
    EXPECT_TRUE(a == b) << "step " << step;
    EXPECT_GT(a.size(), 10u) << "step " << step;
  }
}

TEST(Pictures, WritesTwoPngs) {
  const ConfigGrid g = grid(30, 20);
  VisibilityMap m(params(), g);
  m.compute({{kZero + 10, kZero + 10, kZero + 9}, {kZero + 20, kZero + 5, kZero + 3}});
  const auto cand = local_maxima(m, {});
  world::Grid2D obstacles = room(10);
  PictureInputs in;
  in.map = &m;
  in.obstacles = &obstacles;
  in.candidates = &cand;
  in.robot_x = 0.5;
  in.robot_y = 0.5;
  const auto dir = std::filesystem::temp_directory_path() / ("vsearch-pictures-" + std::to_string(::getpid()));
  const auto files = write_pictures(dir.string(), in);
  ASSERT_EQ(files.size(), 2u);
  for (const auto& f : files) {
    std::ifstream s(f, std::ios::binary);
    char sig[4] = {};
    s.read(sig, 4);
    EXPECT_EQ(std::string(sig, 4), "\x89PNG") << f;
    // Right of the map (30 cells at 4 pixels, 10 in): a colour bar, red at its top, blue at its
    // bottom, in a white frame.
    const cv::Mat img = cv::imread(f, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << f;
    ASSERT_GT(img.cols, 10 + 30 * 4 + 40) << f;
    int top = -1, bottom = -1, coloured = 0;
    for (int r = 0; r < img.rows; ++r)
      for (int c = 10 + 30 * 4 + 1; c < img.cols; ++c) {
        const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
        if (std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) < 60) continue;  // white, black, grey
        ++coloured;
        if (top < 0) top = r;
        bottom = r;
      }
    EXPECT_GT(coloured, 20 * 150) << f;
    ASSERT_GE(top, 0) << f;
    const auto bar_colour = [&](int r) {
      for (int c = 10 + 30 * 4 + 1; c < img.cols; ++c) {
        const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
        if (std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) >= 60) return p;
      }
      return cv::Vec3b();
    };
    EXPECT_GT(bar_colour(top + 1)[2], bar_colour(top + 1)[0] + 60) << f;        // red at the top
    EXPECT_GT(bar_colour(bottom - 1)[0], bar_colour(bottom - 1)[2] + 60) << f;  // blue at the bottom
    EXPECT_EQ(img.at<cv::Vec3b>(2, img.cols - 2), cv::Vec3b(255, 255, 255)) << f;
  }
  std::filesystem::remove_all(dir);
  EXPECT_THROW(write_pictures("/proc/no/such/dir", in), std::runtime_error);
}

}  // namespace
}  // namespace vsearch::visibility
