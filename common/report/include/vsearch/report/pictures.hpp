// The mission report's pictures and table: what a finished mission looked like, view after view.
//
//   write_top_view       the final 2D map seen from above (north up: image row 0 is the map's
//                        max y), with the walked path and each view's frustum drawn on it, axes
//                        in metres, a scale bar and a legend; for a search the target's true
//                        position and where it was found.
//   write_heat_map       (heat_map.hpp) a value per floor cell over the same frame, with a
//                        colour bar: the target probability.
//   write_progress_plot  unknown % and distance walked against the view number.
//   write_progress_csv   the same numbers as a table, one line per view.
//
// Pictures are PNG whatever the file's extension says (OpenCV draws and encodes them, privately:
// it does not appear here). Every writer throws std::runtime_error naming the file it could not
// write; it does not create missing directories.
#pragma once

#include "vsearch/world_model/projection.hpp"

#include <Eigen/Core>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::report {

// One view of the mission, as the mission recorded it.
struct ViewRecord {
  int view = 0;                            // 1-based
  double x = 0, y = 0, pan = 0, tilt = 0;  // the sensor configuration the view was taken at
                                           // (pan: world azimuth, radians)
  double unknown_percent = 0;              // of the environment, after this view
  double observable_unknown_percent = -1;  // of the voxels observable from the reachable area
                                           // (-1: not known)
  double distance_m = 0;                   // walked so far
  double reachable_percent = -1;           // the candidates' reachable area, % of the truth's (-1: not known)
};

// A rectangle of an image, in pixels (x: column, y: row of its top left corner).
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
  bool contains(double col, double row) const {
    return col >= x && col < x + width && row >= y && row < y + height;
  }
};

// Where a map picture put things: the map area (world to pixel below), the strip under it with the
// scale bar and the legend, and a heat map's colour bar and zoomed inset (empty in a top view).
struct MapPicture {
  int width = 0, height = 0;  // the image's
  PixelRect map, legend, scale_bar, colour_bar, inset;
  double origin_x = 0, origin_y = 0;  // world position of the map area's bottom left corner
  double pixels_per_metre = 0;
  // The pixel (column, row, continuous: floor them to index the image) of world (x, y).
  Eigen::Vector2d pixel(double x, double y) const {
    return {map.x + (x - origin_x) * pixels_per_metre,
            map.y + map.height - (y - origin_y) * pixels_per_metre};
  }
};

// The map's scale, shared by the top view and the heat maps: pixels_per_cell > 0 is taken as it
// is (clamped to [0.05, 32]); 0 makes the map about width_px pixels wide whatever its size (an
// integer number of pixels a cell when that costs less than 15 %), at most 1400 pixels tall and
// 32 pixels a cell. Below 1 pixel a cell (a huge map) a pixel shows the darkest cell it covers:
// occupied over unknown over free, so that thin walls stay.
double map_pixels_per_cell(int width_cells, int height_cells, double pixels_per_cell = 0,
                           double width_px = 1200);

struct TopViewStyle {
  double hfov = 33.0 * M_PI / 180;        // radians, the wedge's opening
  double frustum_length = 1.0;            // metres, the wedge's length
  double pixels_per_cell = 0;             // 0: automatic (map_pixels_per_cell)
  bool number_views = true;               // write each view's number next to its apex
  std::string caption;                    // written in the title line when not empty (what the map is)
  std::optional<Eigen::Vector2d> target;  // a search: the target's true position (magenta diamond)
  std::optional<Eigen::Vector2d> found;   // a search: where it was found (white ring)
  std::string found_label = "found at";   // the legend's words for the ring
};

// Top view of the final map: free cells light, occupied dark, unknown mid grey, at
// map_pixels_per_cell. On it, bottom to top: each view's frustum as a translucent orange wedge
// (apex at the view's x, y, opening hfov about pan, length frustum_length metres); the walked path
// (polyline of body positions, world metres) in blue; the first view (the start) marked by a
// green ring, the last by a red one; each view's number behind its apex when number_views; the
// target and the found position when given. Around the map: a title line (the map's size, the
// caption), tick labels in metres on its left and bottom edges, and under it a scale bar and a
// legend of what is drawn. Views or path points that are not finite are left out. Returns where
// it drew what. Throws std::runtime_error naming the file if it cannot be written,
// std::invalid_argument if grid.cells does not hold width x height cells or the resolution is not
// > 0; an empty grid (no cells) gives a small image that says "no map" (and an empty MapPicture
// but for its size).
MapPicture write_top_view(const std::string& png_path, const world::Grid2D& grid,
                          const std::vector<ViewRecord>& views, const std::vector<Eigen::Vector2d>& path,
                          const TopViewStyle& style = {});

// Two stacked line plots against the view number, views in the order given: on top unknown %
// (0..100; with the observable-unknown % as a second line and a legend when any view knows it,
// views where it is not known left out of that line), below the distance walked (m). Both with
// axes, grid and tick labels. No views gives empty axes.
void write_progress_plot(const std::string& png_path, const std::vector<ViewRecord>& views);

// Same data as CSV, a header then one line per view in the order given:
//   view,x,y,pan_deg,tilt_deg,unknown_percent,observable_unknown_percent,distance_m
// Angles in degrees; observable_unknown_percent is -1 where not known.
void write_progress_csv(const std::string& csv_path, const std::vector<ViewRecord>& views);

}  // namespace vsearch::report
