// PNG pictures of the visibility map (see pictures.hpp): OpenCV draws and encodes. Each in a white
// frame with a title line and, at its right, the colour bar that says what its colours count.
#include "vsearch/visibility/pictures.hpp"

#include "vsearch/report/canvas.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

namespace vsearch::visibility {

namespace {

// Top view over the configuration grid, +y up: obstacles dark, free light, unknown grey.
cv::Mat top_view(const PictureInputs& in) {
  const ConfigGrid& grid = in.map->grid();
  cv::Mat img(grid.ny, grid.nx, CV_8UC3, cv::Scalar(128, 128, 128));
  if (in.obstacles && in.obstacles->width > 0) {
    const auto& g = *in.obstacles;
    for (int iy = 0; iy < grid.ny; ++iy)
      for (int ix = 0; ix < grid.nx; ++ix) {
        const int x = static_cast<int>(std::floor((grid.x_of(ix) - g.origin_x) / g.resolution));
        const int y = static_cast<int>(std::floor((grid.y_of(iy) - g.origin_y) / g.resolution));
        const auto c = g.at(x, y);
        const int v = c == world::Cell2D::kOccupied ? 30 : c == world::Cell2D::kFree ? 225 : 128;
        img.at<cv::Vec3b>(grid.ny - 1 - iy, ix) = cv::Vec3b(v, v, v);
      }
  }
  return img;
}

cv::Point pixel(const ConfigGrid& grid, double x, double y, int scale) {
  const double fx = (x - (grid.x_of(0) - grid.resolution / 2)) / grid.resolution;
  const double fy = (y - (grid.y_of(0) - grid.resolution / 2)) / grid.resolution;
  return {static_cast<int>(std::lround(fx * scale)), static_cast<int>(std::lround((grid.ny - fy) * scale))};
}

using report::detail::draw_colour_bar;
using report::detail::nice_step;
int text_width(const std::string& text, double scale) { return report::detail::text_size(text, scale).width; }

// The map picture in a white frame: the title line above, at the right a colour bar from 0 (its
// bottom, colour(0)) to vmax (its top, colour(1)) with its numbers and its own title lines.
cv::Mat framed(const cv::Mat& map, const std::string& title, const std::vector<std::string>& bar_title,
               const std::function<cv::Vec3b(double)>& colour, double vmax) {
  constexpr int kLeft = 10, kTop = 34, kGap = 24, kBar = 20;
  const cv::Scalar ink(0, 0, 0);
  std::vector<std::pair<double, std::string>> labels;
  if (vmax > 0) {
    const double step = std::max(1.0, nice_step(vmax, 5));  // counts: whole numbers
    for (double v = 0; v <= vmax * (1 + 1e-9); v += step)
      labels.emplace_back(v / vmax, std::to_string(std::lround(v)));
    if (labels.back().first < 0.97) labels.emplace_back(1.0, std::to_string(std::lround(vmax)));
  }
  int label_w = 0, title_w = 0;
  for (const auto& l : labels) label_w = std::max(label_w, text_width(l.second, 0.4));
  for (const auto& t : bar_title) title_w = std::max(title_w, text_width(t, 0.42));
  const int title_h = 12 + 17 * static_cast<int>(bar_title.size());
  const int right = kGap + std::max(kBar + 7 + label_w, title_w) + 16;
  const int body = std::max(map.rows, title_h + 160);
  cv::Mat img(kTop + body + 10, std::max(kLeft + map.cols + right, kLeft + text_width(title, 0.55) + 10),
              CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(img(cv::Rect(kLeft, kTop, map.cols, map.rows)));
  cv::putText(img, title, {kLeft, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, ink, 1, cv::LINE_AA);
  if (!(vmax > 0)) return img;
  const cv::Rect bar(kLeft + map.cols + kGap, kTop + title_h, kBar, body - title_h);
  draw_colour_bar(img, bar, colour, labels, bar_title);
  return img;
}

void write(const std::string& path, const cv::Mat& img) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write " + path + ": " + e.what());
  }
  if (!ok) throw std::runtime_error("cannot write " + path);
}

}  // namespace

std::vector<std::string> write_pictures(const std::string& dir, const PictureInputs& in) {
  if (!in.map) throw std::invalid_argument("pictures: no visibility map");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir + ": " + ec.message());
  const ConfigGrid& grid = in.map->grid();
  const int scale = std::clamp(in.scale, 1, 16);
  const std::vector<std::uint8_t> none;
  const auto& reachable = in.reachable ? *in.reachable : none;

