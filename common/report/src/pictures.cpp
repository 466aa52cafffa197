// The mission report's pictures and table (see pictures.hpp): OpenCV draws and encodes.
#include "vsearch/report/pictures.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <locale>
#include <sstream>
#include <stdexcept>

namespace vsearch::report {

namespace {

// BGR.
const cv::Scalar kFreeColour(225, 225, 225);
const cv::Scalar kOccupiedColour(30, 30, 30);
const cv::Scalar kUnknownColour(128, 128, 128);
const cv::Scalar kPathColour(220, 80, 0);       // blue
const cv::Scalar kFrustumColour(0, 140, 255);   // orange
const cv::Scalar kFirstColour(0, 170, 0);       // green
const cv::Scalar kLastColour(0, 0, 220);        // red
const cv::Scalar kUnknownLine(40, 40, 200);     // red
const cv::Scalar kObservableLine(200, 120, 0);  // blue
const cv::Scalar kReachableLine(40, 160, 40);   // green
const cv::Scalar kDistanceLine(0, 140, 0);      // green
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Encodes img as PNG and writes it to path, whatever path's extension.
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

void centred_text(cv::Mat& img, const std::string& text, cv::Point centre, double scale,
                  const cv::Scalar& colour, int thickness = 1) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  cv::putText(img, text, {centre.x - size.width / 2, centre.y + size.height / 2}, kFont, scale, colour,
              thickness, cv::LINE_AA);
}

// ---- Top view -------------------------------------------------------------------------------

// World (x, y) to pixel in the scaled top view: north (max y) up.
struct TopViewFrame {
  const world::Grid2D& grid;
  int ppc;
  cv::Point operator()(double x, double y) const {
    const double fx = (x - grid.origin_x) / grid.resolution;
    const double fy = (y - grid.origin_y) / grid.resolution;
    return {static_cast<int>(std::lround(fx * ppc)), static_cast<int>(std::lround((grid.height - fy) * ppc))};
  }
};

cv::Mat map_image(const world::Grid2D& grid, int ppc) {
  cv::Mat cells(grid.height, grid.width, CV_8UC3);
  for (int y = 0; y < grid.height; ++y)
    for (int x = 0; x < grid.width; ++x) {
      const auto c = grid.at(x, y);
      const cv::Scalar& s = c == world::Cell2D::kOccupied ? kOccupiedColour
                            : c == world::Cell2D::kFree   ? kFreeColour
                                                          : kUnknownColour;
      cells.at<cv::Vec3b>(grid.height - 1 - y, x) = cv::Vec3b(
          static_cast<std::uint8_t>(s[0]), static_cast<std::uint8_t>(s[1]), static_cast<std::uint8_t>(s[2]));
    }
  cv::Mat img;
  cv::resize(cells, img, cv::Size(grid.width * ppc, grid.height * ppc), 0, 0, cv::INTER_NEAREST);
  return img;
}

std::vector<cv::Point> wedge(const TopViewFrame& to_px, const ViewRecord& v, const TopViewStyle& style) {
  constexpr int kArc = 12;
  std::vector<cv::Point> poly{to_px(v.x, v.y)};
  for (int i = 0; i <= kArc; ++i) {
    const double a = v.pan - style.hfov / 2 + style.hfov * i / kArc;
    poly.push_back(to_px(v.x + style.frustum_length * std::cos(a), v.y + style.frustum_length * std::sin(a)));
  }
  return poly;
}

// ---- Progress plot --------------------------------------------------------------------------

// 1, 2 or 5 times a power of ten, about range / ticks.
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

struct Panel {
  cv::Rect area;  // the plotting area, inside the axes
  double x0, x1, y0, y1;
  cv::Point operator()(double x, double y) const {
    const double fx = (x - x0) / (x1 - x0);
    const double fy = (std::clamp(y, y0, y1) - y0) / (y1 - y0);
    return {area.x + static_cast<int>(std::lround(fx * area.width)),
            area.y + area.height - static_cast<int>(std::lround(fy * area.height))};
  }
};

void draw_axes(cv::Mat& img, const Panel& p, double x_step, double y_step, const std::string& title) {
  const cv::Scalar grid(225, 225, 225), ink(0, 0, 0), label(60, 60, 60);
  for (double x = std::ceil(p.x0 / x_step) * x_step; x <= p.x1 + 1e-9; x += x_step) {
    const cv::Point a = p(x, p.y0);
    cv::line(img, a, p(x, p.y1), grid, 1);
    cv::line(img, a, {a.x, a.y + 4}, ink, 1);
    centred_text(img, tick_label(x, x_step), {a.x, a.y + 14}, 0.4, label);
  }
  for (double y = std::ceil(p.y0 / y_step) * y_step; y <= p.y1 + 1e-9; y += y_step) {
    const cv::Point a = p(p.x0, y);
    cv::line(img, a, p(p.x1, y), grid, 1);
    cv::line(img, a, {a.x - 4, a.y}, ink, 1);
    const std::string text = tick_label(y, y_step);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, kFont, 0.4, 1, &baseline);
    cv::putText(img, text, {a.x - 7 - size.width, a.y + size.height / 2}, kFont, 0.4, label, 1, cv::LINE_AA);
  }
  cv::rectangle(img, p.area, ink, 1);
  cv::putText(img, title, {p.area.x, p.area.y - 10}, kFont, 0.5, ink, 1, cv::LINE_AA);
  centred_text(img, "view", {p.area.x + p.area.width / 2, p.area.y + p.area.height + 30}, 0.45, ink);
}

