// PNG pictures of the visibility map (see pictures.hpp): OpenCV draws and encodes.
#include "vsearch/visibility/pictures.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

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

  const std::string a = (std::filesystem::path(dir) / "clusters.png").string();
  const std::string b = (std::filesystem::path(dir) / "candidates.png").string();
  write(a, clusters_img);
  write(b, cand_img);
  return {a, b};
}

}  // namespace vsearch::visibility
