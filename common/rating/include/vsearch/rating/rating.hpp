// Rating a sensor configuration (paper §III-C..E): the field of view Psi by ray casting through a
// dense view of the octree, the detection probability term DP and the new-information term NI
// with its bounds Imin / Imax. Motion cost and the full rating function RF live in
// vsearch/navigation (they need the navigation function) and in the planner.
//
// Definitions (every voxel counted once per rating, whatever number of rays cross it):
// - rays: a grid of rays_x x rays_y rays through the camera's field of view (hfov x vfov around
//   the configuration's line of sight, pinhole: rays through evenly spaced points of the image
//   plane z = 1 of the optical frame, u in [-tan(hfov/2), tan(hfov/2)] and v likewise, both
//   edges included, one ray: the line of sight; rows of v outer, u inner), from the sensor at
//   (x, y, z_head) (core::sensor_pose); each ray is traversed voxel by voxel (the voxels
//   OctoMap's computeRayKeys yields from the sensor to the point at distance rmax) and a voxel
//   counts when the distance from the sensor to its centre is in [rmin, rmax];
// - N: the voxels of the unoccluded field of view (every voxel the rays cross);
// - Imax: the unknown voxels before the first occupied voxel of each ray (unknown transparent);
// - Imin: the unknown voxels that are the first non-free voxel of their ray (unknown occludes:
//   only the surface of unknown space is seen);
// - Psi: the voxels before and including the first occupied voxel of each ray (occlusion by
//   known obstacles), free or unknown ones contributing to DP;
// - DP = sum over Psi of p(v, t) rho(v) eta(v), rho the resolution factor documented at rho(),
//   eta the elevation factor (RatingParams::elevation_full); each term in [0, 2048) (valid ones
//   are in [0, 1]; others count 0) is summed in fixed point, to 2^-82, so that the sum is the same
//   double whatever order a path visits the voxels in;
// - NI = alpha_avg (Imax + Imin) / (2 N) + alpha_err Imin / Imax, and NI = 0 when Imax = 0.
#pragma once

#include "vsearch/core/geometry.hpp"
#include "vsearch/world_model/dense_view.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace vsearch::rating {

struct RatingParams {
  double rmin = 0.5;  // metres (object model, paper §II-B)
  double rmax = 3.0;
  // r0 of rho (metres, finite >= 0; 0: rmin): the distance up to which the image resolves the
  // object fully, the measured detector's (the target belief's DetectorModel::rho_range).
  double rho_range = 0.0;
  // Steep views (the target belief's DetectorModel): with phi the camera's elevation seen from
  // the voxel (|angle| above or below its horizontal), DP's terms are scaled by eta(phi) = 1 up
  // to elevation_full, 0 from elevation_zero on, linear in phi in between, so that DP is the
  // detection the miss update will count. Radians, 0 <= full <= zero <= pi/2; (pi/2, pi/2): off.
  double elevation_full = 3.14159265358979323846 / 2;
  double elevation_zero = 3.14159265358979323846 / 2;
  double hfov = 33.0 * 3.14159265358979323846 / 180.0;  // radians
  double vfov = 33.0 * 3.14159265358979323846 / 180.0;
  // Rays across x down (each <= 4096). 0: enough that neighbouring rays are at most one voxel
  // apart at depth rmax, ceil(2 rmax tan(fov / 2) / resolution) + 1 (37 x 37 for the defaults at
  // 5 cm). The resolution is the view's: Rater (and rate_with_octomap) replace 0 by that count,
  // so Rater::params() holds the effective numbers.
  int rays_x = 0;
  int rays_y = 0;
  double z_head = 1.4;
  double alpha_avg = 1.0;  // NI weights (paper eq. 4)
  double alpha_err = 1.0;
  // Throws std::invalid_argument naming the parameter: 0 <= rmin < rmax (finite), hfov and
  // vfov in (0, pi), rays_x and rays_y in [0, 4096], z_head and the alphas finite.
  void validate() const;
  // Effective rays_x / rays_y for voxels of `resolution` metres (default: MapParams' 5 cm).
  int rays_across(double resolution = 0.05) const;
  int rays_down(double resolution = 0.05) const;
};

struct Terms {
  double dp = 0.0;
  std::uint32_t i_min = 0;
  std::uint32_t i_max = 0;
  std::uint32_t n = 0;
  double ni = 0.0;
};

