// Rating a sensor configuration: the field of view by ray casting on a dense view (Rater) and the
// same with OctoMap's own ray casting on the octree (rate_with_octomap, the baseline).
//
// Both cast the same rays (Frame) and count with the same rules and the same floating-point
// expressions (centre_offset, rho_term, summation in ray order), so that their terms are equal
// exactly: Rater's traversal is OcTreeBaseImpl::computeRayKeys (octomap 1.9, Amanatides & Woo)
// statement for statement, on integer keys, with the dense view's and the stamp box's indices
// carried along.
#include "vsearch/rating/rating.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace vsearch::rating {

namespace {

constexpr int kKeyCenter = 32768;  // OctoMap's tree_max_val at depth 16: the key of coordinate 0
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxRays = 4096;  // per axis
using Stamp = std::uint16_t;            // Rater::stamp_'s type
constexpr unsigned kPsiBit = 1u;        // stamp flags: counted in Psi (DP, Imax) ...
constexpr unsigned kIminBit = 2u;       // ... counted in Imin
constexpr int kFlagBits = 2;            // the rating's generation is stamp >> kFlagBits
constexpr std::uint32_t kMaxGeneration = (1u << (16 - kFlagBits)) - 1u;  // then the box is cleared
constexpr std::size_t kMaxStampCells = std::size_t{1} << 27;  // 512 MiB of stamps

[[noreturn]] void bad(const std::string& what, double got) {
  std::ostringstream s;
  s << "RatingParams: " << what << " (got " << got << ")";
  throw std::invalid_argument(s.str());
}

int rays_for(int given, double fov, double rmax, double resolution) {
  if (given > 0) return given;
  if (!(resolution > 0.0) || !std::isfinite(resolution))
    throw std::invalid_argument("RatingParams: the resolution must be > 0 to derive the ray count (got " +
                                std::to_string(resolution) + ")");
  const double n = std::ceil(2.0 * rmax * std::tan(fov / 2.0) / resolution) + 1.0;
  return static_cast<int>(std::clamp(n, 1.0, static_cast<double>(kMaxRays)));
}

// OcTreeBaseImpl::coordToKeyChecked at depth 16.
bool to_key(double resolution_factor, float coordinate, int& key) {
  const double f = std::floor(resolution_factor * coordinate);
  if (!(f >= -kKeyCenter && f < kKeyCenter)) return false;
  key = static_cast<int>(f) + kKeyCenter;
  return true;
}

// Offset from the sensor to the centre of key k along one axis (keyToCoord(k) - s).
inline double centre_offset(int k, double resolution, double s) {
  return (static_cast<double>(k - kKeyCenter) + 0.5) * resolution - s;
}

// rho of a voxel at squared distance d2 >= rmin2 whose offset from the sensor has dot product
// `dot` with the line of sight: (rmin / d)^2 cos(theta) = rmin^2 dot / d^3, in [0, 1].
inline double rho_term(double rmin2, double d2, double dot) {
  const double r = (rmin2 * dot) / (d2 * std::sqrt(d2));
  return r > 0.0 ? (r < 1.0 ? r : 1.0) : 0.0;  // NaN (d = 0): 0
}

// DP = sum of p rho over Psi's voxels in the order they were counted, in 4 interleaved partial
// sums (the one summation both implementations use, so that their DP is equal exactly).
double dp_sum(double rmin2, const float* p, const double* d2, const double* dot, std::size_t n) {
  double lane[4] = {0.0, 0.0, 0.0, 0.0};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4)
    for (std::size_t k = 0; k < 4; ++k) lane[k] += p[i + k] * rho_term(rmin2, d2[i + k], dot[i + k]);
  for (std::size_t k = 0; i + k < n; ++k) lane[k] += p[i + k] * rho_term(rmin2, d2[i + k], dot[i + k]);
  return (lane[0] + lane[1]) + (lane[2] + lane[3]);
}

// One rating's rays: the camera frame and the ray grid through the image plane z = 1 (optical),
// u in [-tan(hfov/2), tan(hfov/2)] (x right), v in [-tan(vfov/2), tan(vfov/2)] (y down), evenly
// spaced, both ends included (one ray: the line of sight). Ray (i, j) ends at distance rmax.
struct Frame {
  Eigen::Vector3d sensor;
  octomap::point3d origin;  // the sensor in float, as OctoMap gets it
  Eigen::Matrix3d rot;      // world from optical
  Eigen::Vector3d los;
  int nx = 1, ny = 1;
  double tu = 0.0, tv = 0.0, rmax = 0.0;

