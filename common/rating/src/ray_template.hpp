// Internal to vsearch_rating: ray templates. The planner's candidates stand at the centres of voxel
// columns (the visibility map's configuration cells) at the visual plane's height and look along
// the centres of its orientation bins, so that for one orientation every candidate casts the same
// rays from the same point of its voxel: the keys each ray yields, relative to the sensor's key,
// are those of one template, up to the float rounding of the sensor's and the rays' ends'
// coordinates (computeRayKeys takes them in float). A template holds, per orientation:
// - the rays' keys, as indices into the template's voxels (sorted by box index: x fastest), and
//   per ray the earlier ray it shares the longest prefix of keys with (a rating walks only the rest);
// - per voxel what does not depend on the column: whether its centre is in [rmin, rmax] (so N is
//   the template's), rho and eta (f = 0 on x and y: centre offsets are dk res exactly), how many
//   rays cross it;
// - per ray its margin: the smallest gap, over its DDA's decisions (which axis steps, where the
//   walk stops, which key the end is in), scaled so that a rating whose rounding is below it
//   yields the same keys. A rating re-walks the rays whose margin its coordinates' rounding could
//   reach (RayTemplate::ray_by_margin) and counts those whose keys differ from their own keys.
#pragma once

#include "ray_walk.hpp"

#include "vsearch/world_model/dense_view.hpp"

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace vsearch::rating::detail {

struct RayTemplate {
  int radius = 0;  // R: every key within R of the sensor's on each axis (box coordinates 0 .. 2R)
  int bits = 0;    // box index: x + (y << bits) + (z << 2 bits), 2^bits >= 2R + 1
  int ko_ref[3] = {0, 0, 0};
  double fraction_z = 0.0;  // sensor_fraction of the sensor's z (x and y: 0)
  double error_ref = 0.0;   // the reference's own rounding bound (rounding_bound)

  // Voxels, sorted by box index.
  std::vector<std::uint32_t> box;
  std::vector<std::uint8_t> out_of_range;  // 1: its centre is not in [rmin, rmax] (it counts in nothing)
  std::vector<std::uint16_t> crossers;   // rays that cross it
  std::vector<double> rho_in;            // rho in range, 0 out of it
  std::vector<double> eta;               // empty when the elevation factor is off
  std::uint32_t n_in = 0;                // voxels in range: N
  struct Run {                           // voxels u0 .. u0 + len - 1: consecutive along x
    std::uint32_t u0;
    std::uint16_t len;
    std::int16_t bx, by, bz;
  };
  std::vector<Run> runs;

  // Rays, in ray order.
  std::vector<std::uint32_t> seq;  // every ray's keys as voxel indices, ray after ray
  struct Ray {
    std::uint32_t begin;  // into seq
    std::uint32_t len;
    std::int32_t parent;   // -1: none
    std::uint32_t shared;  // keys [0, shared) are the parent's
    double margin;
  };
  std::vector<Ray> rays;
  std::vector<std::uint32_t> ray_by_margin;  // rays, smallest margin first

  std::size_t bytes() const;
};

// The bound on the rounding of a rating's float coordinates (sensor, rays' ends) whose magnitude is
// at most m, in the units of RayTemplate::Ray::margin.
double rounding_bound(double m, double rmax);

// The template for configurations (x, y at a column centre, pan, tilt) with p (effective) at
// resolution res; nullptr where some ray yields no key (then the DDA rates them).
std::shared_ptr<const RayTemplate> build_template(const RatingParams& p, double res, double pan, double tilt);

// Scratch a rating with templates reuses.
struct TemplateScratch {
  std::vector<std::uint8_t> state, psi, imin;
  std::vector<std::int64_t> run_base;
  std::vector<std::int32_t> run_lo, run_hi;
  std::vector<std::uint32_t> f1, f2;
  std::vector<std::uint8_t> rewalked;
  std::vector<std::uint32_t> actual_begin, actual_len, actual;  // re-walked rays' keys (voxel ids)
  std::vector<std::int64_t> walk;
  struct Extra {  // a voxel a re-walked ray crosses that no template ray does
    std::uint32_t box;
    std::uint8_t state, psi, imin;
    bool in;
    float p;
    double rho, eta;
  };
  std::vector<Extra> extras;
  std::vector<std::pair<std::uint32_t, int>> delta;  // (voxel, change of its crossers)
};

struct TemplateCounts {
  std::uint64_t rays_checked = 0;    // rays re-walked because of their margin
  std::uint64_t rays_different = 0;  // of those, rays whose keys differed from the template's
};

// Rates configuration f (its sensor key ko; x and y at a column centre) with template t on view and
// probability. False when the template cannot serve it (keys beyond the tree's range).
// optical: the rays' optical directions (optical_directions(p)).
bool rate_with_template(const RayTemplate& t, const Frame& f, const int ko[3], const RatingParams& p,
                        double res, const std::vector<double>& optical, RayKernel kernel,
                        const world::DenseView& view, const std::vector<float>& probability,
                        TemplateScratch& s, TemplateCounts& counts, Terms& out);

}  // namespace vsearch::rating::detail
