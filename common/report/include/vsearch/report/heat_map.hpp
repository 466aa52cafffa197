// A value per floor cell drawn as a heat map over the map's top view, with a colour bar: the
// search's target probability (its max over height), once at the end and once at the first
// detection. Same frame, axes, scale bar and markers as write_top_view (pictures.hpp).
#pragma once

#include "vsearch/report/pictures.hpp"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace vsearch::report {

// Values on a 2D grid of the floor plane: row-major, x fastest; cell (0, 0)'s min corner at
// (origin_x, origin_y). A value that is not finite or not > 0 is "nothing there".
struct HeatGrid {
  double origin_x = 0, origin_y = 0, resolution = 0;
  int nx = 0, ny = 0;
  std::vector<float> values;
  float at(int ix, int iy) const { return values[static_cast<std::size_t>(iy) * nx + ix]; }
};

// The max over iz of a 3D grid's p[ix + nx (iy + ny iz)] (the TargetProbability message's
// layout). Throws std::invalid_argument if p does not hold nx x ny x nz values or a size is < 0.
HeatGrid column_max(double origin_x, double origin_y, double resolution, int nx, int ny, int nz,
                    const std::vector<float>& p);

struct HeatMapStyle {
  std::string title;                      // the title line
  std::string value_label = "value";      // over the colour bar ('\n' breaks the line)
  bool log_scale = true;                  // colours by log10(value)...
  double decades = 4;                     // ...from max 10^-decades to max; a linear scale: 0 to max
  double pixels_per_cell = 0;             // of the base map (0: automatic, map_pixels_per_cell)
  std::optional<Eigen::Vector2d> target;  // the target's true position (hollow magenta diamond)
  std::optional<Eigen::Vector2d> found;   // where it was found (white ring)
  std::string found_label = "found at";
  std::vector<ViewRecord> views;  // outlined as frusta, numbered (the view that detected, say)
  double hfov = 33.0 * M_PI / 180, frustum_length = 1.0;
  double zoom_m = 1.0;  // the inset's side: at most this many metres around the hottest cell, enlarged
                        // at least 2.5 times (no inset when that is under 3 cells, when more than
                        // 25 cells are within half the max: no peak, or when 0)
};

// The heat map over the base map (greys as in the top view; an empty base: unknown), framed on the
// union of the base's and the heat grid's extents. A cell of heat whose value is at least the
// scale's bottom is drawn in its colour (OpenCV's turbo colour map: dark blue low, dark red at
// the max), 4/5 of it over 1/5 of the base's grey (the walls stay in sight); the others leave the
// base map. At the right a colour bar with its numbers and under it an inset, the zoom_m x zoom_m
// metres around the hottest cell enlarged (outlined on the map: a peak of a few cells would hide
// under the markers otherwise); under the map the scale bar and the legend. The image is about
// 1300 pixels wide (map_pixels_per_cell, less the room the colour bar takes). Returns where it
// drew what. Throws std::invalid_argument if the
// heat grid's values are not nx x ny or its resolution is not > 0 (or the base is malformed as
// for write_top_view), std::runtime_error naming the file if it cannot be written. A heat grid
// with nothing > 0 draws the base alone and says so in the title.
MapPicture write_heat_map(const std::string& png_path, const world::Grid2D& base, const HeatGrid& heat,
                          const HeatMapStyle& style = {});

}  // namespace vsearch::report