  Frame(const RatingParams& p, const core::SensorConfiguration& c)
      : sensor(c.x, c.y, p.z_head),
        origin(static_cast<float>(c.x), static_cast<float>(c.y), static_cast<float>(p.z_head)),
        los(core::line_of_sight(c.pan, c.tilt)),
        nx(p.rays_x),
        ny(p.rays_y),
        tu(std::tan(p.hfov / 2.0)),
        tv(std::tan(p.vfov / 2.0)),
        rmax(p.rmax) {
    rot = core::sensor_pose(c, p.z_head).linear();
  }

  octomap::point3d end(int i, int j) const {
    const double u = nx > 1 ? tu * (2.0 * i / (nx - 1) - 1.0) : 0.0;
    const double v = ny > 1 ? tv * (2.0 * j / (ny - 1) - 1.0) : 0.0;
    const Eigen::Vector3d d = rot * Eigen::Vector3d(u, v, 1.0).normalized();
    const Eigen::Vector3d e = sensor + rmax * d;
    return octomap::point3d(static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z()));
  }
};

Terms finish(const RatingParams& p, Terms t) {
  t.ni = t.i_max == 0 ? 0.0
                      : p.alpha_avg * (static_cast<double>(t.i_max) + t.i_min) / (2.0 * t.n) +
                            p.alpha_err * static_cast<double>(t.i_min) / t.i_max;
  return t;
}

RatingParams effective(RatingParams p, double resolution) {
  p.validate();
  p.rays_x = p.rays_across(resolution);
  p.rays_y = p.rays_down(resolution);
  return p;
}

constexpr std::uint8_t kUnknown = static_cast<std::uint8_t>(world::VoxelState::kUnknown);
constexpr std::uint8_t kFree = static_cast<std::uint8_t>(world::VoxelState::kFree);
constexpr std::uint8_t kOccupied = static_cast<std::uint8_t>(world::VoxelState::kOccupied);

}  // namespace

void RatingParams::validate() const {
  if (!std::isfinite(rmin) || rmin < 0.0) bad("rmin must be finite and >= 0", rmin);
  if (!std::isfinite(rmax) || rmax <= rmin) bad("rmax must be finite and > rmin", rmax);
  if (!std::isfinite(hfov) || hfov <= 0.0 || hfov >= kPi) bad("hfov must be in (0, pi) radians", hfov);
  if (!std::isfinite(vfov) || vfov <= 0.0 || vfov >= kPi) bad("vfov must be in (0, pi) radians", vfov);
  if (rays_x < 0 || rays_x > kMaxRays) bad("rays_x must be in [0, 4096] (0: derived)", rays_x);
  if (rays_y < 0 || rays_y > kMaxRays) bad("rays_y must be in [0, 4096] (0: derived)", rays_y);
  if (!std::isfinite(z_head)) bad("z_head must be finite", z_head);
  if (!std::isfinite(alpha_avg)) bad("alpha_avg must be finite", alpha_avg);
  if (!std::isfinite(alpha_err)) bad("alpha_err must be finite", alpha_err);
}

int RatingParams::rays_across(double resolution) const { return rays_for(rays_x, hfov, rmax, resolution); }
int RatingParams::rays_down(double resolution) const { return rays_for(rays_y, vfov, rmax, resolution); }

double rho(const RatingParams& p, double d, double theta) {
  const double f = d > p.rmin ? (p.rmin / d) * (p.rmin / d) : 1.0;
  return std::clamp(f * std::cos(theta), 0.0, 1.0);
}