// NI from the counts (paper eq. 4): alpha_avg (Imax + Imin) / (2 N) + alpha_err Imin / Imax,
// 0 when Imax = 0. Terms::ni is this with the RatingParams' alphas.
double new_information(const Terms& t, double alpha_avg, double alpha_err);

// The resolution factor of a voxel at distance d from the sensor, seen at angle theta off the
// line of sight: rho = (r0 / d)^2 cos(theta), clamped to [0, 1], r0 = rho_range or rmin (image
// resolution on the object falls with the square of the distance, and towards the image's
// edge; up to r0 the detector resolves the object fully). In the rating, d and theta are those
// of the voxel's centre, where the rating computes it as r0^2 (c - s) . los / d^3, clamped (the
// same value up to rounding).
double rho(const RatingParams& p, double d, double theta);

// How Rater::rate walks its rays; every kernel gives the same terms (the tests hold each to the
// baseline). kAuto: AVX2 where the CPU has it, else SSE2 (x86-64), else scalar.
enum class RayKernel { kAuto, kScalar, kSse2, kAvx2 };

namespace detail {
struct TemplateScratch;
}

// Ray templates: the planner's candidates stand at the centres of voxel columns (the visibility
// map's configuration cells, sensor_fraction 0 on x and y) and look along the centres of its
// orientation bins, so that all candidates of one orientation cast the same rays from the same
// point of their voxel. A template (one per pan, tilt and RatingParams) holds the keys every ray
// yields relative to the sensor's, the voxels they cross with what does not depend on the column
// (in [rmin, rmax], rho, eta: N is the template's), and per ray the rounding margin of its DDA's
// decisions: Rater::rate re-walks with the DDA only the rays whose margin the configuration's
// float rounding could reach, and walks those whose keys then differ on their own keys, so that
// every term stays equal to the DDA's and the baseline's. The cache holds them across Raters (the
// rating worker makes one per map version) up to max_bytes (then it is emptied); thread-safe.
// build_on_demand: a rating whose template is missing builds it (about 2 ms); false: that rating
// takes the DDA and its template is wanted, for prepare_wanted to build when there is time once
// a second rating wanted it too (a
// rating worker's first decision then costs the DDA's 0.4 ms a candidate, not 2 ms for each of
// some 240 orientations in every worker).
class RayTemplateCache {
 public:
  explicit RayTemplateCache(std::size_t max_bytes = std::size_t{512} << 20, bool build_on_demand = true);
  ~RayTemplateCache();
  RayTemplateCache(const RayTemplateCache&) = delete;
  RayTemplateCache& operator=(const RayTemplateCache&) = delete;
  struct Stats {
    std::size_t templates = 0;   // held now
    std::size_t bytes = 0;       // held now
    std::uint64_t built = 0;     // ever
    std::uint64_t emptied = 0;   // times the cache reached max_bytes
    double build_seconds = 0.0;  // building them, in all
  };
  Stats stats() const;
  // Builds the template of (params as Rater::params() holds them, the view's resolution, pan,
  // tilt) ahead of its ratings; false when it was there already (or there is none for it).
  bool prepare(const RatingParams& params, double resolution, double pan, double tilt);
  // Builds one template wanted by two ratings or more at the visual plane `plane` (oldest first;
  // those wanted at other planes are forgotten: on an uneven floor a plane seldom comes back);
  // false when none is.
  bool prepare_wanted(double plane);

