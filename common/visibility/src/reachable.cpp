// The reachable area on the 2D projection (see reachable.hpp): OpenCV's distance transform
// inflates the obstacles, its connected components give the part joined to the robot's cell.
#include "vsearch/visibility/reachable.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <sstream>

namespace vsearch::visibility {

ReachableArea reachable_area(const world::Grid2D& g, const ConfigGrid& grid, double robot_x, double robot_y,
                             const ReachableParams& params) {
  ReachableArea out;
  out.mask.assign(grid.cells(), 0);
  auto where = [&] {
    std::ostringstream s;
    s << "robot at (" << robot_x << ", " << robot_y << ")";
    return s.str();
  };
  auto fail = [&](ReachableArea::Error kind, std::string why) {
    out.kind = kind;
    out.error = std::move(why);
    return out;
  };
  if (!std::isfinite(robot_x) || !std::isfinite(robot_y))
    return fail(ReachableArea::Error::kOutsideMap, where() + " is outside the map (not a finite position)");
  if (g.width <= 0 || g.height <= 0 || g.cells.size() != static_cast<std::size_t>(g.width) * g.height)
    return fail(ReachableArea::Error::kOutsideMap, where() + " is outside the map (the 2D map is empty)");
  if (std::abs(g.resolution - grid.resolution) > 1e-9)
    return fail(ReachableArea::Error::kBadMap, "2D map resolution " + std::to_string(g.resolution) +
                                                   " differs from the grid's " + std::to_string(grid.resolution));
  const double res = g.resolution;
  // Cells by voxel column (keys), as the octree and the grid count them: no rounding of the
  // origin's metres decides which column the robot is in.
  // (OctoMap's coordToKey: floor(x * (1 / res)).)
  const double inv = 1.0 / res;
  const long kx0 = std::lround(g.origin_x * inv), ky0 = std::lround(g.origin_y * inv);
  const int rx = static_cast<int>(static_cast<long>(std::floor(robot_x * inv)) - kx0);
  const int ry = static_cast<int>(static_cast<long>(std::floor(robot_y * inv)) - ky0);
  if (rx < 0 || ry < 0 || rx >= g.width || ry >= g.height) {
    std::ostringstream s;
    s << where() << " is outside the map (x in [" << g.origin_x << ", " << g.origin_x + g.width * res << "], y in ["
      << g.origin_y << ", " << g.origin_y + g.height * res << "])";
    return fail(ReachableArea::Error::kOutsideMap, s.str());
  }
  // The robot's own cell is walkable whatever the map says: it stands there (own() below).
  const cv::Mat cells(g.height, g.width, CV_8U, const_cast<std::uint8_t*>(g.cells.data()));
  const double own2 = std::pow(params.footprint_radius / res, 2);
  auto own = [&](int x, int y) { return (x - rx) * (x - rx) + (y - ry) * (y - ry) <= own2; };  // nearer than the footprint: the robot or artefacts
  // Distance (cells) from each cell to the nearest obstacle cell (those under the robot ignored).
  cv::Mat not_obstacle = cells != static_cast<int>(world::Cell2D::kOccupied);
  for (int y = std::max(0, ry - static_cast<int>(params.footprint_radius / res) - 1);
       y <= std::min(g.height - 1, ry + static_cast<int>(params.footprint_radius / res) + 1); ++y)
    for (int x = std::max(0, rx - static_cast<int>(params.footprint_radius / res) - 1);
         x <= std::min(g.width - 1, rx + static_cast<int>(params.footprint_radius / res) + 1); ++x)
      if (own(x, y)) not_obstacle.at<std::uint8_t>(y, x) = 255;
  cv::Mat dist;
  cv::distanceTransform(not_obstacle, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // A cell is clear when its centre is at least footprint + margin from the nearest obstacle
  // cell's edge (half a cell nearer than its centre).
  const float inflate = static_cast<float>((params.footprint_radius + params.safety_margin) / res + 0.5);
  const double blind2 = std::pow(params.blind_radius / res, 2);
  const float clearance = dist.at<float>(ry, rx);  // the robot's own: it may step away, never nearer
  cv::Mat walkable(g.height, g.width, CV_8U);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const auto c = static_cast<world::Cell2D>(cells.at<std::uint8_t>(y, x));
      const bool blind = (x - rx) * (x - rx) + (y - ry) * (y - ry) <= blind2;
      const bool open = c == world::Cell2D::kFree || (c == world::Cell2D::kUnknown && (params.unknown_walkable || blind)) ||
                        (c == world::Cell2D::kOccupied && own(x, y));
      const float d = dist.at<float>(y, x);
      walkable.at<std::uint8_t>(y, x) = (x == rx && y == ry) ||
                                        (open && (d >= inflate || (blind && d >= clearance)));
    }
  // Bridges over unseen floor (unknown or partly seen, clear of the inflated obstacles, near a
  // walkable cell): they join the area's parts, and are no part of it.
  cv::Mat joined = walkable;
  if (params.bridge > 0) {
    cv::Mat to_walkable;
    cv::distanceTransform(walkable == 0, to_walkable, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    const float reach = static_cast<float>(params.bridge / res);
    joined = walkable.clone();
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const auto c = static_cast<world::Cell2D>(cells.at<std::uint8_t>(y, x));
        if ((c == world::Cell2D::kUnknown || c == world::Cell2D::kSeen) && dist.at<float>(y, x) >= inflate &&
            to_walkable.at<float>(y, x) <= reach)
          joined.at<std::uint8_t>(y, x) = 1;
      }
  }
  cv::Mat labels;
  cv::connectedComponents(joined, labels, 4, CV_32S);
  const int mine = labels.at<int>(ry, rx);
  // Config cell (ix, iy) is 2D cell (ix + ox, iy + oy): both grids are aligned with the voxel columns.
  const int ox = static_cast<int>(grid.key_x0 - 32768 - kx0);
  const int oy = static_cast<int>(grid.key_y0 - 32768 - ky0);
  for (int iy = 0; iy < grid.ny; ++iy)
    for (int ix = 0; ix < grid.nx; ++ix) {
      const int x = ix + ox, y = iy + oy;
      if (x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
      if (walkable.at<std::uint8_t>(y, x) && labels.at<int>(y, x) == mine) {
        out.mask[static_cast<std::size_t>(iy) * grid.nx + ix] = 1;
        ++out.cells;
      }
    }
  return out;
}

}  // namespace vsearch::visibility