Rater::Rater(const world::DenseView& view, const std::vector<float>& probability, const RatingParams& params)
    : view_(view), probability_(probability), params_(effective(params, view.resolution())) {
  const std::size_t cells = view.cells().size();
  if (!probability.empty() && probability.size() != cells)
    throw std::invalid_argument("Rater: probability has " + std::to_string(probability.size()) +
                                " values, the view " + std::to_string(cells) + " voxels");
  // Every voxel a ray can count has its centre within rmax of the sensor: a cube of
  // 2 R + 1 voxels around the sensor's voxel holds them all (with a voxel to spare).
  const double r = std::ceil(params_.rmax / view.resolution()) + 2.0;
  const double side = 2.0 * r + 1.0;
  if (side * side * side > static_cast<double>(kMaxStampCells))
    throw std::invalid_argument("Rater: rmax / resolution too large (" + std::to_string(params_.rmax) + " m at " +
                                std::to_string(view.resolution()) + " m)");
  box_radius_ = static_cast<int>(r);
  box_side_ = static_cast<int>(side);
  stamp_.assign(static_cast<std::size_t>(box_side_) * box_side_ * box_side_, Stamp{0});
}

namespace {

// What a rating's rays share (Rater::rate): pointers, tables, counts.
struct Walk {
  Stamp* stamp;
  Stamp gen;                 // generation << kFlagBits
  const std::uint8_t* cells;
  const float* prob;         // null: p = 0
  int dims[3];
  int vbase[3];              // view coordinates of local (0, 0, 0) of the stamp box
  std::ptrdiff_t vstride[3];
  std::ptrdiff_t lstride[3];
  const double* sq[3];       // per axis and local coordinate: the centre's offset squared ...
  const double* dot[3];      // ... and times the line of sight's component
  double rmin2, rmax2;
  std::uint32_t n = 0, i_min = 0, i_max = 0;
  // Psi's voxels in the order they were first counted: p, d^2, offset . line of sight.
  float* rec_p;
  double* rec_d2;
  double* rec_dot;
  std::size_t records = 0;
};

// One ray's DDA state (computeRayKeys' step, t_max, t_delta), in local coordinates of the box.
struct Ray {
  int s[3];
  double t[3], dt[3];
  double len;
  int l[3];
  std::ptrdiff_t li, li_end, vi;
};

// The ray until its first occupied voxel (included): N, Psi, Imax, Imin; then the rest: N only.
// Checked: the ray may leave the view (voxels outside are unknown, p = 0). Everything in locals
// (the stores through the stamp and record pointers would otherwise reload Walk's fields).
template <bool kChecked>
void walk_ray(const Ray& ray, Walk& w) {
  Stamp* __restrict const stamp = w.stamp;
  const std::uint8_t* __restrict const cells = w.cells;
  const float* __restrict const prob = w.prob;
  float* __restrict const rec_p = w.rec_p;
  double* __restrict const rec_d2 = w.rec_d2;
  double* __restrict const rec_dot = w.rec_dot;
  const double* __restrict const sq0 = w.sq[0];
  const double* __restrict const sq1 = w.sq[1];
  const double* __restrict const sq2 = w.sq[2];
  const double* __restrict const dot0 = w.dot[0];
  const double* __restrict const dot1 = w.dot[1];
  const double* __restrict const dot2 = w.dot[2];
  const double rmin2 = w.rmin2, rmax2 = w.rmax2;
  const Stamp gen = w.gen;
  const unsigned n0 = static_cast<unsigned>(w.dims[0]), n1 = static_cast<unsigned>(w.dims[1]),
                 n2 = static_cast<unsigned>(w.dims[2]);
  const int b0 = w.vbase[0], b1 = w.vbase[1], b2 = w.vbase[2];
  // computeRayKeys' state: t_max, t_delta; the key as local coordinates; the indices.
  double t0 = ray.t[0], t1 = ray.t[1], t2 = ray.t[2];
  const double d0 = ray.dt[0], d1 = ray.dt[1], d2s = ray.dt[2];
  const double len = ray.len;
  int l0 = ray.l[0], l1 = ray.l[1], l2 = ray.l[2];
  const int s0 = ray.s[0], s1 = ray.s[1], s2 = ray.s[2];
  const std::ptrdiff_t ls0 = s0 * w.lstride[0], ls1 = s1 * w.lstride[1], ls2 = s2 * w.lstride[2];
  const std::ptrdiff_t vs0 = s0 * w.vstride[0], vs1 = s1 * w.vstride[1], vs2 = s2 * w.vstride[2];
  std::ptrdiff_t li = ray.li, vi = ray.vi;
  const std::ptrdiff_t li_end = ray.li_end;
  // One step of computeRayKeys' incremental phase; false when the ray is done (the end key, or
  // past the ray's length: neither is yielded).
  auto advance = [&]() -> bool {
    if (t0 < t1) {
      if (t0 < t2) {
        l0 += s0, t0 += d0, li += ls0, vi += vs0;
      } else {
        l2 += s2, t2 += d2s, li += ls2, vi += vs2;
      }
    } else if (t1 < t2) {
      l1 += s1, t1 += d1, li += ls1, vi += vs1;
    } else {
      l2 += s2, t2 += d2s, li += ls2, vi += vs2;
    }
    if (li == li_end) return false;
    return !(std::min(std::min(t0, t1), t2) > len);
  };

  std::uint32_t n = 0, i_min = 0, i_max = 0;
  std::size_t rec = w.records;
  bool seen = false;  // a non-free voxel passed
  bool more = true;
  for (;;) {
    const double dd = sq0[l0] + sq1[l1] + sq2[l2];
    const bool in = (dd >= rmin2) & (dd <= rmax2);
    std::uint8_t st;
    float pv;
    if (kChecked) {
      const bool inside = (static_cast<unsigned>(l0 + b0) < n0) & (static_cast<unsigned>(l1 + b1) < n1) &
                          (static_cast<unsigned>(l2 + b2) < n2);
      st = inside ? cells[vi] : kUnknown;
      pv = inside && prob != nullptr ? prob[vi] : 0.0f;
    } else {
      st = cells[vi];
      pv = prob != nullptr ? prob[vi] : 0.0f;
    }
    Stamp s = stamp[li];
    const bool fresh = in & (static_cast<Stamp>(s & ~Stamp{3}) != gen);
    s = fresh ? gen : s;
    n += fresh;
    const bool new_psi = in & !(s & kPsiBit);
    const bool unknown = st == kUnknown;
    i_max += new_psi & unknown;
    rec_p[rec] = pv;
    rec_d2[rec] = dd;
    rec_dot[rec] = dot0[l0] + dot1[l1] + dot2[l2];
    rec += new_psi;
    const bool new_imin = in & unknown & !seen & !(s & kIminBit);
    i_min += new_imin;
    stamp[li] = static_cast<Stamp>(s | (new_psi ? kPsiBit : 0u) | (new_imin ? kIminBit : 0u));
    seen |= st != kFree;
    if (st == kOccupied) {
      more = advance();
      break;
    }
    if (!advance()) {
      more = false;
      break;
    }
  }
  w.records = rec;
  if (more) {
    do {
      const double dd = sq0[l0] + sq1[l1] + sq2[l2];
      const bool in = (dd >= rmin2) & (dd <= rmax2);
      const Stamp s = stamp[li];
      const bool fresh = in & (static_cast<Stamp>(s & ~Stamp{3}) != gen);
      n += fresh;
      stamp[li] = fresh ? gen : s;
    } while (advance());
  }
  w.n += n;
  w.i_min += i_min;
  w.i_max += i_max;
}

}  // namespace

