// A value per floor cell over the map, with a colour bar (see heat_map.hpp).
#include "vsearch/report/heat_map.hpp"

#include "vsearch/report/canvas.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace vsearch::report {

namespace {

bool visible(float v) { return std::isfinite(v) && v > 0; }

// 256 colours of OpenCV's turbo map, index 0 (dark blue) to 255 (dark red).
std::vector<cv::Vec3b> turbo() {
  cv::Mat ramp(1, 256, CV_8U), colours;
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
  cv::applyColorMap(ramp, colours, cv::COLORMAP_TURBO);
  std::vector<cv::Vec3b> lut(256);
  for (int i = 0; i < 256; ++i) lut[i] = colours.at<cv::Vec3b>(0, i);
  return lut;
}

std::string value_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, v != 0 && (std::abs(v) < 1e-3 || std::abs(v) >= 1e4) ? "%.1e" : "%.3g", v);
  return buf;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}

}  // namespace

HeatGrid column_max(double origin_x, double origin_y, double resolution, int nx, int ny, int nz,
                    const std::vector<float>& p) {
  if (nx < 0 || ny < 0 || nz < 0)
    throw std::invalid_argument("column_max: sizes " + std::to_string(nx) + " x " + std::to_string(ny) +
                                " x " + std::to_string(nz) + " must be >= 0");
  const std::size_t column = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  if (p.size() != column * static_cast<std::size_t>(nz))
    throw std::invalid_argument("column_max: " + std::to_string(p.size()) + " values, not " +
                                std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz));
  HeatGrid h;
  h.origin_x = origin_x;
  h.origin_y = origin_y;
  h.resolution = resolution;
  h.nx = nx;
  h.ny = ny;
  h.values.assign(column, 0.0f);
  for (int iz = 0; iz < nz; ++iz)
    for (std::size_t i = 0; i < column; ++i) {
      const float v = p[static_cast<std::size_t>(iz) * column + i];
      if (std::isfinite(v)) h.values[i] = std::max(h.values[i], v);
    }
  return h;
}

