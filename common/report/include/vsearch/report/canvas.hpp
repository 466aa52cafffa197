// What the map pictures share (OpenCV): the frame around a map (title line, tick labels in
// metres, the strip with the scale bar and the legend, room for a colour bar), the map's greys,
// the target and found markers, the colour bar, and PNG writing. The report's pictures and the
// visibility map's use it; include it only from a .cpp that draws with OpenCV.
#pragma once

#include "vsearch/report/pictures.hpp"

#include <opencv2/core.hpp>

#include <functional>
#include <string>
#include <vector>

namespace vsearch::report::detail {

constexpr int kFont = 0;        // cv::FONT_HERSHEY_SIMPLEX
constexpr int kFrameLeft = 56;  // the map area's left edge (room for the y tick labels)

// BGR.
const cv::Scalar kFreeColour(225, 225, 225);
const cv::Scalar kOccupiedColour(30, 30, 30);
const cv::Scalar kUnknownColour(128, 128, 128);
const cv::Scalar kPathColour(220, 80, 0);      // blue
const cv::Scalar kFrustumColour(0, 140, 255);  // orange
const cv::Scalar kFirstColour(0, 170, 0);      // green
const cv::Scalar kLastColour(0, 0, 220);       // red
const cv::Scalar kTargetColour(230, 0, 230);   // magenta
const cv::Scalar kInk(0, 0, 0);

// Encodes img as PNG and writes it to path, whatever path's extension.
void write_png(const std::string& path, const cv::Mat& img);
void centred_text(cv::Mat& img, const std::string& text, cv::Point centre, double scale,
                  const cv::Scalar& colour, int thickness = 1);
// Text with a light halo, readable on any background.
void halo_text(cv::Mat& img, const std::string& text, cv::Point origin, double scale,
               const cv::Scalar& colour);
cv::Size text_size(const std::string& text, double scale, int thickness = 1);
// 1, 2 or 5 times a power of ten, about range / ticks.
double nice_step(double range, int ticks);
std::string tick_label(double value, double step);

// One entry of a legend: its icon drawn in the given rectangle, then its words.
struct LegendEntry {
  std::function<void(cv::Mat&, const cv::Rect&)> icon;
  std::string text;
};

// The world region a picture frames and how: margins around the map area, the legend strip under
// it. layout() sizes the image; then draw_frame() draws all but the map's contents.
struct Frame {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // world extent (metres)
  double pixels_per_metre = 0;
  int right_margin = 30;       // room for a colour bar (and the x axis' unit)
  int min_body_height = 0;     // the map and what is beside it: the legend goes under both
  std::string title, caption;  // caption: in dark red after the title
  std::vector<LegendEntry> legend;
  MapPicture pic;  // filled by layout()
  // Sizes the image and places the map area, the scale bar and the legend's rows.
  void layout();
  cv::Point px(double x, double y) const;
  // World position of pixel (col, row)'s centre.
  cv::Point2d world(int col, int row) const;
  cv::Mat canvas() const;  // white, of the laid out size
  // Title, the map's outline and tick labels, the scale bar, the legend.
  void draw(cv::Mat& img) const;

 private:
  std::vector<cv::Rect> entry_boxes_;  // where each legend entry goes
};

// The map's cells into the frame's map area (free light, occupied dark, unknown grey; outside
// the grid: unknown). Below 1 pixel a cell, the darkest cell under each pixel wins.
void draw_cells(cv::Mat& img, const Frame& f, const world::Grid2D& grid, double pixels_per_cell);

// The legend entries of the map's greys.
std::vector<LegendEntry> map_legend();
// The target's diamond, filled or (over a heat map, whose colours must show) hollow.
void draw_target(cv::Mat& img, cv::Point p, bool hollow = false, int radius = 11);
void draw_found(cv::Mat& img, cv::Point p, int radius = 16);
LegendEntry target_entry();
LegendEntry found_entry(const std::string& text);

// A vertical colour bar in bar (top: t = 1, bottom: t = 0), colour(t) its colour, labels at
// (t, text) to its right, title lines above it.
void draw_colour_bar(cv::Mat& img, const cv::Rect& bar, const std::function<cv::Vec3b(double)>& colour,
                     const std::vector<std::pair<double, std::string>>& labels,
                     const std::vector<std::string>& title);

}  // namespace vsearch::report::detail