Terms Rater::rate(const core::SensorConfiguration& c) const {
  const RatingParams& p = params_;
  Terms t;
  if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.pan) || !std::isfinite(c.tilt)) return t;
  const Frame f(p, c);
  const double res = view_.resolution();
  const double res_factor = 1.0 / res;  // OctoMap's resolution_factor
  int ko[3];
  for (int a = 0; a < 3; ++a)
    if (!to_key(res_factor, f.origin(a), ko[a])) return t;  // every ray out of the tree

  if (++generation_ > kMaxGeneration) {
    std::fill(stamp_.begin(), stamp_.end(), Stamp{0});
    generation_ = 1;
  }
  const int r_box = box_radius_, side = box_side_;
  Walk w;
  w.stamp = stamp_.data();
  w.gen = static_cast<Stamp>(generation_ << kFlagBits);
  w.cells = view_.cells().data();
  w.prob = probability_.empty() ? nullptr : probability_.data();
  for (int a = 0; a < 3; ++a) {
    w.dims[a] = view_.dims()[a];
    w.vbase[a] = ko[a] - r_box - view_.origin_key()[a];
  }
  w.vstride[0] = 1;
  w.vstride[1] = w.dims[0];
  w.vstride[2] = static_cast<std::ptrdiff_t>(w.dims[0]) * w.dims[1];
  {  // the stamp box's fastest axis: the one closest to the line of sight (most steps)
    int order[3] = {0, 1, 2};
    std::sort(order, order + 3, [&](int a, int b) { return std::abs(f.los[a]) > std::abs(f.los[b]); });
    std::ptrdiff_t st = 1;
    for (int a : order) {
      w.lstride[a] = st;
      st *= side;
    }
  }
  // Per axis: centre_offset of local coordinate l, squared and times the line of sight.
  table_.resize(6 * static_cast<std::size_t>(side));
  const double sensor[3] = {f.sensor.x(), f.sensor.y(), f.sensor.z()};
  for (int a = 0; a < 3; ++a) {
    double* sq = table_.data() + (2 * a) * side;
    double* dt = table_.data() + (2 * a + 1) * side;
    for (int l = 0; l < side; ++l) {
      const double o = centre_offset(ko[a] - r_box + l, res, sensor[a]);
      sq[l] = o * o;
      dt[l] = o * f.los[a];
    }
    w.sq[a] = sq;
    w.dot[a] = dt;
  }
  w.rmin2 = p.rmin * p.rmin;
  w.rmax2 = p.rmax * p.rmax;
  // Psi's records: each ray writes at most its number of voxels (< 3 side) past w.records.
  const std::size_t per_ray = 3 * static_cast<std::size_t>(side) + 3;
  auto reserve = [&](std::size_t need) {
    if (rec_d2_.size() < need) {
      const std::size_t sz = std::max(need, 2 * rec_d2_.size());
      rec_p_.resize(sz);
      rec_d2_.resize(sz);
      rec_dot_.resize(sz);
    }
    w.rec_p = rec_p_.data();
    w.rec_d2 = rec_d2_.data();
    w.rec_dot = rec_dot_.data();
  };
  reserve(per_ray * 64);
  const int vlo[3] = {view_.origin_key()[0], view_.origin_key()[1], view_.origin_key()[2]};

  for (int j = 0; j < f.ny; ++j) {
    for (int i = 0; i < f.nx; ++i) {
      const octomap::point3d end = f.end(i, j);
      int ke[3];
      if (!to_key(res_factor, end(0), ke[0]) || !to_key(res_factor, end(1), ke[1]) ||
          !to_key(res_factor, end(2), ke[2]))
        continue;
      if (ke[0] == ko[0] && ke[1] == ko[1] && ke[2] == ko[2]) continue;  // same cell: no key

      // computeRayKeys' initialisation, on the same types.
      octomap::point3d direction = end - f.origin;
      const float length = static_cast<float>(direction.norm());
      direction /= length;
      Ray r;
      bool checked = false;
      for (int a = 0; a < 3; ++a) {
        if (direction(a) > 0.0)
          r.s[a] = 1;
        else if (direction(a) < 0.0)
          r.s[a] = -1;
        else
          r.s[a] = 0;
        if (r.s[a] != 0) {
          double border = (static_cast<double>(ko[a] - kKeyCenter) + 0.5) * res;  // keyToCoord
          border += static_cast<float>(r.s[a] * res * 0.5);
          r.t[a] = (border - f.origin(a)) / direction(a);
          r.dt[a] = res / std::fabs(direction(a));
        } else {
          r.t[a] = std::numeric_limits<double>::max();
          r.dt[a] = std::numeric_limits<double>::max();
        }
        r.l[a] = r_box;
        // Keys stay between the origin's and the end's, one past at most: inside the view?
        const int lo = std::min(ko[a], ke[a]) - 1, hi = std::max(ko[a], ke[a]) + 1;
        checked = checked || lo < vlo[a] || hi >= vlo[a] + w.dims[a];
      }
      r.len = length;
      r.li = r_box * (w.lstride[0] + w.lstride[1] + w.lstride[2]);
      r.li_end = r.li + (ke[0] - ko[0]) * w.lstride[0] + (ke[1] - ko[1]) * w.lstride[1] +
                 (ke[2] - ko[2]) * w.lstride[2];
      r.vi = (r_box + w.vbase[0]) * w.vstride[0] + (r_box + w.vbase[1]) * w.vstride[1] +
             (r_box + w.vbase[2]) * w.vstride[2];
      reserve(w.records + per_ray);
      if (checked)
        walk_ray<true>(r, w);
      else
        walk_ray<false>(r, w);
    }
  }
  t.n = w.n;
  t.i_min = w.i_min;
  t.i_max = w.i_max;
  t.dp = dp_sum(w.rmin2, rec_p_.data(), rec_d2_.data(), rec_dot_.data(), w.records);
  return finish(p, t);
}

