// Internal to vsearch_rating: what Rater::rate's DDA path, its ray templates (ray_template.cpp) and
// the OctoMap baseline share: computeRayKeys' key arithmetic, the rays of a configuration, the
// centre offsets and rho / eta terms (the same floating-point expressions everywhere, so that every
// path's terms are equal exactly), and the scalar DDA.
#pragma once

#include "vsearch/rating/rating.hpp"

#include <octomap/octomap.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vsearch::rating::detail {

constexpr int kKeyCenter = 32768;  // OctoMap's tree_max_val at depth 16: the key of coordinate 0
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxRays = 4096;  // per axis
using Stamp = std::uint16_t;    // Rater::stamp_: (generation << kFlagBits) | flags
constexpr unsigned kPsiBit = 1u;
constexpr unsigned kIminBit = 2u;
constexpr int kFlagBits = 2;
constexpr std::uint32_t kMaxGeneration = (1u << (16 - kFlagBits)) - 1u;  // then the box is cleared
constexpr int kMaxBoxBits = 9;  // 512^3 stamps (256 MiB): rmax / res <= 253

constexpr std::uint8_t kUnknown = static_cast<std::uint8_t>(world::VoxelState::kUnknown);
constexpr std::uint8_t kFree = static_cast<std::uint8_t>(world::VoxelState::kFree);
constexpr std::uint8_t kOccupied = static_cast<std::uint8_t>(world::VoxelState::kOccupied);

// OcTreeBaseImpl::coordToKeyChecked at depth 16.
inline bool to_key(double resolution_factor, float coordinate, int& key) {
  const double f = std::floor(resolution_factor * coordinate);
  if (!(f >= -kKeyCenter && f < kKeyCenter)) return false;
  key = static_cast<int>(f) + kKeyCenter;
  return true;
}

// Offsets from the sensor to voxel centres along one axis, from the key difference dk = k - ko to
// the sensor's key ko: dk res + f, f = keyToCoord(ko) - s (sensor_fraction). A sensor at the centre
// of its voxel column (the visibility map's configuration cells) has f = 0 exactly on x and y, so
// that offsets, distances and rho do not depend on which column: the ray templates' premise.
inline double sensor_fraction(int ko, double resolution, double s) {
  return (static_cast<double>(ko - kKeyCenter) + 0.5) * resolution - s;
}
inline double centre_offset(int dk, double resolution, double fraction) {
  return static_cast<double>(dk) * resolution + fraction;
}

// rho of a voxel at squared distance d2 whose offset from the sensor has dot product `dot` with
// the line of sight: (r0 / d)^2 cos(theta) = r0^2 dot / d^3, clamped to [0, 1].
inline double rho_term(double rho2, double d2, double dot) {
  const double r = (rho2 * dot) / (d2 * std::sqrt(d2));
  const double c = r > 0.0 ? r : 0.0;  // NaN (d = 0): 0
  return c < 1.0 ? c : 1.0;
}

// r0^2 of rho: rho_range, or rmin where it is 0.
inline double rho_square(const RatingParams& p) {
  const double r0 = p.rho_range > 0.0 ? p.rho_range : p.rmin;
  return r0 * r0;
}

// eta of a voxel whose offset from the sensor has squared horizontal length h2 and squared height
// z2: 1 up to elevation_full, 0 from elevation_zero on, linear in the elevation between (as the
// target belief's detection_probability).
struct Elevation {
  bool on = false;
  double full = 0.0, zero = 0.0;
  explicit Elevation(const RatingParams& p)
      : on(p.elevation_full < kPi / 2 - 1e-12), full(p.elevation_full), zero(p.elevation_zero) {}
  double eta(double h2, double z2) const {
    if (!on) return 1.0;
    const double phi = std::atan2(std::sqrt(z2), std::sqrt(h2));
    if (phi >= zero) return 0.0;
    return phi > full ? (zero - phi) / (zero - full) : 1.0;
  }
};

// DP = the sum of its terms t = p rho (eta), each truncated to a multiple of 2^-61 and the
// multiples summed as integers (128 bits). The sum does not depend on the order of the terms, so
// that every path (the DDA's records, the templates' voxels, the baseline's hash sets) gives the
// same double; it is within 2^-61 a term of the exact sum. Terms outside [0, 2) (NaN) count 0
// (valid terms are in [0, 1]). trunc(t 2^61) = trunc(t 2^30) 2^31 + trunc(frac(t 2^30) 2^31)
// exactly (each step is exact in double): the SIMD paths add those two int32 limbs.
struct DpSum {
  unsigned __int128 sum = 0;
  void add(double t) {
    if (t >= 0.0 && t < 2.0) sum += static_cast<std::uint64_t>(static_cast<std::int64_t>(t * 0x1p61));
  }
  void add_limbs(std::int64_t high, std::int64_t low) {  // sums of trunc(t 2^30), of the rest
    sum += (static_cast<unsigned __int128>(static_cast<std::uint64_t>(high)) << 31) +
           static_cast<std::uint64_t>(low);
  }
  double total() const { return static_cast<double>(sum) * 0x1p-61; }
};

