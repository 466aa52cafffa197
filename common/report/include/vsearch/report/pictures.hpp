// The mission report's pictures and table: what a finished mission looked like, view after view.
//
//   write_top_view       the final 2D map seen from above (north up: image row 0 is the map's
//                        max y), with the walked path and each view's frustum drawn on it.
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

struct TopViewStyle {
  double hfov = 33.0 * M_PI / 180;  // radians, the wedge's opening
  double frustum_length = 1.0;      // metres, the wedge's length
  int pixels_per_cell = 2;          // clamped to [1, 32]
  bool number_views = true;         // write each view's number next to its apex
  std::string caption;              // written at the top left when not empty (what the map is)
};

// Top view of the final map: free cells light, occupied dark, unknown mid grey, pixels_per_cell
// pixels a cell. On it, bottom to top: each view's frustum as a translucent orange wedge (apex at
// the view's x, y, opening hfov about pan, length frustum_length metres); the walked path
// (polyline of body positions, world metres) in blue; the first view marked by a green ring, the
// last by a red one; each view's number behind its apex when number_views. Views or path points
// that are not finite are left out. Throws std::runtime_error naming the file if it cannot be
// written, std::invalid_argument if grid.cells does not hold width x height cells or the
// resolution is not > 0; an empty grid (no cells) gives a small image that says "no map".
void write_top_view(const std::string& png_path, const world::Grid2D& grid,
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
