// The report's pictures read back: the top view's map colours, path and frustums, its size
// whatever the map's, its scale bar, legend and search markers, the "no map" picture, the heat
// map's hottest cell and colour bar, the progress plot's lines and legend, the CSV's lines, and
// unwritable files.
#include "vsearch/report/pictures.hpp"
#include "vsearch/report/heat_map.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace vsearch::report {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUnwritable = "/proc/no/such/dir/out";

// A fresh directory of its own for each test, removed after it.
class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vsearch-report-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
};

// 4 m x 3 m at 0.1 m: walls all round, free inside, an unknown patch in the north-east.
world::Grid2D room() {
  world::Grid2D g;
  g.resolution = 0.1;
  g.origin_x = -1.0;
  g.origin_y = -2.0;
  g.width = 40;
  g.height = 30;
  g.cells.assign(g.width * g.height, static_cast<std::uint8_t>(world::Cell2D::kFree));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      auto& c = g.cells[y * g.width + x];
      if (x == 0 || y == 0 || x == g.width - 1 || y == g.height - 1)
        c = static_cast<std::uint8_t>(world::Cell2D::kOccupied);
      else if (x >= 30 && y >= 20)
        c = static_cast<std::uint8_t>(world::Cell2D::kUnknown);
    }
  return g;
}

std::vector<ViewRecord> mission() {
  return {{1, 0.0, -1.0, 0.0, -0.3, 90.0, 80.0, 0.0},
          {2, 1.5, -1.0, M_PI / 2, -0.2, 70.0, -1.0, 1.5},
          {3, 1.5, 0.0, M_PI, 0.0, 55.0, 40.0, 2.5}};
}

cv::Vec3b bgr(const cv::Mat& img, double col, double row) {
  return img.at<cv::Vec3b>(static_cast<int>(row), static_cast<int>(col));
}

int count_colour(const cv::Mat& img, cv::Vec3b colour) {
  int n = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
      if (std::abs(p[0] - colour[0]) + std::abs(p[1] - colour[1]) + std::abs(p[2] - colour[2]) < 12) ++n;
    }
  return n;
}

// Text is anti-aliased: its pixels are dark rather than black.
int count_dark(const cv::Mat& img) {
  int n = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
      if (p[0] < 100 && p[1] < 100 && p[2] < 100) ++n;
    }
  return n;
}

TEST_F(ReportTest, TopViewDrawsMapPathAndFrustums) {
  TopViewStyle style;
  style.pixels_per_cell = 4;  // 40 pixels a metre
  const std::vector<Eigen::Vector2d> path{{0.0, -1.0}, {1.5, -1.0}, {1.5, 0.0}};
  const std::string png = file("top.png");
  const MapPicture pic = write_top_view(png, room(), mission(), path, style);
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, pic.width);
  EXPECT_EQ(img.rows, pic.height);
  EXPECT_EQ(pic.map.width, 160);
  EXPECT_EQ(pic.map.height, 120);
  EXPECT_DOUBLE_EQ(pic.pixels_per_metre, 40.0);
  // The map's min corner is the map area's bottom left.
  EXPECT_NEAR(pic.pixel(-1.0, -2.0).x(), pic.map.x, 1e-9);
  EXPECT_NEAR(pic.pixel(-1.0, -2.0).y(), pic.map.y + pic.map.height, 1e-9);
  const auto at = [&](double x, double y) {
    const Eigen::Vector2d p = pic.pixel(x, y);
    return bgr(img, p.x(), p.y());
  };

  const cv::Vec3b on_path = at(0.75, -1.0);  // mid first leg
  EXPECT_GT(on_path[0], 150);                // blue
  EXPECT_LT(on_path[2], 60);
  const cv::Vec3b wall = at(-0.97, -0.5);  // west wall
  for (int i = 0; i < 3; ++i) EXPECT_LT(wall[i], 60);
  const cv::Vec3b free = at(1.5, 0.6);  // no frustum reaches it
  for (int i = 0; i < 3; ++i) EXPECT_GT(free[i], 200);
  const cv::Vec3b unknown = at(2.7, 0.8);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(unknown[i], 128, 5);
  const cv::Vec3b in_frustum = at(0.5, -0.9);    // view 1's wedge
  EXPECT_GT(in_frustum[2], in_frustum[0] + 40);  // tinted orange
}

