// The views the mission adds to the visibility map's candidates, as geometry on plain data:
// - the repeat rule: two views are the same when their positions are nearer than distance and
//   both pan (wrapped) and, with tilt, tilt differ by less than angle;
// - ring views of a position (a detection to confirm, or the oracle's truth): from distances
//   1.5, 2.0, 1.2, 2.5 m (the detector is sure there, preferred first), 16 bearings each, the
//   camera aimed at the position (tilt = atan2(z - z_head, r)), tilts outside the head's limits
//   dropped; or from the distances where the detector model is sure of a place (sure_distances:
//   the wide search's views of its most probable places);
// - look-around views from where the robot stands: 8 pans from its own (0, +45, -45, +90, ...
//   degrees) at each of the given tilts, in that order.
#pragma once

#include "vsearch/core/geometry.hpp"

#include <Eigen/Core>

#include <vector>

namespace vsearch::planning {

struct RepeatRule {
  double distance = 0.3;  // metres
  double angle = 0.349;   // radians (20 degrees)
  bool tilt = true;       // tilt counts too (searching: a table top and the floor below it are
                          // two views); exploring, a re-look from the same place at another tilt
                          // sees mostly the same space (measured: 32 % of the observable lab left
                          // unknown after 50 views with tilt, 24 % without)
};
bool same_view(const core::SensorConfiguration& a, const core::SensorConfiguration& b, const RepeatRule& rule);
// Whether v is the same view as any of seen.
bool seen_before(const core::SensorConfiguration& v, const std::vector<core::SensorConfiguration>& seen,
                 const RepeatRule& rule);

struct RingView {
  core::SensorConfiguration view;
  double distance;  // metres from the position, horizontally
  int ring;         // 0 for the preferred distance, 1 the next, ...
};
std::vector<RingView> ring_views(const Eigen::Vector3d& position, double z_head, double tilt_min, double tilt_max);
// The same at the given horizontal distances (ring i: radii[i]), `bearings` views each.
std::vector<RingView> ring_views(const Eigen::Vector3d& position, double z_head, double tilt_min, double tilt_max,
                                 const std::vector<double>& radii, int bearings = 16);

// Where the detector is sure of a place dz below the camera (dz = z_head - z): the elevation at
// most elevation_full and the distance in [rmin, r0] (the detector model's full resolution), so
// horizontally from near = max(|dz| / tan(elevation_full), sqrt(rmin^2 - dz^2)) to
// far = sqrt(r0^2 - dz^2). Three rings: a tenth into the band from near, its middle, a tenth
// short of far; empty when far < near (no such view: a place too far below or above the head).
std::vector<double> sure_distances(double dz, double rmin, double r0, double elevation_full);

std::vector<core::SensorConfiguration> look_around_views(const core::SensorConfiguration& here,
                                                         const std::vector<double>& tilts);

}  // namespace vsearch::planning