MapPicture write_heat_map(const std::string& png_path, const world::Grid2D& base, const HeatGrid& heat,
                          const HeatMapStyle& style) {
  if (!(heat.resolution > 0)) throw std::invalid_argument("heat map: resolution must be > 0");
  if (heat.nx < 0 || heat.ny < 0 ||
      heat.values.size() != static_cast<std::size_t>(heat.nx) * static_cast<std::size_t>(heat.ny))
    throw std::invalid_argument("heat map: " + std::to_string(heat.values.size()) + " values, not " +
                                std::to_string(heat.nx) + " x " + std::to_string(heat.ny));
  const bool have_base = base.width > 0 && base.height > 0 && !base.cells.empty();
  if (have_base &&
      base.cells.size() != static_cast<std::size_t>(base.width) * static_cast<std::size_t>(base.height))
    throw std::invalid_argument("heat map: the base grid holds " + std::to_string(base.cells.size()) +
                                " cells, not " + std::to_string(base.width) + " x " +
                                std::to_string(base.height));
  if (have_base && !(base.resolution > 0))
    throw std::invalid_argument("heat map: base grid resolution must be > 0");

  // The frame: both extents.
  detail::Frame f;
  f.x0 = heat.origin_x;
  f.y0 = heat.origin_y;
  f.x1 = heat.origin_x + heat.nx * heat.resolution;
  f.y1 = heat.origin_y + heat.ny * heat.resolution;
  if (have_base) {
    f.x0 = std::min(f.x0, base.origin_x);
    f.y0 = std::min(f.y0, base.origin_y);
    f.x1 = std::max(f.x1, base.origin_x + base.width * base.resolution);
    f.y1 = std::max(f.y1, base.origin_y + base.height * base.resolution);
  }
  const double cell = have_base ? base.resolution : heat.resolution;
  if (!(f.x1 > f.x0) || !(f.y1 > f.y0)) {  // nothing to frame: a small picture that says so
    cv::Mat img(60, 200, CV_8UC3, detail::kUnknownColour);
    detail::centred_text(img, "no heat map", {100, 30}, 0.6, cv::Scalar(255, 255, 255));
    detail::write_png(png_path, img);
    MapPicture pic;
    pic.width = img.cols;
    pic.height = img.rows;
    return pic;
  }
  // The scale: log10 over decades below the max, or linear from 0.
  double vmax = 0;
  std::size_t imax = 0;
  for (std::size_t i = 0; i < heat.values.size(); ++i)
    if (visible(heat.values[i]) && heat.values[i] > vmax) {
      vmax = heat.values[i];
      imax = i;
    }
  const double decades = std::clamp(style.decades, 0.5, 12.0);
  const double lo = style.log_scale ? vmax * std::pow(10.0, -decades) : 0.0;
  const auto t_of = [&](double v) {
    return style.log_scale ? std::clamp((std::log10(v) - std::log10(lo)) / decades, 0.0, 1.0)
                           : std::clamp(v / vmax, 0.0, 1.0);
  };
  const std::vector<cv::Vec3b> lut = turbo();
  const auto colour = [&](double t) {
    return lut[static_cast<std::size_t>(std::lround(std::clamp(t, 0.0, 1.0) * 255))];
  };
  std::vector<std::pair<double, std::string>> labels;
  if (vmax > 0) {
    if (style.log_scale) {
      const int steps = static_cast<int>(std::floor(decades + 1e-9));
      for (int k = 0; k <= steps; ++k)
        labels.emplace_back(1.0 - k / decades, value_text(vmax * std::pow(10.0, -k)));
      if (decades - steps > 0.3) labels.emplace_back(0.0, value_text(lo));
    } else {
      const double step = detail::nice_step(vmax, 5);
      for (double v = 0; v <= vmax * (1 + 1e-9); v += step) labels.emplace_back(v / vmax, value_text(v));
      if (labels.back().first < 0.97) labels.emplace_back(1.0, value_text(vmax));
    }
  }
  std::vector<std::string> bar_title = lines(style.value_label);
  if (vmax > 0) bar_title.push_back(style.log_scale ? "(log scale)" : "(linear)");
  int label_w = 0, title_w = 0;
  for (const auto& [t, text] : labels) label_w = std::max(label_w, detail::text_size(text, 0.4).width);
  for (const auto& l : bar_title) title_w = std::max(title_w, detail::text_size(l, 0.42).width);
  // The right column: the bar's title, the bar, the inset's caption and the inset.
  constexpr int kBarGap = 28, kBarWidth = 20, kInset = 220, kInsetCaption = 40, kMinBar = 150;
  const std::string zoom_caption = "the max, enlarged:";
  // An inset only for a peak: a max that many cells share (the prior's) has no place to show.
  const auto near_max = std::count_if(heat.values.begin(), heat.values.end(),
                                      [&](float v) { return visible(v) && v >= 0.5 * vmax; });
  const bool peak = vmax > 0 && style.zoom_m > 0 && near_max <= 25;
  const int column = std::max({kBarWidth + 7 + label_w, title_w, peak ? kInset : 0}) - 6;
  f.right_margin = kBarGap + column + 16;
  const int title_h = 12 + 17 * static_cast<int>(bar_title.size());
  const double ppc =
      map_pixels_per_cell(static_cast<int>(std::lround((f.x1 - f.x0) / cell)),
                          static_cast<int>(std::lround((f.y1 - f.y0) / cell)), style.pixels_per_cell,
                          1400 - detail::kFrameLeft - f.right_margin - 20);
  f.pixels_per_metre = ppc / cell;
  // The inset enlarges at least 2.5 times and shows at least 3 cells of heat a side, else none.
  const double zoom_m = std::min(style.zoom_m, kInset / (2.5 * f.pixels_per_metre));
  const bool inset = peak && zoom_m >= 3 * heat.resolution;
  f.min_body_height = title_h + kMinBar + (inset ? kInsetCaption + kInset : 0);

  f.title = style.title;
  if (!(vmax > 0)) f.caption = "(nothing > 0 to draw)";
  f.legend = detail::map_legend();
  for (auto& e : f.legend) e.text += " (no heat)";
  if (!style.views.empty())
    f.legend.push_back(
        {[](cv::Mat& img, const cv::Rect& r) {
           const std::vector<cv::Point> w{
               {r.x, r.y + r.height / 2}, {r.x + r.width, r.y}, {r.x + r.width, r.y + r.height}};
           cv::polylines(img, w, true, detail::kInk, 3, cv::LINE_AA);
           cv::polylines(img, w, true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
         },
         style.views.size() == 1 ? "the view (field of view, number)" : "views (field of view, number)"});
  if (style.target) f.legend.push_back(detail::target_entry());
  if (style.found) f.legend.push_back(detail::found_entry(style.found_label));
  f.layout();
  cv::Mat img = f.canvas();
  world::Grid2D none;
  none.resolution = cell;
  const world::Grid2D& under = have_base ? base : none;
  detail::draw_cells(img, f, under, ppc);

  // The heat over the map's greys, a fifth of which shows through: the colour says the value (the
  // colour bar: how much), the walls stay in sight.
  const auto shade = [&](cv::Vec3b& px, double x, double y) {
    const int ix = static_cast<int>(std::floor((x - heat.origin_x) / heat.resolution));
    const int iy = static_cast<int>(std::floor((y - heat.origin_y) / heat.resolution));
    if (ix < 0 || iy < 0 || ix >= heat.nx || iy >= heat.ny) return;
    const float v = heat.at(ix, iy);
    if (!visible(v) || v < lo) return;
    const cv::Vec3b h = colour(t_of(v));
    for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>(std::lround(0.8 * h[k] + 0.2 * px[k]));
  };
  const auto& m = f.pic.map;
  if (vmax > 0)
    for (int r = m.y; r < m.y + m.height; ++r)
      for (int c = m.x; c < m.x + m.width; ++c) {
        const cv::Point2d w = f.world(c, r);
        shade(img.at<cv::Vec3b>(r, c), w.x, w.y);
      }
  f.draw(img);
  const int body = std::max(m.height, f.min_body_height);
  const int column_x = m.x + m.width + kBarGap;
  if (vmax > 0) {
    const cv::Rect bar(column_x, m.y + title_h, kBarWidth,
                       body - title_h - (inset ? kInsetCaption + kInset : 0));
    f.pic.colour_bar = {bar.x, bar.y, bar.width, bar.height};
    detail::draw_colour_bar(img, bar, colour, labels, bar_title);
  }

  // Views and markers: on the map, and again on the inset (same sizes in pixels, its own scale).
  const auto marks = [&](cv::Mat& on, const std::function<cv::Point(double, double)>& at, int diamond,
                         int ring) {
    for (const auto& v : style.views) {
      if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.pan))) continue;
      std::vector<cv::Point> w{at(v.x, v.y)};
      for (int i = 0; i <= 12; ++i) {
        const double a = v.pan - style.hfov / 2 + style.hfov * i / 12;
        w.push_back(at(v.x + style.frustum_length * std::cos(a), v.y + style.frustum_length * std::sin(a)));
      }
      cv::polylines(on, w, true, detail::kInk, 3, cv::LINE_AA);
      cv::polylines(on, w, true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      const cv::Point a = w.front();
      const cv::Point c(a.x - static_cast<int>(std::lround(std::cos(v.pan) * 16)),
                        a.y + static_cast<int>(std::lround(std::sin(v.pan) * 16)));
      detail::centred_text(on, std::to_string(v.view), c, 0.5, cv::Scalar(255, 255, 255), 3);
      detail::centred_text(on, std::to_string(v.view), c, 0.5, detail::kInk, 1);
    }
    // Hollow markers: the heat under them shows.
    if (style.target && style.target->allFinite())
      detail::draw_target(on, at(style.target->x(), style.target->y()), true, diamond);
    if (style.found && style.found->allFinite())
      detail::draw_found(on, at(style.found->x(), style.found->y()), ring);
  };
  const cv::Rect area(m.x, m.y, m.width, m.height);
  cv::Mat map = img(area);

  if (inset) {
    // The zoom_m square centred on the hottest cell's centre, drawn kInset pixels a side.
    const double cx = heat.origin_x + (static_cast<double>(imax % heat.nx) + 0.5) * heat.resolution;
    const double cy = heat.origin_y + (static_cast<double>(imax / heat.nx) + 0.5) * heat.resolution;
    const double half = zoom_m / 2, zppm = kInset / zoom_m;
    const cv::Rect box(column_x - 6, m.y + body - kInset, kInset, kInset);
    f.pic.inset = {box.x, box.y, box.width, box.height};
    cv::Mat zoom = img(box);
    const double grey_res = under.resolution > 0 ? under.resolution : cell;
    for (int r = 0; r < kInset; ++r)
      for (int c = 0; c < kInset; ++c) {
        const double x = cx - half + (c + 0.5) / zppm, y = cy + half - (r + 0.5) / zppm;
        const world::Cell2D cl =
            under.cells.empty() ? world::Cell2D::kUnknown
                                : under.at(static_cast<int>(std::floor((x - under.origin_x) / grey_res)),
                                           static_cast<int>(std::floor((y - under.origin_y) / grey_res)));
        const auto g = static_cast<std::uint8_t>(cl == world::Cell2D::kOccupied ? detail::kOccupiedColour[0]
                                                 : cl == world::Cell2D::kFree   ? detail::kFreeColour[0]
                                                                                : detail::kUnknownColour[0]);
        cv::Vec3b& px = zoom.at<cv::Vec3b>(r, c);
        px = cv::Vec3b(g, g, g);
        shade(px, x, y);
      }
    marks(
        zoom,
        [&](double x, double y) {
          return cv::Point(static_cast<int>(std::lround((x - cx + half) * zppm)),
                           static_cast<int>(std::lround((cy + half - y) * zppm)));
        },
        16, 30);  // larger: the enlarged cells inside them show
    cv::rectangle(img, {box.x - 1, box.y - 1, box.width + 2, box.height + 2}, detail::kInk, 1);
    char caption[64];
    std::snprintf(caption, sizeof caption, "%.2g x %.2g m, x%.1f", zoom_m, zoom_m, zppm / f.pixels_per_metre);
    cv::putText(img, zoom_caption, {box.x, box.y - 24}, detail::kFont, 0.42, detail::kInk, 1, cv::LINE_AA);
    cv::putText(img, caption, {box.x, box.y - 7}, detail::kFont, 0.42, detail::kInk, 1, cv::LINE_AA);
    // Where it is on the map.
    const cv::Point a = f.px(cx - half, cy + half), b = f.px(cx + half, cy - half);
    cv::rectangle(map, a - area.tl(), b - area.tl(), detail::kInk, 3);
    cv::rectangle(map, a - area.tl(), b - area.tl(), cv::Scalar(255, 255, 255), 1);
  }
  marks(
      map, [&](double x, double y) { return f.px(x, y) - area.tl(); }, 11, 16);
  detail::write_png(png_path, img);
  return f.pic;
}

}  // namespace vsearch::report