 private:
  friend class Rater;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// How a Rater rated (Rater::counts).
struct RateCounts {
  std::uint64_t templated = 0;       // configurations rated with a ray template
  std::uint64_t dda = 0;             // with the DDA (not at a column centre, templates off, or none)
  std::uint64_t rays_checked = 0;    // template rays re-walked for their margin
  std::uint64_t rays_different = 0;  // of those, rays whose keys were not the template's
};

// probability: p(v, t) per voxel of view (view.index order), empty = 0 everywhere; voxels
// outside the view have p = 0 and are unknown. The Rater keeps references to view and
// probability (they must outlive it) and a stamp box of 2^(3 b) uint16 around the sensor, 2^b >=
// 2 ceil(rmax / resolution) + 5 (128^3, 4 MiB, for the defaults at 5 cm). The constructor
// validates params and throws std::invalid_argument on them, on a probability of the wrong
// size, on rmax / resolution > 253 or on a view of 2^31 voxels or more.
// Cost (BM_RateCandidate, the lab after a look-around, defaults at 5 cm, 37 x 37 rays, one core):
// with ray templates (the visibility map's candidates) about 0.09 ms a configuration, with the DDA
// (AVX2, configurations anywhere) about 0.4 ms; rate_with_octomap takes 7 ms.
//
// Ray traversal: the keys OcTree::computeRayKeys(origin, end) yields, with origin the sensor and
// end the point at rmax along the ray, both in float as OctoMap takes them: the sensor's voxel
// first, the end key excluded; a ray whose end is outside the octree's range yields nothing.
// Counting (per voxel, each set at most once per rating): a voxel with its centre in
// [rmin, rmax] of the sensor is in N when any ray crosses it; in Psi (DP; Imax if unknown) when
// any ray reaches it before or at its first occupied voxel; in Imin when it is unknown and the
// first non-free voxel of ANY ray, even if another ray passed it after that ray's own first
// unknown voxel. Voxels nearer than rmin count in nothing but still occlude: an occupied one ends
// the ray for Psi / Imax / Imin, an unknown one ends it for Imin (unknown occludes), e.g. an
// unknown sensor voxel gives Imin = 0.
class Rater {
 public:
  // templates: the ray templates to use and keep (nullptr: the Rater's own).
  Rater(const world::DenseView& view, const std::vector<float>& probability, const RatingParams& params,
        std::shared_ptr<RayTemplateCache> templates = nullptr);
  Terms rate(const core::SensorConfiguration& c) const;  // thread-compatible: one Rater per thread
  const RatingParams& params() const { return params_; }
  // Picks the kernel (tests, benchmarks); throws std::invalid_argument when this build or CPU
  // lacks it. kernel(): the one in use (never kAuto).
  void use_kernel(RayKernel k);
  RayKernel kernel() const { return kernel_; }
  // Ray templates for configurations at column centres (default on; off: the DDA for all).
  void use_templates(bool on) { use_templates_ = on; }
  const RateCounts& counts() const { return counts_; }

 private:
  const world::DenseView& view_;
  const std::vector<float>& probability_;
  RatingParams params_;
  RayKernel kernel_ = RayKernel::kScalar;
  int box_radius_ = 0;           // the stamp box: voxels within box_radius_ of the sensor's on each axis,
  int box_bits_ = 0;             // 2^box_bits_ a side
  std::vector<double> optical_;  // the rays' unit directions in the optical frame (x, y, z each)
  // Per voxel of the box: (generation << 2) | flags (1: in Psi, 2: in Imin) of the rating that
  // last counted it (its generation this rating's: in N); 14-bit generations, the box is
  // cleared when they wrap.
  mutable std::vector<std::uint16_t> stamp_;
  mutable std::uint32_t generation_ = 0;
  // Scratch reused by every rating: per axis and box coordinate the squared centre offset and
  // the offset times the line of sight; a batch of rays' voxel indices; Psi's voxels in the view
  // in the order they were counted (walk indices, then box indices and p).
  mutable std::vector<double> table_;
  mutable std::vector<std::int64_t> walk_index_;
  mutable std::vector<std::int64_t> rec_index_;
  mutable std::vector<std::uint32_t> rec_box_;
  mutable std::vector<float> rec_p_;
  std::shared_ptr<RayTemplateCache> templates_;
  bool use_templates_ = true;
  mutable std::shared_ptr<detail::TemplateScratch> template_scratch_;
  mutable RateCounts counts_;
};

// The baseline: the same terms with OctoMap's own ray casting on the octree (computeRayKeys and
// a search() per voxel until the ray's first occupied voxel, hash sets of keys for "once"), as
// OctoMap-based planners do. Same rays, same values, exactly, when view holds every known voxel
// the rays reach (DenseView::of_known): states come from the tree, p from the view (DP: the
// terms of Psi's voxels with p != 0, each split into fixed-point limbs summed as integers, as
// Rater sums them: the same double in any order, within 2^-82 a term of the exact sum).
// Throws std::invalid_argument on bad params, a probability of the wrong size, or a tree whose
// resolution is not the view's.
Terms rate_with_octomap(const octomap::OcTree& tree, const world::DenseView& view,
                        const std::vector<float>& probability, const RatingParams& params,
                        const core::SensorConfiguration& c);

}  // namespace vsearch::rating
