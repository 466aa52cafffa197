// The target presence probability p(v, t) over the voxels of a box-shaped grid and its Bayesian
// update after a view (paper §III-H, after Ye & Tsotsos' sensor planning for object search):
// a view without detection lowers p where the detector would have seen the target, a detection
// raises p around the detected position in proportion to its likelihood; after each update
// sum p = 1. Plain data, no DDS.
//
// Grid: voxel i = ix + nx (iy + ny iz) (x fastest), centre origin + (ix + 0.5, iy + 0.5,
// iz + 0.5) resolution. A grid is consistent when origin is finite, resolution finite > 0,
// nx, ny, nz >= 1, p.size() == nx ny nz and every p finite >= 0; the updates throw
// std::invalid_argument (naming what) on an inconsistent grid, leaving it unchanged.
// Every throwing function leaves its grid unchanged when it throws.
#pragma once

#include "vsearch/core/geometry.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::probability {

// p(v, t), one value per voxel; sum 1 over all voxels (those that cannot hold the target hold 0).
struct ProbabilityGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // min corner (metres)
  double resolution = 0.05;                          // voxel edge (metres)
  int nx = 0, ny = 0, nz = 0;
  std::vector<double> p;

  // The centre of voxel i (see the top of this file); std::out_of_range if i >= size().
  Eigen::Vector3d centre(std::size_t i) const;
  // The index of voxel (ix, iy, iz) (no bounds check).
  std::size_t index(int ix, int iy, int iz) const {
    return static_cast<std::size_t>(ix) +
           static_cast<std::size_t>(nx) * (static_cast<std::size_t>(iy) + static_cast<std::size_t>(ny) * iz);
  }
  // The voxel that holds point x; std::nullopt outside the grid (or for a non-finite x).
  std::optional<std::size_t> voxel_at(const Eigen::Vector3d& x) const;
  // Throws std::invalid_argument, naming who and what, unless the grid is consistent (see the top).
  void validate(const std::string& who) const;
  // nx ny nz (0 if any is <= 0); not p.size().
  std::size_t size() const;
  // Sum of p, in index order.
  double sum() const;
};

// Uniform over the voxels for which can_hold(i) is true (e.g. unknown or free where the object
// fits): those hold 1 / count, the others 0. can_hold is called once per voxel, in index order.
// Throws std::invalid_argument on a non-finite origin, a resolution not finite > 0, a size not
// >= 1, or when no voxel can hold the target.
ProbabilityGrid uniform(Eigen::Vector3d origin, double resolution, int nx, int ny, int nz,
                        const std::function<bool(std::size_t)>& can_hold);

// The detector (paper §III-H): it sees a target within [rmin, rmax] of the camera, inside the
// hfov x vfov field of view, with probability p_max scaled by the resolution factor rho.
struct DetectorModel {
  double rmin = 0.5;                                     // metres, > 0
  double rmax = 3.0;                                     // metres, > rmin, finite
  double hfov = 33.0 * 3.14159265358979323846 / 180.0;   // radians, in (0, pi)
  double vfov = 25.1 * 3.14159265358979323846 / 180.0;   // radians, in (0, pi)
  double p_max = 0.9;                                    // in [0, 1]
  double z_head = 1.4;                                   // camera height (metres), finite
  double rho_range = 0;  // r0 of rho below (metres, finite >= 0; 0: rmin): the distance up to which
                         // the image resolves the object fully (the measured detection rate is ~1)
  // Steep views: with phi the camera's elevation seen from the voxel (radians, |angle| above or
  // below its horizontal), b is scaled by eta(phi) = 1 up to elevation_full, 0 from elevation_zero
  // on, linear in between: the target's textured faces are vertical and SIFT loses them when seen
  // from high above (build/bin/detector_range --elevations). 0 <= full <= zero <= pi/2; the
  // defaults (pi/2, pi/2) leave b as it was.
  double elevation_full = 3.14159265358979323846 / 2;
  double elevation_zero = 3.14159265358979323846 / 2;
};