// A grid of w x h cells at res, free inside a wall of one cell.
world::Grid2D walled(int w, int h, double res) {
  world::Grid2D g;
  g.resolution = res;
  g.width = w;
  g.height = h;
  g.cells.assign(static_cast<std::size_t>(w) * h, static_cast<std::uint8_t>(world::Cell2D::kFree));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (x == 0 || y == 0 || x == w - 1 || y == h - 1)
        g.cells[static_cast<std::size_t>(y) * w + x] = static_cast<std::uint8_t>(world::Cell2D::kOccupied);
  return g;
}

TEST_F(ReportTest, TopViewIsAboutTwelveHundredPixelsWideWhateverTheMap) {
  // The lab (12 x 6 m at 5 cm), its known part, a small room, a tall map, a huge map.
  const std::vector<std::pair<int, int>> sizes{{240, 120}, {157, 100}, {40, 30}, {60, 400}, {4000, 2400}};
  for (const auto& [w, h] : sizes) {
    world::Grid2D g = walled(w, h, 0.05);
    const std::string png = file("size.png");
    const MapPicture pic = write_top_view(png, g, mission(), {});
    const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, pic.width);
    EXPECT_EQ(img.rows, pic.height);
    EXPECT_LE(pic.map.height, 1400) << w << " x " << h;
    EXPECT_LE(pic.map.width, 1200) << w << " x " << h;
    if (w > h) {  // a wide map fills the width
      EXPECT_GE(img.cols, 1000) << w << " x " << h;
      EXPECT_LE(img.cols, 1400) << w << " x " << h;
    }
    EXPECT_NEAR(pic.pixels_per_metre * 0.05 * w, pic.map.width, 1.0) << w << " x " << h;
    // The one-cell walls stay dark, also where a pixel covers several cells (the huge map).
    const cv::Vec3b west = bgr(img, pic.map.x, pic.map.y + pic.map.height / 2);
    EXPECT_LT(west[0], 60) << w << " x " << h;
    const cv::Vec3b inside = bgr(img, pic.map.x + pic.map.width / 3, pic.map.y + pic.map.height / 3);
    EXPECT_GT(inside[0], 200) << w << " x " << h;
  }
  // Whole pixels a cell where they cost little: 240 cells at 5 pixels.
  EXPECT_DOUBLE_EQ(map_pixels_per_cell(240, 120), 5.0);
  EXPECT_DOUBLE_EQ(map_pixels_per_cell(40, 30), 30.0);
  EXPECT_DOUBLE_EQ(map_pixels_per_cell(10, 10), 32.0);  // capped
  EXPECT_NEAR(map_pixels_per_cell(4000, 100), 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(map_pixels_per_cell(40, 30, 3.0), 3.0);  // given: taken
}

TEST_F(ReportTest, TopViewHasScaleBarLegendAndSearchMarkers) {
  world::Grid2D lab = walled(240, 120, 0.05);  // 12 x 6 m
  TopViewStyle style;
  style.target = Eigen::Vector2d(9.0, 4.0);
  style.found = Eigen::Vector2d(3.0, 2.0);
  style.caption = "no map: the ground truth's outline";
  const std::vector<Eigen::Vector2d> path{{2.0, 1.0}, {6.0, 1.0}};
  std::vector<ViewRecord> views{{1, 2.0, 1.0, 0.0, 0.0, 90, -1, 0}, {2, 6.0, 1.0, M_PI / 2, 0.0, 80, -1, 4}};
  const std::string png = file("lab.png");
  const MapPicture pic = write_top_view(png, lab, views, path, style);
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());

  // The scale bar: under the map, 1, 2 or 5 times a power of ten metres long, black and white.
  EXPECT_GE(pic.scale_bar.y, pic.map.y + pic.map.height);
  const double bar_m = pic.scale_bar.width / pic.pixels_per_metre;
  const double mantissa = bar_m / std::pow(10.0, std::floor(std::log10(bar_m) + 1e-9));
  EXPECT_TRUE(std::abs(mantissa - 1) < 0.02 || std::abs(mantissa - 2) < 0.04 || std::abs(mantissa - 5) < 0.1)
      << bar_m << " m";
  EXPECT_GE(pic.scale_bar.width, 60);
  const cv::Mat bar = img(cv::Rect(pic.scale_bar.x + 2, pic.scale_bar.y + 2, pic.scale_bar.width - 4, 4));
  EXPECT_GT(count_colour(bar, {0, 0, 0}), 10);
  EXPECT_GT(count_colour(bar, {255, 255, 255}), 10);

  // The legend strip: the map's three greys, the path's blue, the start's green, the target's
  // magenta; its text (dark pixels).
  ASSERT_GT(pic.legend.width, 0);
  ASSERT_LE(pic.legend.y + pic.legend.height, img.rows);
  const cv::Mat legend = img(cv::Rect(pic.legend.x, pic.legend.y, pic.legend.width, pic.legend.height));
  EXPECT_GT(count_colour(legend, {225, 225, 225}), 50);
  EXPECT_GT(count_colour(legend, {30, 30, 30}), 50);
  EXPECT_GT(count_colour(legend, {128, 128, 128}), 50);
  EXPECT_GT(count_colour(legend, {220, 80, 0}), 20);
  EXPECT_GT(count_colour(legend, {0, 170, 0}), 5);
  EXPECT_GT(count_colour(legend, {230, 0, 230}), 10);
  EXPECT_GT(count_dark(legend), 400);

  // The target's magenta at its true position, the found ring's white 16 pixels around its own.
  const Eigen::Vector2d t = pic.pixel(9.0, 4.0);
  const cv::Vec3b target = bgr(img, t.x(), t.y());
  EXPECT_GT(target[0], 180);
  EXPECT_LT(target[1], 60);
  EXPECT_GT(target[2], 180);
  const Eigen::Vector2d f = pic.pixel(3.0, 2.0);
  const cv::Vec3b ring = bgr(img, f.x() + 16, f.y());
  for (int i = 0; i < 3; ++i) EXPECT_GT(ring[i], 220);
  const cv::Vec3b centre = bgr(img, f.x(), f.y());  // free floor inside the ring
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(centre[i], 225, 5);
  // The caption, in dark red in the title line.
  const cv::Mat title = img(cv::Rect(0, 0, img.cols, pic.map.y - 2));
  int red = 0;
  for (int r = 0; r < title.rows; ++r)
    for (int c = 0; c < title.cols; ++c) {
      const cv::Vec3b p = title.at<cv::Vec3b>(r, c);
      if (p[2] > 120 && p[0] < 60 && p[1] < 60) ++red;
    }
  EXPECT_GT(red, 20);

  // Without a search: no magenta anywhere.
  const std::string plain = file("plain.png");
  write_top_view(plain, lab, views, path);
  EXPECT_EQ(count_colour(cv::imread(plain, cv::IMREAD_COLOR), {230, 0, 230}), 0);
}

