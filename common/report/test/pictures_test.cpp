// The report's pictures read back: the top view's map colours, path and frustums, the "no map"
// picture, the progress plot's lines and legend, the CSV's lines, and unwritable files.
#include "vsearch/report/pictures.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>
#include <filesystem>
#include <fstream>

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

TEST_F(ReportTest, TopViewDrawsMapPathAndFrustums) {
  TopViewStyle style;
  style.pixels_per_cell = 4;  // 40 pixels a metre; world (x, y) is pixel (40 (x + 1), 40 (1 - y))
  const std::vector<Eigen::Vector2d> path{{0.0, -1.0}, {1.5, -1.0}, {1.5, 0.0}};
  const std::string png = file("top.png");
  write_top_view(png, room(), mission(), path, style);
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 160);
  EXPECT_EQ(img.rows, 120);

  const cv::Vec3b on_path = bgr(img, 40 * 1.75, 40 * 2.0);  // (0.75, -1), mid first leg
  EXPECT_GT(on_path[0], 150);                               // blue
  EXPECT_LT(on_path[2], 60);
  const cv::Vec3b wall = bgr(img, 1, 57);  // west wall
  for (int i = 0; i < 3; ++i) EXPECT_LT(wall[i], 60);
  const cv::Vec3b free = bgr(img, 40 * 2.5, 40 * 0.4);  // (1.5, 0.6): no frustum reaches it
  for (int i = 0; i < 3; ++i) EXPECT_GT(free[i], 200);
  const cv::Vec3b unknown = bgr(img, 40 * 3.7, 40 * 0.2);  // (2.7, 0.8)
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(unknown[i], 128, 5);
  const cv::Vec3b in_frustum = bgr(img, 40 * 1.5, 40 * 1.9);  // (0.5, -0.9), view 1's wedge
  EXPECT_GT(in_frustum[2], in_frustum[0] + 40);               // tinted orange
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