// b(v): the probability that the detector detects the target if it is at voxel_centre, seen
// from c (camera core::sensor_pose(c, m.z_head)). With q the centre in the optical frame
// (z forward, x right, y down), d = |q| and cos(theta) = q.z / d (theta: angle off the line of
// sight): b = p_max * min(1, (r0 / d)^2 cos(theta)) * eta(phi), r0 = rho_range or rmin, when rmin <= d <= rmax and q is in the
// frustum, q.z > 0, |q.x| <= q.z tan(hfov / 2), |q.y| <= q.z tan(vfov / 2) (bounds included);
// else 0. Occlusion is not modelled here (see update_miss's visible).
// Throws std::invalid_argument naming the parameter on a bad model (ranges above), a non-finite
// configuration or a non-finite voxel_centre.
double detection_probability(const DetectorModel& m, const core::SensorConfiguration& c,
                             const Eigen::Vector3d& voxel_centre);

// A view without detection with detection probabilities b (one per voxel, each in [0, 1]):
// p'(v) = p(v) (1 - b(v)) / N, N = sum_u p(u) (1 - b(u)) (= 1 - sum_u p(u) b(u) when sum p = 1;
// dividing by the actual sum keeps sum p' = 1 to rounding). Returns the prior probability of
// detection P = sum_u p(u) b(u). Throws std::invalid_argument if b.size() != g.size() or a b is
// not in [0, 1] (or the grid is inconsistent), std::domain_error if P >= 1 - 1e-12 or N <= 0
// (the view was certain to see the target: a miss is impossible).
double update_miss_with(ProbabilityGrid& g, const std::vector<double>& b);

// A view from c without detection: update_miss_with with b(v) = detection_probability(m, c,
// centre(v)) where visible(v) (e.g. not occluded, from a ray cast), else 0. visible is called
// only for voxels with p(v) > 0 and a geometric b(v) > 0 (others do not change the result),
// at most once each, in index order. Returns P and throws as update_miss_with and
// detection_probability.
double update_miss(ProbabilityGrid& g, const DetectorModel& m, const core::SensorConfiguration& c,
                   const std::function<bool(std::size_t)>& visible);

// A detection at position x with likelihood L in [0, 1] (from recognition):
// p'(v) = p(v) (1 - L + L k(v)) / N, k(v) = exp(-|centre(v) - x|^2 / (2 sigma^2)),
// N the sum of the numerators. L = 0 changes nothing but renormalising; L = 1 gives the prior
// times the kernel, normalised. Throws std::invalid_argument (naming what) on a non-finite x,
// L not in [0, 1] (or NaN), sigma not finite > 0, or an inconsistent grid; std::domain_error
// when N is not > 0 (e.g. L = 1 and the kernel underflows to 0 wherever p > 0).
void update_detection(ProbabilityGrid& g, const Eigen::Vector3d& x, double likelihood, double sigma = 0.1);

// A place of high probability (mass_places): the mass of p within a column window around it, at
// the mass's centroid.
struct MassPlace {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double mass = 0;
  // mass over what a window would hold were p spread evenly over the columns holding any (of
  // `holding`, see mass_places): about 1 while the belief is flat (unexplored space), many where a
  // support holds the mass
  double concentration = 0;
};

// The places where the target most probably is, for views aimed at them: per column of the grid
// the mass over height; the column window of most mass (a square of 2 radius a side, in whole
// voxels) is a place, at its mass's centroid; the columns within spacing of it are left out and
// the next is taken, up to k places, each holding at least min_share of the first's mass. The
// most probable first; none on a grid without mass. holding (a grid like g; null: g itself) says
// which columns hold mass for the concentration: p may be a part of another belief's (what a
// camera could see of it), spread over the columns of the whole.
struct PlaceRule {
  std::size_t k = 8;
  double spacing = 1.0;  // metres
  double min_share = 0.02;
};
std::vector<MassPlace> mass_places(const ProbabilityGrid& g, double radius, std::size_t k = PlaceRule{}.k,
                                   double spacing = PlaceRule{}.spacing,
                                   double min_share = PlaceRule{}.min_share,
                                   const ProbabilityGrid* holding = nullptr);

}  // namespace vsearch::probability