// The rays' unit directions in the optical frame, in ray order (j rows down, i across): through
// the image plane z = 1 at u in [-tan(hfov/2), tan(hfov/2)] (x right), v in [-tan(vfov/2),
// tan(vfov/2)] (y down), evenly spaced, both ends included (one ray: the line of sight).
inline std::vector<double> optical_directions(const RatingParams& p) {
  const double tu = std::tan(p.hfov / 2.0), tv = std::tan(p.vfov / 2.0);
  std::vector<double> out;
  out.reserve(3 * static_cast<std::size_t>(p.rays_x) * p.rays_y);
  for (int j = 0; j < p.rays_y; ++j)
    for (int i = 0; i < p.rays_x; ++i) {
      const double u = p.rays_x > 1 ? tu * (2.0 * i / (p.rays_x - 1) - 1.0) : 0.0;
      const double v = p.rays_y > 1 ? tv * (2.0 * j / (p.rays_y - 1) - 1.0) : 0.0;
      const Eigen::Vector3d d = Eigen::Vector3d(u, v, 1.0).normalized();
      out.insert(out.end(), {d.x(), d.y(), d.z()});
    }
  return out;
}

// One rating's camera: the sensor (double, and float as OctoMap gets it), world from optical.
struct Frame {
  Eigen::Vector3d sensor;
  octomap::point3d origin;
  Eigen::Matrix3d rot;
  Eigen::Vector3d los;
  double rmax;

  Frame(const RatingParams& p, const core::SensorConfiguration& c)
      : sensor(c.x, c.y, p.z_head),
        origin(static_cast<float>(c.x), static_cast<float>(c.y), static_cast<float>(p.z_head)),
        rot(core::sensor_pose(c, p.z_head).linear()),
        los(core::line_of_sight(c.pan, c.tilt)),
        rmax(p.rmax) {}

  // The end of the ray of optical direction d: the point at rmax along it.
  octomap::point3d end(const double* d) const {
    const Eigen::Vector3d w = rot * Eigen::Vector3d(d[0], d[1], d[2]);
    const Eigen::Vector3d e = sensor + rmax * w;
    return octomap::point3d(static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z()));
  }
};

// ---------------------------------------------------------------------------------------------
// Pass 1: the DDA. A walk's index is (view index << 32) + stamp box index: one int64 add per step
// moves both (the box index stays in [0, 2^27), so the low half never borrows from the high).

// computeRayKeys' initial state of one ray.
struct RaySetup {
  double t[3], dt[3];
  double len;             // the ray's length (float, as computeRayKeys compares it)
  std::int64_t step[3];   // the walk index's change on a step along each axis
  std::uint32_t box_end;  // the end key's box index
  int n_total;            // |end key - origin key|_1: the only step that can reach the end key
  int sign[3];            // computeRayKeys' step per axis
  float dir[3];           // its unit direction (float)
  bool valid;             // false: the ray yields no key
  enum { kInside, kPartly, kOutside } view;  // its keys' box against the view
};

// A batch's idle lane: it yields no key.
inline RaySetup idle_ray() {
  RaySetup r{};
  r.t[0] = r.t[1] = r.t[2] = 1.0;
  r.dt[0] = r.dt[1] = r.dt[2] = 1.0;
  r.len = -1.0;
  r.valid = false;
  return r;
}

// Where a walk index moves along each axis (view index: high 32 bits, box index: low 32 bits) and
// the view's keys, for setup_ray.
struct WalkLayout {
  std::int64_t vstride[3] = {0, 0, 0};
  std::int64_t bstride[3] = {0, 0, 0};
  std::uint32_t box_origin = 0;
  int vlo[3] = {0, 0, 0}, vhi[3] = {-1, -1, -1};
};