Terms rate_with_octomap(const octomap::OcTree& tree, const world::DenseView& view,
                        const std::vector<float>& probability, const RatingParams& params,
                        const core::SensorConfiguration& c) {
  const RatingParams p = effective(params, view.resolution());
  if (tree.getResolution() != view.resolution())
    throw std::invalid_argument("rate_with_octomap: the tree's resolution " + std::to_string(tree.getResolution()) +
                                " differs from the view's " + std::to_string(view.resolution()));
  if (!probability.empty() && probability.size() != view.cells().size())
    throw std::invalid_argument("rate_with_octomap: probability has " + std::to_string(probability.size()) +
                                " values, the view " + std::to_string(view.cells().size()) + " voxels");
  Terms t;
  if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.pan) || !std::isfinite(c.tilt)) return t;
  const Frame f(p, c);
  const double res = tree.getResolution();
  const double rmin2 = p.rmin * p.rmin, rmax2 = p.rmax * p.rmax;
  const octomap::OcTreeKey okey = view.origin_key();
  using KeySet = std::unordered_set<octomap::OcTreeKey, octomap::OcTreeKey::KeyHash>;
  KeySet in_n, in_psi, in_imin;
  octomap::KeyRay ray;
  std::vector<float> rec_p;  // Psi's voxels in the order they were counted (as Rater's)
  std::vector<double> rec_d2, rec_dot;
  for (int j = 0; j < f.ny; ++j) {
    for (int i = 0; i < f.nx; ++i) {
      if (!tree.computeRayKeys(f.origin, f.end(i, j), ray)) continue;
      bool seen = false;  // a non-free voxel passed
      auto it = ray.begin();
      for (; it != ray.end(); ++it) {  // to the first occupied voxel: N, Psi, Imax, Imin
        const octomap::OcTreeKey& key = *it;
        const double ox = centre_offset(key[0], res, f.sensor.x());
        const double oy = centre_offset(key[1], res, f.sensor.y());
        const double oz = centre_offset(key[2], res, f.sensor.z());
        const double d2 = ox * ox + oy * oy + oz * oz;
        const bool in_range = d2 >= rmin2 && d2 <= rmax2;
        const octomap::OcTreeNode* node = tree.search(key);
        const std::uint8_t st = node == nullptr ? kUnknown : tree.isNodeOccupied(node) ? kOccupied : kFree;
        if (in_range) {
          in_n.insert(key);
          if (in_psi.insert(key).second) {
            t.i_max += st == kUnknown;
            const int vx = key[0] - okey[0], vy = key[1] - okey[1], vz = key[2] - okey[2];
            rec_p.push_back(!probability.empty() && view.inside(vx, vy, vz) ? probability[view.index(vx, vy, vz)]
                                                                            : 0.0f);
            rec_d2.push_back(d2);
            rec_dot.push_back(ox * f.los.x() + oy * f.los.y() + oz * f.los.z());
          }
          if (!seen && st == kUnknown && in_imin.insert(key).second) ++t.i_min;
        }
        seen = seen || st != kFree;
        if (st == kOccupied) {
          ++it;
          break;
        }
      }
      for (; it != ray.end(); ++it) {  // the rest: N only
        const octomap::OcTreeKey& key = *it;
        const double ox = centre_offset(key[0], res, f.sensor.x());
        const double oy = centre_offset(key[1], res, f.sensor.y());
        const double oz = centre_offset(key[2], res, f.sensor.z());
        const double d2 = ox * ox + oy * oy + oz * oz;
        if (d2 >= rmin2 && d2 <= rmax2) in_n.insert(key);
      }
    }
  }
  t.n = static_cast<std::uint32_t>(in_n.size());
  t.dp = dp_sum(rmin2, rec_p.data(), rec_d2.data(), rec_dot.data(), rec_p.size());
  return finish(p, t);
}

}  // namespace vsearch::rating