void draw_line(cv::Mat& img, const Panel& p, const std::vector<cv::Point2d>& data, const cv::Scalar& colour) {
  std::vector<cv::Point> pts;
  for (const auto& d : data) pts.push_back(p(d.x, d.y));
  if (pts.size() > 1) cv::polylines(img, pts, false, colour, 2, cv::LINE_AA);
  for (const auto& q : pts) cv::circle(img, q, 3, colour, -1, cv::LINE_AA);
}

bool finite(double v) { return std::isfinite(v); }

bool known(const ViewRecord& v) { return finite(v.x) && finite(v.y) && finite(v.pan); }

}  // namespace

void write_top_view(const std::string& png_path, const world::Grid2D& grid,
                    const std::vector<ViewRecord>& views, const std::vector<Eigen::Vector2d>& path,
                    const TopViewStyle& style) {
  if (grid.width <= 0 || grid.height <= 0 || grid.cells.empty()) {
    cv::Mat img(60, 160, CV_8UC3, kUnknownColour);
    centred_text(img, "no map", {80, 30}, 0.6, cv::Scalar(255, 255, 255));
    write_png(png_path, img);
    return;
  }
  if (grid.cells.size() != static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height))
    throw std::invalid_argument("top view: grid holds " + std::to_string(grid.cells.size()) + " cells, not " +
                                std::to_string(grid.width) + " x " + std::to_string(grid.height));
  if (!(grid.resolution > 0)) throw std::invalid_argument("top view: grid resolution must be > 0");
  const int ppc = std::clamp(style.pixels_per_cell, 1, 32);
  const TopViewFrame to_px{grid, ppc};
  cv::Mat img = map_image(grid, ppc);

  // Frustums: translucent fill under an outline.
  std::vector<std::vector<cv::Point>> wedges;
  for (const auto& v : views)
    if (known(v)) wedges.push_back(wedge(to_px, v, style));
  if (!wedges.empty()) {
    cv::Mat mask(img.size(), CV_8U, cv::Scalar(0));
    cv::fillPoly(mask, wedges, cv::Scalar(255));
    cv::Mat tinted;
    cv::addWeighted(img, 0.7, cv::Mat(img.size(), img.type(), kFrustumColour), 0.3, 0.0, tinted);
    tinted.copyTo(img, mask);
    cv::polylines(img, wedges, true, kFrustumColour, 1, cv::LINE_AA);
  }

  // The walked path, without anti-aliasing so that its pixels keep its colour.
  std::vector<cv::Point> walked;
  for (const auto& p : path)
    if (p.allFinite()) walked.push_back(to_px(p.x(), p.y()));
  if (walked.size() > 1) cv::polylines(img, walked, false, kPathColour, std::max(1, ppc / 2), cv::LINE_8);

  // First and last views; then the numbers, dark on a light halo, behind each apex.
  const int r = 4 + ppc;
  const auto first = std::find_if(views.begin(), views.end(), known);
  const auto last = std::find_if(views.rbegin(), views.rend(), known);
  if (first != views.end()) {
    cv::circle(img, to_px(first->x, first->y), r, kFirstColour, 2, cv::LINE_AA);
    cv::circle(img, to_px(last->x, last->y), r + 3, kLastColour, 2, cv::LINE_AA);
  }
  if (style.number_views) {
    const double scale = std::min(0.8, 0.3 + 0.05 * ppc);
    const double back = r + 8;
    for (const auto& v : views) {
      if (!known(v)) continue;
      const cv::Point a = to_px(v.x, v.y);
      const cv::Point at(a.x - static_cast<int>(std::lround(std::cos(v.pan) * back)),
                         a.y + static_cast<int>(std::lround(std::sin(v.pan) * back)));
      centred_text(img, std::to_string(v.view), at, scale, cv::Scalar(255, 255, 255), 3);
      centred_text(img, std::to_string(v.view), at, scale, cv::Scalar(0, 0, 0), 1);
    }
  }
  if (!style.caption.empty()) {
    cv::putText(img, style.caption, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
    cv::putText(img, style.caption, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 160), 1, cv::LINE_AA);
  }
  write_png(png_path, img);
}