// computeRayKeys' initialisation of the ray from the sensor (key ko, Frame::origin) to `end`, on
// its types. False when the ray yields no key (its end out of the tree, or in the sensor's voxel).
inline bool setup_ray(const Frame& f, const octomap::point3d& end, double res, const int ko[3],
                      const WalkLayout& w, RaySetup& r) {
  const double res_factor = 1.0 / res;  // OctoMap's resolution_factor
  int ke[3];
  if (!to_key(res_factor, end(0), ke[0]) || !to_key(res_factor, end(1), ke[1]) ||
      !to_key(res_factor, end(2), ke[2]))
    return false;
  if (ke[0] == ko[0] && ke[1] == ko[1] && ke[2] == ko[2]) return false;  // same cell: no key
  octomap::point3d direction = end - f.origin;
  const float length = static_cast<float>(direction.norm());
  direction /= length;
  r.len = length;
  r.n_total = 0;
  r.view = RaySetup::kInside;
  std::int64_t box_end = w.box_origin;
  for (int a = 0; a < 3; ++a) {
    int s;
    if (direction(a) > 0.0)
      s = 1;
    else if (direction(a) < 0.0)
      s = -1;
    else
      s = 0;
    if (s != 0) {
      double border = (static_cast<double>(ko[a] - kKeyCenter) + 0.5) * res;  // keyToCoord
      border += static_cast<float>(s * res * 0.5);
      r.t[a] = (border - f.origin(a)) / direction(a) + 0.0;  // + 0.0: no -0.0 (same order)
      r.dt[a] = res / std::fabs(direction(a));
    } else {
      r.t[a] = std::numeric_limits<double>::max();
      r.dt[a] = std::numeric_limits<double>::max();
    }
    r.dir[a] = direction(a);
    r.sign[a] = s;
    r.step[a] =
        s * static_cast<std::int64_t>(static_cast<std::uint64_t>(w.vstride[a]) << 32) + s * w.bstride[a];
    r.n_total += std::abs(ke[a] - ko[a]);
    box_end += (ke[a] - ko[a]) * w.bstride[a];
    // Keys stay between the origin's and the end's, one past at most: in the view?
    const int lo = std::min(ko[a], ke[a]) - 1, hi = std::max(ko[a], ke[a]) + 1;
    if (hi < w.vlo[a] || lo > w.vhi[a])
      r.view = RaySetup::kOutside;
    else if ((lo < w.vlo[a] || hi > w.vhi[a]) && r.view == RaySetup::kInside)
      r.view = RaySetup::kPartly;
  }
  r.box_end = static_cast<std::uint32_t>(box_end);
  r.valid = true;
  return true;
}

// Output of pass 1 for a group of W rays: the walk index of step k of lane l at [k * W + l];
// count[l]: steps k >= 1 with exit distance <= length (computeRayKeys' test).
struct WalkOut {
  std::int64_t* index;
  int count[4];
};

// The keys k >= 0 of a ray with exit distance below x: its crossings of the voxel borders
// before x (step k's exit is crossing k + 1), about sum_a (x - t_a) / dt_a + 1 per axis. Exact
// to within a crossing per axis (t_a is accumulated, not multiplied): callers keep 3 in hand.
inline int keys_before(const RaySetup& r, double x) {
  double n = 0.0;
  for (int a = 0; a < 3; ++a)
    if (x > r.t[a]) n += std::floor((x - r.t[a]) / r.dt[a]) + 1.0;
  return static_cast<int>(std::min(n, 1e6));
}

inline void walk_scalar(const RaySetup& r, std::int64_t start, WalkOut& out, int max_steps) {
  double t0 = r.t[0], t1 = r.t[1], t2 = r.t[2];
  std::int64_t x = start;
  out.index[0] = x;
  int count = 0;
  for (int k = 1; k < max_steps; ++k) {
    if (t0 < t1) {
      if (t0 < t2) {
        t0 += r.dt[0], x += r.step[0];
      } else {
        t2 += r.dt[2], x += r.step[2];
      }
    } else if (t1 < t2) {
      t1 += r.dt[1], x += r.step[1];
    } else {
      t2 += r.dt[2], x += r.step[2];
    }
    out.index[k] = x;
    if (std::min(std::min(t0, t1), t2) > r.len) break;
    ++count;
  }
  out.count[0] = count;
}

// The DDA of a batch of walk_lanes(k) x walk_groups(k) rays with kernel k (rating.cpp): out[g]
// for group g, step j of lane l at out[g].index[j * lanes + l]; rays[i] = an invalid RaySetup with
// len < 0 for an idle lane.
int walk_lanes(RayKernel k);
int walk_groups(RayKernel k);
void walk_batch(RayKernel k, const RaySetup* const* rays, std::int64_t start, WalkOut* out, int max_steps);

}  // namespace vsearch::rating::detail