TEST(ColumnMax, IsTheMaxOverHeightOfEachColumn) {
  const int nx = 3, ny = 2, nz = 4;
  std::vector<float> p(nx * ny * nz);
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = static_cast<float>((i * 7919) % 23) / 23.0f;
  p[1 + nx * (1 + ny * 2)] = std::numeric_limits<float>::quiet_NaN();  // ignored
  const HeatGrid h = column_max(1.0, 2.0, 0.1, nx, ny, nz, p);
  ASSERT_EQ(h.values.size(), static_cast<std::size_t>(nx * ny));
  EXPECT_EQ(h.origin_x, 1.0);
  EXPECT_EQ(h.origin_y, 2.0);
  EXPECT_EQ(h.resolution, 0.1);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      float best = 0;
      for (int iz = 0; iz < nz; ++iz) {
        const float v = p[ix + nx * (iy + ny * iz)];
        if (std::isfinite(v)) best = std::max(best, v);
      }
      EXPECT_EQ(h.at(ix, iy), best) << ix << ", " << iy;
    }
  EXPECT_THROW(column_max(0, 0, 0.1, nx, ny, nz + 1, p), std::invalid_argument);
}

// The colour the picture gives one cell of heat: its pixels, which must all be that colour.
TEST_F(ReportTest, HeatMapsMaxCellIsWhereTheMaxIsAndTheColourBarSaysSo) {
  // A 4 x 3 m room at 5 cm under a 10 cm heat grid with a peak at cell (27, 8): (2.75, 0.85).
  world::Grid2D base = walled(80, 60, 0.05);
  HeatGrid heat;
  heat.resolution = 0.1;
  heat.nx = 40;
  heat.ny = 30;
  heat.values.assign(heat.nx * heat.ny, 0.0f);
  for (int iy = 5; iy < 25; ++iy)
    for (int ix = 5; ix < 35; ++ix) heat.values[iy * heat.nx + ix] = 1e-3f * static_cast<float>(1 + ix % 5);
  heat.values[8 * heat.nx + 27] = 0.4f;
  heat.values[20 * heat.nx + 10] = 0.04f;  // a decade below the max
  HeatMapStyle style;
  style.title = "target probability";
  style.value_label = "max p over height";
  const std::string png = file("heat.png");
  const MapPicture pic = write_heat_map(png, base, heat, style);
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, pic.width);
  EXPECT_GE(img.cols, 1000);
  EXPECT_LE(img.cols, 1500);

  // The hottest colour of the map area lies in the peak cell's square, and nowhere else.
  const Eigen::Vector2d lo = pic.pixel(2.7, 0.8), hi = pic.pixel(2.8, 0.9);  // hi is up: a smaller row
  const Eigen::Vector2d c = pic.pixel(2.75, 0.85);
  const cv::Vec3b peak = bgr(img, c.x(), c.y());
  const cv::Mat map = img(cv::Rect(pic.map.x, pic.map.y, pic.map.width, pic.map.height));
  int inside = 0, outside = 0;
  for (int r = 0; r < map.rows; ++r)
    for (int col = 0; col < map.cols; ++col) {
      if (map.at<cv::Vec3b>(r, col) != peak) continue;
      const double x = pic.map.x + col + 0.5, y = pic.map.y + r + 0.5;
      (x > lo.x() && x < hi.x() && y < lo.y() && y > hi.y() ? inside : outside)++;
    }
  EXPECT_GT(inside, 0.9 * (hi.x() - lo.x()) * (lo.y() - hi.y()));
  EXPECT_EQ(outside, 0);
  // A cell a decade lower has another colour, cells without heat keep the map's greys.
  const Eigen::Vector2d d = pic.pixel(1.05, 2.05);
  EXPECT_NE(bgr(img, d.x(), d.y()), peak);
  const Eigen::Vector2d n = pic.pixel(0.3, 0.3);  // free, outside the heat
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(bgr(img, n.x(), n.y())[i], 225, 5);

  // The colour bar, right of the map: its top is the peak's colour (which shows a fifth of the
  // free floor's grey through), its bottom another, numbers (dark pixels) beside it.
  ASSERT_GT(pic.colour_bar.height, 100);
  EXPECT_GE(pic.colour_bar.x, pic.map.x + pic.map.width);
  ASSERT_LE(pic.colour_bar.x + pic.colour_bar.width + 60, img.cols);
  const int mid = pic.colour_bar.x + pic.colour_bar.width / 2;
  const cv::Vec3b bar_top = bgr(img, mid, pic.colour_bar.y),
                  bar_bottom = bgr(img, mid, pic.colour_bar.y + pic.colour_bar.height - 1);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(peak[i], 0.8 * bar_top[i] + 0.2 * 225, 1.0) << i;
  EXPECT_GT(bar_top[2], bar_top[0] + 60);        // dark red...
  EXPECT_GT(bar_bottom[0], bar_bottom[1] + 20);  // ...to dark blue-violet
  EXPECT_LT(bar_bottom[0] + bar_bottom[1] + bar_bottom[2], 150);
  const cv::Mat numbers = img(cv::Rect(pic.colour_bar.x + pic.colour_bar.width + 6, pic.colour_bar.y - 8, 50,
                                       pic.colour_bar.height + 16));
  EXPECT_GT(count_dark(numbers), 100);
  // The inset, under the colour bar: the hottest cell enlarged (at least 2.5 times), its colour a
  // square at the inset's centre and nowhere else in it.
  ASSERT_EQ(pic.inset.width, 220);
  EXPECT_GE(pic.inset.y, pic.colour_bar.y + pic.colour_bar.height);
  EXPECT_LE(pic.inset.x + pic.inset.width, img.cols);
  const cv::Mat inset = img(cv::Rect(pic.inset.x, pic.inset.y, pic.inset.width, pic.inset.height));
  int hot = 0, c0 = inset.cols, c1 = -1, r0 = inset.rows, r1 = -1;
  for (int r = 0; r < inset.rows; ++r)
    for (int col = 0; col < inset.cols; ++col)
      if (inset.at<cv::Vec3b>(r, col) == peak) {
        ++hot;
        c0 = std::min(c0, col), c1 = std::max(c1, col), r0 = std::min(r0, r), r1 = std::max(r1, r);
      }
  const double cell_px = 0.1 * pic.pixels_per_metre;  // on the map
  EXPECT_GT(c1 - c0 + 1, 2.4 * cell_px);              // enlarged
  EXPECT_NEAR(c1 - c0, r1 - r0, 2);                   // a square...
  EXPECT_NEAR((c0 + c1 + 1) / 2.0, 110, 1.5);         // ...at the centre
  EXPECT_NEAR((r0 + r1 + 1) / 2.0, 110, 1.5);
  EXPECT_GT(hot, 0.9 * (c1 - c0 + 1) * (r1 - r0 + 1));  // all of it that colour

  // The scale bar and the legend are under the map and the colour bar.
  EXPECT_GE(pic.scale_bar.y, pic.inset.y + pic.inset.height);
  EXPECT_GT(count_colour(img(cv::Rect(pic.legend.x, pic.legend.y, pic.legend.width, pic.legend.height)),
                         {30, 30, 30}),
            50);

  // The markers go on top of the heat, hollow: the peak still shows inside the target's diamond.
  style.target = Eigen::Vector2d(2.75, 0.85);
  const std::string marked = file("marked.png");
  const MapPicture again = write_heat_map(marked, base, heat, style);
  const cv::Mat m2 = cv::imread(marked, cv::IMREAD_COLOR);
  const Eigen::Vector2d t = again.pixel(2.75, 0.85);
  EXPECT_EQ(bgr(m2, t.x(), t.y()), peak);
  const cv::Vec3b corner = bgr(m2, t.x() + 11, t.y());  // the diamond's east corner
  EXPECT_GT(corner[0], 180);
  EXPECT_LT(corner[1], 60);
  EXPECT_GT(corner[2], 180);

  // A flat max (a uniform prior) has no peak to enlarge: no inset.
  HeatGrid flat = heat;
  for (auto& v : flat.values) v = v > 0 ? 1e-3f : 0.0f;
  const MapPicture plain = write_heat_map(file("flat.png"), base, flat, style);
  EXPECT_EQ(plain.inset.width, 0);
  EXPECT_GT(plain.colour_bar.height, 100);

  // Nothing > 0: the base alone, no colour bar; malformed grids are refused.
  HeatGrid empty = heat;
  std::fill(empty.values.begin(), empty.values.end(), 0.0f);
  EXPECT_EQ(write_heat_map(file("empty.png"), base, empty, style).colour_bar.height, 0);
  HeatGrid bad = heat;
  bad.values.pop_back();
  EXPECT_THROW(write_heat_map(file("bad.png"), base, bad, style), std::invalid_argument);
  EXPECT_THROW(write_heat_map(kUnwritable, base, heat, style), std::runtime_error);
}