void write_progress_plot(const std::string& png_path, const std::vector<ViewRecord>& views) {
  constexpr int kWidth = 720, kPanelHeight = 270, kLeft = 70, kRight = 25, kTop = 35, kBottom = 50;
  cv::Mat img(2 * kPanelHeight, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));

  std::vector<cv::Point2d> unknown, observable, distance, reachable;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, d1 = 0;
  for (const auto& v : views) {
    x0 = std::min(x0, static_cast<double>(v.view));
    x1 = std::max(x1, static_cast<double>(v.view));
    if (finite(v.unknown_percent)) unknown.emplace_back(v.view, v.unknown_percent);
    if (finite(v.observable_unknown_percent) && v.observable_unknown_percent >= 0)
      observable.emplace_back(v.view, v.observable_unknown_percent);
    if (finite(v.reachable_percent) && v.reachable_percent >= 0)
      reachable.emplace_back(v.view, std::min(100.0, v.reachable_percent));
    if (finite(v.distance_m)) {
      distance.emplace_back(v.view, v.distance_m);
      d1 = std::max(d1, v.distance_m);
    }
  }
  if (views.empty()) x0 = x1 = 1;
  if (x1 <= x0) x1 = x0 + 1;
  const double x_step = std::max(1.0, nice_step(x1 - x0, 10));
  if (!(d1 > 0)) d1 = 1;
  const double d_step = nice_step(d1, 5);
  d1 = std::ceil(d1 / d_step - 1e-9) * d_step;

  const auto area = [&](int panel) {
    return cv::Rect(kLeft, panel * kPanelHeight + kTop, kWidth - kLeft - kRight,
                    kPanelHeight - kTop - kBottom);
  };
  const Panel top{area(0), x0, x1, 0, 100};
  const Panel bottom{area(1), x0, x1, 0, d1};
  draw_axes(img, top, x_step, 20, reachable.empty() ? "unknown (%)" : "unknown, reachable (%)");
  draw_axes(img, bottom, x_step, d_step, "distance walked (m)");
  draw_line(img, top, unknown, kUnknownLine);
  draw_line(img, bottom, distance, kDistanceLine);
  if (!observable.empty()) draw_line(img, top, observable, kObservableLine);
  if (!reachable.empty()) draw_line(img, top, reachable, kReachableLine);
  if (!observable.empty() || !reachable.empty()) {
    // Legend, top right of the upper plot.
    const int rows = 1 + !observable.empty() + !reachable.empty();
    const cv::Rect box(top.area.x + top.area.width - 245, top.area.y + 8, 235, 8 + 18 * rows);
    cv::rectangle(img, box, cv::Scalar(255, 255, 255), -1);
    cv::rectangle(img, box, cv::Scalar(160, 160, 160), 1);
    const auto entry = [&](int row, const cv::Scalar& colour, const std::string& text) {
      const int y = box.y + 14 + 18 * row;
      cv::line(img, {box.x + 8, y}, {box.x + 32, y}, colour, 2, cv::LINE_AA);
      cv::putText(img, text, {box.x + 40, y + 5}, kFont, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    };
    int row = 0;
    entry(row++, kUnknownLine, "unknown, environment");
    if (!observable.empty()) entry(row++, kObservableLine, "unknown, observable");
    if (!reachable.empty()) entry(row++, kReachableLine, "reachable area, % of truth");
  }
  write_png(png_path, img);
}

void write_progress_csv(const std::string& csv_path, const std::vector<ViewRecord>& views) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << "view,x,y,pan_deg,tilt_deg,unknown_percent,observable_unknown_percent,distance_m\n" << std::fixed;
  constexpr double kDeg = 180.0 / M_PI;
  for (const auto& v : views)
    s << v.view << ',' << std::setprecision(3) << v.x << ',' << v.y << ',' << std::setprecision(2)
      << v.pan * kDeg << ',' << v.tilt * kDeg << ',' << std::setprecision(3) << v.unknown_percent << ','
      << v.observable_unknown_percent << ',' << v.distance_m << '\n';
  std::ofstream out(csv_path, std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + csv_path);
  out << s.str();
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + csv_path);
}

}  // namespace vsearch::report
