// The report's map frame, greys, markers and colour bar (see canvas.hpp).
#include "vsearch/report/canvas.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace vsearch::report {

double map_pixels_per_cell(int width_cells, int height_cells, double pixels_per_cell, double width_px) {
  if (pixels_per_cell > 0) return std::clamp(pixels_per_cell, 0.05, 32.0);
  constexpr double kMaxHeight = 1400, kMaxPerCell = 32;
  const double w = std::max(1, width_cells), h = std::max(1, height_cells);
  double s = std::min({std::max(width_px, 100.0) / w, kMaxHeight / h, kMaxPerCell});
  // Whole pixels a cell keep the cells square and even, when that shrinks the map little.
  if (s >= 1 && std::floor(s) >= 0.85 * s) s = std::floor(s);
  return s;
}

namespace detail {

namespace {

constexpr int kLeft = kFrameLeft, kTop = 34, kTickRow = 24, kRow = 22, kMinWidth = 520;
constexpr double kLegendScale = 0.42;
const cv::Scalar kOutline(90, 90, 90);

// 1, 2 or 5 times a power of ten, at most x.
double nice_floor(double x) {
  const double mag = std::pow(10.0, std::floor(std::log10(x)));
  const double n = x / mag;
  return (n >= 5 ? 5 : n >= 2 ? 2 : 1) * mag;
}

std::string metres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g m", v);
  return buf;
}

// The scale bar's length (metres) and its box's width in pixels.
double scale_bar_metres(double ppm) { return nice_floor(160.0 / ppm); }

}  // namespace

void write_png(const std::string& path, const cv::Mat& img) {
  std::vector<unsigned char> png;
  try {
    if (!cv::imencode(".png", img, png)) throw std::runtime_error("cannot encode " + path);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot encode " + path + ": " + e.what());
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + path);
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + path);
}

