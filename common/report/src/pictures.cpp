// The mission report's pictures and table (see pictures.hpp): OpenCV draws and encodes.
#include "vsearch/report/pictures.hpp"

#include "vsearch/report/canvas.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <locale>
#include <sstream>
#include <stdexcept>

namespace vsearch::report {

namespace {

using detail::centred_text;
using detail::kFont;
using detail::nice_step;
using detail::tick_label;
using detail::write_png;

const cv::Scalar kUnknownLine(40, 40, 200);     // red
const cv::Scalar kObservableLine(200, 120, 0);  // blue
const cv::Scalar kReachableLine(40, 160, 40);   // green
const cv::Scalar kDistanceLine(0, 140, 0);      // green

// ---- Top view -------------------------------------------------------------------------------

std::vector<cv::Point> wedge(const detail::Frame& f, const ViewRecord& v, double hfov, double length) {
  constexpr int kArc = 12;
  std::vector<cv::Point> poly{f.px(v.x, v.y)};
  for (int i = 0; i <= kArc; ++i) {
    const double a = v.pan - hfov / 2 + hfov * i / kArc;
    poly.push_back(f.px(v.x + length * std::cos(a), v.y + length * std::sin(a)));
  }
  return poly;
}

// ---- Progress plot --------------------------------------------------------------------------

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

MapPicture write_top_view(const std::string& png_path, const world::Grid2D& grid,
                          const std::vector<ViewRecord>& views, const std::vector<Eigen::Vector2d>& path,
                          const TopViewStyle& style) {
  if (grid.width <= 0 || grid.height <= 0 || grid.cells.empty()) {
    cv::Mat img(60, 160, CV_8UC3, detail::kUnknownColour);
    centred_text(img, "no map", {80, 30}, 0.6, cv::Scalar(255, 255, 255));
    write_png(png_path, img);
    MapPicture pic;
    pic.width = img.cols;
    pic.height = img.rows;
    return pic;
  }
  if (grid.cells.size() != static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height))
    throw std::invalid_argument("top view: grid holds " + std::to_string(grid.cells.size()) + " cells, not " +
                                std::to_string(grid.width) + " x " + std::to_string(grid.height));
  if (!(grid.resolution > 0)) throw std::invalid_argument("top view: grid resolution must be > 0");
  const double ppc = map_pixels_per_cell(grid.width, grid.height, style.pixels_per_cell);

  const auto first = std::find_if(views.begin(), views.end(), known);
  const auto last = std::find_if(views.rbegin(), views.rend(), known);
  std::vector<Eigen::Vector2d> walked_m;
  for (const auto& p : path)
    if (p.allFinite()) walked_m.push_back(p);

  detail::Frame f;
  f.x0 = grid.origin_x;
  f.y0 = grid.origin_y;
  f.x1 = grid.origin_x + grid.width * grid.resolution;
  f.y1 = grid.origin_y + grid.height * grid.resolution;
  f.pixels_per_metre = ppc / grid.resolution;
  char title[160];
  const auto n = static_cast<std::size_t>(std::count_if(views.begin(), views.end(), known));
  std::snprintf(title, sizeof title, "top view: %.1f x %.1f m, %.2f m cells, %zu view%s", f.x1 - f.x0,
                f.y1 - f.y0, grid.resolution, n, n == 1 ? "" : "s");
  f.title = title;
  f.caption = style.caption;
  f.legend = detail::map_legend();
  if (walked_m.size() > 1)
    f.legend.push_back({[](cv::Mat& img, const cv::Rect& r) {
                          cv::line(img, {r.x, r.y + r.height / 2}, {r.x + r.width, r.y + r.height / 2},
                                   detail::kPathColour, 3, cv::LINE_8);
                        },
                        "walked path"});
  if (first != views.end()) {
    f.legend.push_back({[](cv::Mat& img, const cv::Rect& r) {
                          const std::vector<cv::Point> w{{r.x, r.y + r.height / 2},
                                                         {r.x + r.width, r.y},
                                                         {r.x + r.width, r.y + r.height}};
                          cv::fillConvexPoly(img, w, cv::Scalar(180, 200, 240), cv::LINE_AA);
                          cv::polylines(img, w, true, detail::kFrustumColour, 1, cv::LINE_AA);
                        },
                        style.number_views ? "view (field of view, number)" : "view (field of view)"});
    f.legend.push_back(
        {[](cv::Mat& img, const cv::Rect& r) {
           cv::circle(img, {r.x + r.width / 2, r.y + r.height / 2}, 6, detail::kFirstColour, 2, cv::LINE_AA);
         },
         "start (first view)"});
    f.legend.push_back(
        {[](cv::Mat& img, const cv::Rect& r) {
           cv::circle(img, {r.x + r.width / 2, r.y + r.height / 2}, 6, detail::kLastColour, 2, cv::LINE_AA);
         },
         "last view"});
  }
  if (style.target) f.legend.push_back(detail::target_entry());
  if (style.found) f.legend.push_back(detail::found_entry(style.found_label));
  f.layout();
  cv::Mat img = f.canvas();
  detail::draw_cells(img, f, grid, ppc);
  f.draw(img);