TEST_F(ReportTest, EmptyGridSaysNoMap) {
  const std::string png = file("empty.png");
  write_top_view(png, world::Grid2D{}, mission(), {});
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(img.cols, 0);
  EXPECT_LT(count_colour(img, {128, 128, 128}), static_cast<int>(img.total()));  // grey, but for the text

  world::Grid2D bad = room();
  bad.cells.pop_back();
  EXPECT_THROW(write_top_view(file("bad.png"), bad, {}, {}), std::invalid_argument);
}

TEST_F(ReportTest, ProgressPlotDrawsLinesAndLegendWhenKnown) {
  const cv::Vec3b unknown_line(40, 40, 200), observable_line(200, 120, 0), distance_line(0, 140, 0);
  const std::string with = file("with.png");
  write_progress_plot(with, mission());
  const cv::Mat img = cv::imread(with, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(count_colour(img, unknown_line), 0);
  EXPECT_GT(count_colour(img, observable_line), 0);
  EXPECT_GT(count_colour(img, distance_line), 0);

  auto views = mission();
  for (auto& v : views) v.observable_unknown_percent = -1;
  const std::string without = file("without.png");
  write_progress_plot(without, views);
  const cv::Mat plain = cv::imread(without, cv::IMREAD_COLOR);
  ASSERT_FALSE(plain.empty());
  EXPECT_GT(count_colour(plain, unknown_line), 0);
  EXPECT_EQ(count_colour(plain, observable_line), 0);

  write_progress_plot(file("none.png"), {});
  EXPECT_FALSE(cv::imread(file("none.png"), cv::IMREAD_COLOR).empty());
}

TEST_F(ReportTest, CsvHasHeaderAndOneLinePerView) {
  const std::string csv = file("progress.csv");
  write_progress_csv(csv, mission());
  std::ifstream in(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "view,x,y,pan_deg,tilt_deg,unknown_percent,observable_unknown_percent,distance_m");
  EXPECT_EQ(lines[2], "2,1.500,-1.000,90.00,-11.46,70.000,-1.000,1.500");
}

TEST_F(ReportTest, UnwritableFileThrowsNamingIt) {
  const auto throws_naming = [](auto&& write) {
    try {
      write();
      ADD_FAILURE() << "no throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(kUnwritable), std::string::npos) << e.what();
    }
  };
  throws_naming([] { write_top_view(kUnwritable, room(), mission(), {}); });
  throws_naming([] { write_top_view(kUnwritable, world::Grid2D{}, {}, {}); });
  throws_naming([] { write_progress_plot(kUnwritable, mission()); });
  throws_naming([] { write_progress_csv(kUnwritable, mission()); });
}

}  // namespace
}  // namespace vsearch::report