cv::Size text_size(const std::string& text, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

void centred_text(cv::Mat& img, const std::string& text, cv::Point centre, double scale,
                  const cv::Scalar& colour, int thickness) {
  const cv::Size size = text_size(text, scale, thickness);
  cv::putText(img, text, {centre.x - size.width / 2, centre.y + size.height / 2}, kFont, scale, colour,
              thickness, cv::LINE_AA);
}

void halo_text(cv::Mat& img, const std::string& text, cv::Point origin, double scale,
               const cv::Scalar& colour) {
  cv::putText(img, text, origin, kFont, scale, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
  cv::putText(img, text, origin, kFont, scale, colour, 1, cv::LINE_AA);
}

double nice_step(double range, int ticks) {
  const double raw = range / ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  return (norm <= 1 ? 1 : norm <= 2 ? 2 : norm <= 5 ? 5 : 10) * mag;
}

std::string tick_label(double value, double step) {
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(value) < step * 1e-6 ? 0.0 : value);
  return buf;
}

void Frame::layout() {
  const int w = std::max(1, static_cast<int>(std::lround((x1 - x0) * pixels_per_metre)));
  const int h = std::max(1, static_cast<int>(std::lround((y1 - y0) * pixels_per_metre)));
  pic = MapPicture{};
  pic.origin_x = x0;
  pic.origin_y = y0;
  pic.pixels_per_metre = pixels_per_metre;
  pic.map = {kLeft, kTop, w, h};
  pic.width = std::max(kMinWidth, kLeft + w + right_margin);
  pic.height = kTop + h;  // the caller may make room for a colour bar beside the map
  // The strip under the map: the scale bar first, then the legend's entries, row after row.
  const int strip_y = kTop + std::max(h, min_body_height) + kTickRow;
  const int right = pic.width - 12;
  const double bar_m = scale_bar_metres(pixels_per_metre);
  const int bar_px = static_cast<int>(std::lround(bar_m * pixels_per_metre));
  pic.scale_bar = {kLeft, strip_y + 7, bar_px, 8};
  int x = kLeft + bar_px + 8 + text_size(metres(bar_m), kLegendScale).width + 24, row = 0;
  entry_boxes_.clear();
  for (const auto& e : legend) {
    const int width = 24 + 6 + text_size(e.text, kLegendScale).width;
    if (x + width > right && x > kLeft) {
      x = kLeft;
      ++row;
    }
    entry_boxes_.emplace_back(x, strip_y + row * kRow, width, kRow);
    x += width + 18;
  }
  pic.legend = {kLeft - 4, strip_y, right - kLeft + 4, (row + 1) * kRow};
  pic.height = pic.legend.y + pic.legend.height + 6;
}

cv::Point Frame::px(double x, double y) const {
  const Eigen::Vector2d p = pic.pixel(x, y);
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

cv::Point2d Frame::world(int col, int row) const {
  return {x0 + (col - pic.map.x + 0.5) / pixels_per_metre,
          y0 + (pic.map.y + pic.map.height - row - 0.5) / pixels_per_metre};
}

cv::Mat Frame::canvas() const { return cv::Mat(pic.height, pic.width, CV_8UC3, cv::Scalar(255, 255, 255)); }

void Frame::draw(cv::Mat& img) const {
  // The title line; the caption (what the map is, when it is not the robot's) in dark red.
  cv::putText(img, title, {kLeft, 22}, kFont, 0.55, kInk, 1, cv::LINE_AA);
  if (!caption.empty())
    cv::putText(img, caption, {kLeft + text_size(title, 0.55).width + 14, 22}, kFont, 0.55,
                cv::Scalar(0, 0, 160), 1, cv::LINE_AA);

  // The map's outline and its tick labels (metres), the same step on both axes.
  const cv::Rect m(pic.map.x, pic.map.y, pic.map.width, pic.map.height);
  cv::rectangle(img, {m.x - 1, m.y - 1, m.width + 2, m.height + 2}, kOutline, 1);
  const double extent = std::max(x1 - x0, y1 - y0);
  const int ticks = std::max(2, std::max(m.width, m.height) / 110);
  const double step = nice_step(extent > 0 ? extent : 1.0, ticks);
  const cv::Scalar label(60, 60, 60);
  for (double x = std::ceil(x0 / step - 1e-9) * step; x <= x1 + 1e-9; x += step) {
    const int c = px(x, y0).x;
    cv::line(img, {c, m.y + m.height}, {c, m.y + m.height + 4}, kOutline, 1);
    centred_text(img, tick_label(x, step), {c, m.y + m.height + 14}, 0.4, label);
  }
  for (double y = std::ceil(y0 / step - 1e-9) * step; y <= y1 + 1e-9; y += step) {
    const int r = px(x0, y).y;
    cv::line(img, {m.x - 5, r}, {m.x - 1, r}, kOutline, 1);
    const std::string t = tick_label(y, step);
    const cv::Size s = text_size(t, 0.4);
    cv::putText(img, t, {m.x - 8 - s.width, r + s.height / 2}, kFont, 0.4, label, 1, cv::LINE_AA);
  }
  cv::putText(img, "m", {m.x + m.width + 14, m.y + m.height + 18}, kFont, 0.4, label, 1, cv::LINE_AA);

  // The scale bar: four segments, black and white, and its length.
  const cv::Rect b(pic.scale_bar.x, pic.scale_bar.y, pic.scale_bar.width, pic.scale_bar.height);
  for (int i = 0; i < 4; ++i) {
    const int a = b.x + b.width * i / 4, z = b.x + b.width * (i + 1) / 4;
    cv::rectangle(img, cv::Rect(a, b.y, z - a, b.height), i % 2 ? cv::Scalar(255, 255, 255) : kInk, -1);
  }
  cv::rectangle(img, b, kInk, 1);
  cv::putText(img, metres(scale_bar_metres(pixels_per_metre)), {b.x + b.width + 8, b.y + 8}, kFont,
              kLegendScale, kInk, 1, cv::LINE_AA);

  for (std::size_t i = 0; i < legend.size() && i < entry_boxes_.size(); ++i) {
    const cv::Rect& e = entry_boxes_[i];
    legend[i].icon(img, cv::Rect(e.x, e.y + 4, 24, 14));
    cv::putText(img, legend[i].text, {e.x + 30, e.y + 16}, kFont, kLegendScale, kInk, 1, cv::LINE_AA);
  }
}

void draw_cells(cv::Mat& img, const Frame& f, const world::Grid2D& grid, double pixels_per_cell) {
  const auto grey = [](world::Cell2D c) -> std::uint8_t {
    return c == world::Cell2D::kOccupied ? static_cast<std::uint8_t>(kOccupiedColour[0])
           : c == world::Cell2D::kFree   ? static_cast<std::uint8_t>(kFreeColour[0])
                                         : static_cast<std::uint8_t>(kUnknownColour[0]);
  };
  // One grey a cell (row 0: min y here), eroded below 1 pixel a cell so that the darkest wins.
  cv::Mat cells(std::max(1, grid.height), std::max(1, grid.width), CV_8U, cv::Scalar(kUnknownColour[0]));
  for (int y = 0; y < grid.height; ++y)
    for (int x = 0; x < grid.width; ++x) cells.at<std::uint8_t>(y, x) = grey(grid.at(x, y));
  if (pixels_per_cell < 1 && !grid.cells.empty()) {
    const int k = static_cast<int>(std::ceil(1.0 / pixels_per_cell));
    cv::erode(cells, cells, cv::getStructuringElement(cv::MORPH_RECT, {k, k}));
  }
  const auto& m = f.pic.map;
  for (int r = m.y; r < m.y + m.height; ++r)
    for (int c = m.x; c < m.x + m.width; ++c) {
      const cv::Point2d w = f.world(c, r);
      const int x = static_cast<int>(std::floor((w.x - grid.origin_x) / grid.resolution));
      const int y = static_cast<int>(std::floor((w.y - grid.origin_y) / grid.resolution));
      const std::uint8_t v = grid.cells.empty() || x < 0 || y < 0 || x >= grid.width || y >= grid.height
                                 ? static_cast<std::uint8_t>(kUnknownColour[0])
                                 : cells.at<std::uint8_t>(y, x);
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(v, v, v);
    }
}

std::vector<LegendEntry> map_legend() {
  const auto swatch = [](cv::Scalar colour) {
    return [colour](cv::Mat& img, const cv::Rect& r) {
      cv::rectangle(img, r, colour, -1);
      cv::rectangle(img, r, kOutline, 1);
    };
  };
  return {{swatch(kFreeColour), "free"},
          {swatch(kOccupiedColour), "occupied"},
          {swatch(kUnknownColour), "unknown"}};
}

void draw_target(cv::Mat& img, cv::Point p, bool hollow, int radius) {
  const auto corners = [&](int r) {
    return std::vector<cv::Point>{{p.x, p.y - r}, {p.x + r, p.y}, {p.x, p.y + r}, {p.x - r, p.y}};
  };
  if (hollow) {
    cv::polylines(img, corners(radius), true, kInk, 6, cv::LINE_AA);
    cv::polylines(img, corners(radius), true, kTargetColour, 3, cv::LINE_AA);
    return;
  }
  cv::fillConvexPoly(img, corners(12), kInk, cv::LINE_AA);
  cv::fillConvexPoly(img, corners(11), cv::Scalar(255, 255, 255), cv::LINE_AA);
  cv::fillConvexPoly(img, corners(8), kTargetColour, cv::LINE_AA);
}

void draw_found(cv::Mat& img, cv::Point p, int radius) {
  cv::circle(img, p, radius, kInk, 6, cv::LINE_AA);
  cv::circle(img, p, radius, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
}

LegendEntry target_entry() {
  return {[](cv::Mat& img, const cv::Rect& r) {
            const cv::Point c(r.x + r.width / 2, r.y + r.height / 2);
            const std::vector<cv::Point> d{{c.x, c.y - 7}, {c.x + 7, c.y}, {c.x, c.y + 7}, {c.x - 7, c.y}};
            cv::fillConvexPoly(img, d, kInk, cv::LINE_AA);
            const std::vector<cv::Point> e{{c.x, c.y - 5}, {c.x + 5, c.y}, {c.x, c.y + 5}, {c.x - 5, c.y}};
            cv::fillConvexPoly(img, e, kTargetColour, cv::LINE_AA);
          },
          "target (true position)"};
}

LegendEntry found_entry(const std::string& text) {
  return {[](cv::Mat& img, const cv::Rect& r) {
            const cv::Point c(r.x + r.width / 2, r.y + r.height / 2);
            cv::circle(img, c, 7, kInk, 4, cv::LINE_AA);
            cv::circle(img, c, 7, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
          },
          text};
}

void draw_colour_bar(cv::Mat& img, const cv::Rect& bar, const std::function<cv::Vec3b(double)>& colour,
                     const std::vector<std::pair<double, std::string>>& labels,
                     const std::vector<std::string>& title) {
  for (int r = bar.y; r < bar.y + bar.height; ++r) {
    const double t = 1.0 - (r - bar.y + 0.5) / bar.height;
    const cv::Vec3b c = colour(t);
    cv::line(img, {bar.x, r}, {bar.x + bar.width - 1, r}, cv::Scalar(c[0], c[1], c[2]), 1);
  }
  cv::rectangle(img, {bar.x - 1, bar.y - 1, bar.width + 2, bar.height + 2}, kInk, 1);
  for (const auto& [t, text] : labels) {
    const int r = bar.y + static_cast<int>(std::lround((1.0 - t) * (bar.height - 1)));
    cv::line(img, {bar.x + bar.width, r}, {bar.x + bar.width + 4, r}, kInk, 1);
    const cv::Size s = text_size(text, 0.4);
    cv::putText(img, text, {bar.x + bar.width + 7, r + s.height / 2}, kFont, 0.4, kInk, 1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < title.size(); ++i)
    cv::putText(img, title[i], {bar.x - 6, bar.y - 12 - 17 * static_cast<int>(title.size() - 1 - i)}, kFont,
                0.42, kInk, 1, cv::LINE_AA);
}

}  // namespace detail
}  // namespace vsearch::report