  // Cluster visibility heat map (paper Fig. 2) over the reachable area.
  const auto cl = clusters(*in.map, reachable);
  const std::uint64_t top = cl.empty() ? 0 : *std::max_element(cl.begin(), cl.end());
  cv::Mat base = top_view(in);
  cv::Mat heat_in(grid.ny, grid.nx, CV_8U, cv::Scalar(0));
  for (int iy = 0; iy < grid.ny; ++iy)
    for (int ix = 0; ix < grid.nx; ++ix) {
      const std::uint64_t c = cl[static_cast<std::size_t>(iy) * grid.nx + ix];
      heat_in.at<std::uint8_t>(grid.ny - 1 - iy, ix) =
          top ? static_cast<std::uint8_t>(std::lround(255.0 * static_cast<double>(c) / static_cast<double>(top))) : 0;
    }
  cv::Mat heat;
  cv::applyColorMap(heat_in, heat, cv::COLORMAP_JET);
  for (int iy = 0; iy < grid.ny; ++iy)
    for (int ix = 0; ix < grid.nx; ++ix)
      if (cl[static_cast<std::size_t>(iy) * grid.nx + ix] > 0)
        base.at<cv::Vec3b>(grid.ny - 1 - iy, ix) = heat.at<cv::Vec3b>(grid.ny - 1 - iy, ix);
  cv::Mat clusters_img;
  cv::resize(base, clusters_img, cv::Size(grid.nx * scale, grid.ny * scale), 0, 0, cv::INTER_NEAREST);
  const cv::Point robot = pixel(grid, in.robot_x, in.robot_y, scale);
  cv::circle(clusters_img, robot, 3 * scale, cv::Scalar(255, 255, 255), -1);
  cv::circle(clusters_img, robot, 3 * scale, cv::Scalar(0, 0, 0), 1);

  // Candidates: arrows in their pan direction, brighter for higher visibility.
  cv::Mat cand_img;
  cv::resize(top_view(in), cand_img, cv::Size(grid.nx * scale, grid.ny * scale), 0, 0, cv::INTER_NEAREST);
  if (in.candidates && !in.candidates->empty()) {
    const double vmax = in.candidates->front().visibility;
    const VisibilityParams& p = in.map->params();
    for (auto it = in.candidates->rbegin(); it != in.candidates->rend(); ++it) {
      const double t = vmax > 0 ? it->visibility / vmax : 0;
      const cv::Point a = pixel(grid, grid.x_of(it->ix), grid.y_of(it->iy), scale);
      const double pan = p.pan_center(it->k);
      const cv::Point b(a.x + static_cast<int>(std::lround(std::cos(pan) * 4 * scale)),
                        a.y - static_cast<int>(std::lround(std::sin(pan) * 4 * scale)));
      cv::arrowedLine(cand_img, a, b, cv::Scalar(255 * (1 - t), 40, 255 * t), 1, cv::LINE_AA, 0, 0.3);
    }
  }
  cv::circle(cand_img, robot, 3 * scale, cv::Scalar(0, 200, 0), -1);

  // The frames: titles and colour bars (the clusters' jet from 1 to the top, the arrows' blue to red).
  char where[96];
  std::snprintf(where, sizeof where, ", robot at (%.2f, %.2f), %.2f m cells", in.robot_x, in.robot_y,
                grid.resolution);
  cv::Mat jet_in(1, 256, CV_8U), jet;
  for (int i = 0; i < 256; ++i) jet_in.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
  cv::applyColorMap(jet_in, jet, cv::COLORMAP_JET);
  const auto jet_colour = [&](double t) {
    return jet.at<cv::Vec3b>(0, static_cast<int>(std::lround(std::clamp(t, 0.0, 1.0) * 255)));
  };
  const auto arrow_colour = [](double t) {
    return cv::Vec3b(cv::saturate_cast<std::uint8_t>(255 * (1 - t)), 40, cv::saturate_cast<std::uint8_t>(255 * t));
  };
  const double vmax = in.candidates && !in.candidates->empty() ? in.candidates->front().visibility : 0.0;
  clusters_img = framed(clusters_img, std::string("cluster visibility over the reachable area") + where,
                        {"cluster visibility", "(sum over pan, tilt)"}, jet_colour, static_cast<double>(top));
  cand_img =
      framed(cand_img, std::to_string(in.candidates ? in.candidates->size() : 0) + " candidate views" + where,
             {"candidate's", "visibility"}, arrow_colour, vmax);

  const std::string a = (std::filesystem::path(dir) / "clusters.png").string();
  const std::string b = (std::filesystem::path(dir) / "candidates.png").string();
  write(a, clusters_img);
  write(b, cand_img);
  return {a, b};
}

}  // namespace vsearch::visibility