  // Everything on the map is drawn in its area alone (a wedge near the edge stops there).
  const cv::Rect area(f.pic.map.x, f.pic.map.y, f.pic.map.width, f.pic.map.height);
  cv::Mat map = img(area);
  const auto at = [&](double x, double y) { return f.px(x, y) - area.tl(); };

  // Frustums: translucent fill under an outline.
  std::vector<std::vector<cv::Point>> wedges;
  for (const auto& v : views)
    if (known(v)) {
      wedges.push_back(wedge(f, v, style.hfov, style.frustum_length));
      for (auto& q : wedges.back()) q -= area.tl();
    }
  if (!wedges.empty()) {
    cv::Mat mask(map.size(), CV_8U, cv::Scalar(0));
    cv::fillPoly(mask, wedges, cv::Scalar(255));
    cv::Mat tinted;
    cv::addWeighted(map, 0.7, cv::Mat(map.size(), map.type(), detail::kFrustumColour), 0.3, 0.0, tinted);
    tinted.copyTo(map, mask);
    cv::polylines(map, wedges, true, detail::kFrustumColour, 1, cv::LINE_AA);
  }

  // The walked path, without anti-aliasing so that its pixels keep its colour.
  std::vector<cv::Point> walked;
  for (const auto& p : walked_m) walked.push_back(at(p.x(), p.y()));
  if (walked.size() > 1) cv::polylines(map, walked, false, detail::kPathColour, 2, cv::LINE_8);

  // First and last views; then the numbers, dark on a light halo, behind each apex.
  constexpr int r = 8;
  if (first != views.end()) {
    cv::circle(map, at(first->x, first->y), r, detail::kFirstColour, 2, cv::LINE_AA);
    cv::circle(map, at(last->x, last->y), r + 4, detail::kLastColour, 2, cv::LINE_AA);
  }
  if (style.number_views) {
    constexpr double kScale = 0.45, kBack = r + 9;
    for (const auto& v : views) {
      if (!known(v)) continue;
      const cv::Point a = at(v.x, v.y);
      const cv::Point c(a.x - static_cast<int>(std::lround(std::cos(v.pan) * kBack)),
                        a.y + static_cast<int>(std::lround(std::sin(v.pan) * kBack)));
      centred_text(map, std::to_string(v.view), c, kScale, cv::Scalar(255, 255, 255), 3);
      centred_text(map, std::to_string(v.view), c, kScale, cv::Scalar(0, 0, 0), 1);
    }
  }
  // The search's truth and finding, last: on top of everything.
  if (style.target && style.target->allFinite())
    detail::draw_target(map, at(style.target->x(), style.target->y()));
  if (style.found && style.found->allFinite())
    detail::draw_found(map, at(style.found->x(), style.found->y()));
  write_png(png_path, img);
  return f.pic;
}

void write_progress_plot(const std::string& png_path, const std::vector<ViewRecord>& views) {
  // The legend goes right of the upper plot, where it hides no line.
  constexpr int kWidth = 920, kPanelHeight = 270, kLeft = 70, kRight = 225, kTop = 35, kBottom = 50;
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
    // Legend, right of the upper plot.
    const int rows = 1 + !observable.empty() + !reachable.empty();
    const cv::Rect box(top.area.x + top.area.width + 10, top.area.y, kRight - 18, 8 + 18 * rows);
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
    if (!reachable.empty()) entry(row++, kReachableLine, "reachable, % of truth's");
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
