// Ray templates (ray_template.hpp): building one per orientation, and rating a configuration at a
// column centre with it: the voxels' states copied from the view run by run, the rays walked over
// the template's voxel indices from where they part from their parent ray, the rays whose margin
// the configuration's rounding could reach re-walked with the DDA (and, where their keys differ,
// walked on their own keys), N from the template, DP over Psi's voxels in the order counted.
#include "ray_template.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

#if defined(__x86_64__)
#include <immintrin.h>
#define VSEARCH_TEMPLATE_X86 1
#endif

namespace vsearch::rating::detail {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// walk_scalar, and the ray's margin: over its decisions, the gap between the two smallest exit
// distances t_a <= t_b (which axis steps) scaled by (1 + t_a) (1 / |d_a| + 1 / |d_b|), and the gap
// between the exit distance and the length (where the walk stops) by (1 + t) / |d| + 1: a
// perturbation e of the coordinates moves an exit distance t of axis a by at most
// e (1 + t) / |d_a| (rounding_bound), so decisions whose scaled gap exceeds the sum of both
// walks' bounds go the same way (rate_with_template re-walks the rays whose margin is below it).
int walk_with_margin(const RaySetup& r, std::int64_t start, std::int64_t* index, int max_steps,
                     double& margin) {
  double t[3] = {r.t[0], r.t[1], r.t[2]};
  std::int64_t x = start;
  index[0] = x;
  int count = 0;
  double m = std::numeric_limits<double>::infinity();
  double inverse[3];
  for (int a = 0; a < 3; ++a)
    inverse[a] = r.dir[a] != 0.0f ? 1.0 / std::fabs(static_cast<double>(r.dir[a])) : 0.0;
  auto inv = [&](int a) { return inverse[a]; };
  for (int k = 1; k < max_steps; ++k) {
    int a;
    if (t[0] < t[1])
      a = t[0] < t[2] ? 0 : 2;
    else
      a = t[1] < t[2] ? 1 : 2;
    for (int b = 0; b < 3; ++b) {
      if (b == a || r.dir[b] == 0.0f) continue;
      const double gap = std::fabs(t[b] - t[a]);
      m = std::min(m, gap / ((1.0 + std::fabs(t[a])) * (inv(a) + inv(b))));
    }
    t[a] += r.dt[a];
    x += r.step[a];
    index[k] = x;
    const int mi = t[0] <= t[1] ? (t[0] <= t[2] ? 0 : 2) : (t[1] <= t[2] ? 1 : 2);
    const double exit = t[mi];
    if (r.dir[mi] != 0.0f)
      m = std::min(m, std::fabs(exit - r.len) / ((1.0 + std::fabs(exit)) * inv(mi) + 1.0));
    if (std::min(std::min(t[0], t[1]), t[2]) > r.len) break;
    ++count;
  }
  margin = m;
  return count;
}

// The keys a ray yields from walk indices (box part), count from walk_scalar: computeRayKeys' end
// key rule.
int keys_of(const RaySetup& r, const std::int64_t* index, int count) {
  int keys = 1 + count;
  if (r.n_total < keys && static_cast<std::uint32_t>(index[r.n_total]) == r.box_end) keys = r.n_total;
  return keys;
}

#ifdef VSEARCH_TEMPLATE_X86
template <bool kEta>
__attribute__((target("avx2"))) std::size_t dp_runs_avx2(const RayTemplate& t, const float* prob,
                                                         const std::uint8_t* psi, const TemplateScratch& s,
                                                         DpSum& dp) {
  const __m256d zero = _mm256_setzero_pd(), two = _mm256_set1_pd(2.0), s30 = _mm256_set1_pd(0x1p30),
                s31 = _mm256_set1_pd(0x1p31);
  __m256i high = _mm256_setzero_si256(), low = _mm256_setzero_si256();
  const std::size_t nruns = t.runs.size();
  for (std::size_t q = 0; q < nruns; ++q) {
    const std::uint32_t u0 = t.runs[q].u0;
    const float* pr = prob + s.run_base[q];
    const std::uint8_t* ps = psi + u0;
    const double* rho = t.rho_in.data() + u0;
    const double* eta = kEta ? t.eta.data() + u0 : nullptr;
    int off = s.run_lo[q];
    const int end = s.run_hi[q];
    for (; off + 4 <= end; off += 4) {
      std::int32_t b;
      std::memcpy(&b, ps + off, 4);
      const __m256d m = _mm256_cvtepi32_pd(_mm_cvtepu8_epi32(_mm_cvtsi32_si128(b)));
      __m256d v = _mm256_mul_pd(
          _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(pr + off)), _mm256_loadu_pd(rho + off)), m);
      if (kEta) v = _mm256_mul_pd(v, _mm256_loadu_pd(eta + off));
      const __m256d ok = _mm256_and_pd(_mm256_cmp_pd(v, zero, _CMP_GE_OQ), _mm256_cmp_pd(v, two, _CMP_LT_OQ));
      const __m256d qv = _mm256_mul_pd(_mm256_and_pd(v, ok), s30);
      const __m128i h = _mm256_cvttpd_epi32(qv);
      const __m128i l = _mm256_cvttpd_epi32(_mm256_mul_pd(_mm256_sub_pd(qv, _mm256_cvtepi32_pd(h)), s31));
      high = _mm256_add_epi64(high, _mm256_cvtepi32_epi64(h));
      low = _mm256_add_epi64(low, _mm256_cvtepi32_epi64(l));
    }
    for (; off < end; ++off) {
      const double term = pr[off] * rho[off] * static_cast<double>(ps[off]);
      dp.add(kEta ? term * eta[off] : term);
    }
  }
  alignas(32) std::int64_t hv[4], lv[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(hv), high);
  _mm256_store_si256(reinterpret_cast<__m256i*>(lv), low);
  dp.add_limbs((hv[0] + hv[1]) + (hv[2] + hv[3]), (lv[0] + lv[1]) + (lv[2] + lv[3]));
  return nruns;
}
#endif

// DP's terms ((p rho) psi) eta over the runs' voxels in the view (run q: [lo[q], hi[q]) of
// u0 + ..., p from prob + base[q]); kAvx2: four at a time (DpSum's two limbs), the rest one by one.
template <bool kEta>
void dp_runs(const RayTemplate& t, const float* prob, const std::uint8_t* psi, const TemplateScratch& s,
             RayKernel kernel, DpSum& dp) {
  const std::size_t nruns = t.runs.size();
  std::size_t q = 0;
  (void)kernel;
#ifdef VSEARCH_TEMPLATE_X86
  if (kernel == RayKernel::kAvx2) q = dp_runs_avx2<kEta>(t, prob, psi, s, dp);
#endif
  for (; q < nruns; ++q) {
    const std::uint32_t u0 = t.runs[q].u0;
    const float* pr = prob + s.run_base[q];
    const std::uint8_t* ps = psi + u0;
    const double* rho = t.rho_in.data() + u0;
    const double* eta = kEta ? t.eta.data() + u0 : nullptr;
    for (int off = s.run_lo[q]; off < s.run_hi[q]; ++off) {
      const double term = pr[off] * rho[off] * static_cast<double>(ps[off]);
      dp.add(kEta ? term * eta[off] : term);
    }
  }
}

double float_ulp(double m) { return m > 0.0 ? std::ldexp(1.0, std::ilogb(m) - 23) : std::ldexp(1.0, -149); }

}  // namespace

double rounding_bound(double m, double rmax) {
  // The sensor's and the ends' coordinates are rounded to float (half an ulp at m); the direction
  // (end - origin) / |end - origin| in float carries those over rmax plus the subtraction's and
  // the normalisation's rounding; t = (border - origin) / d then moves by at most
  // (e_origin + t e_direction) / |d| <= E (1 + t) / |d|.
  const double u = float_ulp(m);
  return std::max(u, (1.5 * u + float_ulp(rmax)) / rmax + 6.0 * std::ldexp(1.0, -24));
}

std::size_t RayTemplate::bytes() const {
  return box.size() *
             (sizeof(std::uint32_t) + sizeof(std::uint8_t) + sizeof(std::uint16_t) + sizeof(double)) +
         eta.size() * sizeof(double) + runs.size() * sizeof(Run) + seq.size() * sizeof(std::uint32_t) +
         rays.size() * (sizeof(Ray) + sizeof(std::uint32_t)) + sizeof(*this);
}

std::shared_ptr<const RayTemplate> build_template(const RatingParams& p, double res, double pan,
                                                  double tilt) {
  auto t = std::make_shared<RayTemplate>();
  const int radius = static_cast<int>(std::ceil(p.rmax / res) + 2.0);
  int bits = 1;
  while ((1 << bits) < 2 * radius + 1) ++bits;
  if (bits > 9) return nullptr;
  const int side = 1 << bits;
  t->radius = radius;
  t->bits = bits;
  // The reference: the centre of the column of key 32768 (coordinates near 0: little rounding).
  const core::SensorConfiguration ref{0.5 * res, 0.5 * res, pan, tilt};
  const Frame f(p, ref);
  int ko[3];
  for (int a = 0; a < 3; ++a)
    if (!to_key(1.0 / res, f.origin(a), ko[a])) return nullptr;
  if (sensor_fraction(ko[0], res, f.sensor.x()) != 0.0 || sensor_fraction(ko[1], res, f.sensor.y()) != 0.0)
    return nullptr;
  for (int a = 0; a < 3; ++a) t->ko_ref[a] = ko[a];
  t->fraction_z = sensor_fraction(ko[2], res, f.sensor.z());
  t->error_ref =
      rounding_bound(std::max({std::fabs(ref.x), std::fabs(ref.y), std::fabs(p.z_head)}) + p.rmax, p.rmax);

  WalkLayout w;
  w.bstride[0] = 1;
  w.bstride[1] = side;
  w.bstride[2] = static_cast<std::int64_t>(side) * side;
  w.box_origin = static_cast<std::uint32_t>(radius * (w.bstride[0] + w.bstride[1] + w.bstride[2]));
  const std::vector<double> optical = optical_directions(p);
  const std::size_t nrays = optical.size() / 3;
  const int max_steps = 3 * side + 8;
  std::vector<std::int64_t> index(static_cast<std::size_t>(max_steps));
  // Box index -> voxel: the thread's scratch (8 MiB for the defaults), all -1 between builds.
  static thread_local std::vector<std::int32_t> id;
  if (id.size() < (std::size_t{1} << (3 * bits))) id.assign(std::size_t{1} << (3 * bits), -1);
  std::vector<std::uint32_t> boxes, seq;
  t->rays.resize(nrays);
  for (std::size_t i = 0; i < nrays; ++i) {
    RaySetup r;
    if (!setup_ray(f, f.end(&optical[3 * i]), res, ko, w, r)) {
      for (const std::uint32_t b : boxes) id[b] = -1;
      return nullptr;
    }
    double margin = 0.0;
    const int count = walk_with_margin(r, w.box_origin, index.data(), max_steps, margin);
    const int keys = keys_of(r, index.data(), count);
    // The end key's coordinates: how far from a voxel border (in metres).
    const octomap::point3d end = f.end(&optical[3 * i]);
    for (int a = 0; a < 3; ++a) {
      const double e = static_cast<double>(end(a)) / res;
      margin = std::min(margin, std::fabs(e - std::round(e)) * res);
    }
    t->rays[i] = {static_cast<std::uint32_t>(seq.size()), static_cast<std::uint32_t>(keys), -1, 0, margin};
    for (int k = 0; k < keys; ++k) {
      const auto b = static_cast<std::uint32_t>(index[static_cast<std::size_t>(k)]);
      if (id[b] < 0) {
        id[b] = static_cast<std::int32_t>(boxes.size());
        boxes.push_back(b);
      }
      seq.push_back(static_cast<std::uint32_t>(id[b]));
    }
  }
  for (const std::uint32_t b : boxes) id[b] = -1;
  // Voxels sorted by box index.
  const std::size_t n = boxes.size();
  std::vector<std::uint64_t> order(n);  // (box index, first-visit index), sorted
  for (std::size_t i = 0; i < n; ++i) order[i] = (static_cast<std::uint64_t>(boxes[i]) << 32) | i;
  {  // LSD radix sort on the box index (3 bits x 9 at most: two passes of 14 bits)
    std::vector<std::uint64_t> tmp(n);
    for (int shift = 32; shift < 32 + 3 * bits; shift += 14) {
      std::vector<std::uint32_t> count((1u << 14) + 1, 0);
      for (const std::uint64_t v : order) ++count[((v >> shift) & 0x3fff) + 1];
      for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
      for (const std::uint64_t v : order) tmp[count[(v >> shift) & 0x3fff]++] = v;
      order.swap(tmp);
    }
  }
  std::vector<std::uint32_t> rank(n);
  t->box.resize(n);
  for (std::size_t u = 0; u < n; ++u) {
    rank[order[u] & 0xffffffffu] = static_cast<std::uint32_t>(u);
    t->box[u] = static_cast<std::uint32_t>(order[u] >> 32);
  }
  t->seq.resize(seq.size());
  for (std::size_t k = 0; k < seq.size(); ++k) t->seq[k] = rank[seq[k]];

  const std::uint32_t mask = static_cast<std::uint32_t>(side - 1);
  const double rmin2 = p.rmin * p.rmin, rmax2 = p.rmax * p.rmax, rho2 = rho_square(p);
  const Elevation el(p);
  t->out_of_range.resize(n);
  t->rho_in.resize(n);
  if (el.on) t->eta.resize(n);
  t->crossers.assign(n, 0);
  for (std::size_t u = 0; u < n; ++u) {
    const std::uint32_t b = t->box[u];
    const int bx = static_cast<int>(b & mask), by = static_cast<int>((b >> bits) & mask),
              bz = static_cast<int>(b >> (2 * bits));
    // As the DDA path and the baseline compute them (f = 0 on x and y).
    const double ox = centre_offset(bx - radius, res, 0.0), oy = centre_offset(by - radius, res, 0.0),
                 oz = centre_offset(bz - radius, res, t->fraction_z);
    const double d2 = ox * ox + oy * oy + oz * oz;
    const bool in = d2 >= rmin2 && d2 <= rmax2;
    t->out_of_range[u] = in ? 0 : 1;
    t->n_in += in;
    t->rho_in[u] = in ? rho_term(rho2, d2, ox * f.los.x() + oy * f.los.y() + oz * f.los.z()) : 0.0;
    if (el.on) t->eta[u] = el.eta(ox * ox + oy * oy, oz * oz);
    if (u > 0 && b == t->box[u - 1] + 1 && (b & mask) != 0 && t->runs.back().len < 0xffff) {
      ++t->runs.back().len;
    } else {
      t->runs.push_back({static_cast<std::uint32_t>(u), 1, static_cast<std::int16_t>(bx),
                         static_cast<std::int16_t>(by), static_cast<std::int16_t>(bz)});
    }
  }
  for (std::uint32_t v : t->seq)
    if (t->crossers[v] < 0xffff) ++t->crossers[v];
  // Parents: the ray before in its row or the one above, whichever shares more keys.
  const int rx = p.rays_x;
  for (std::size_t i = 0; i < nrays; ++i) {
    auto& r = t->rays[i];
    auto shared = [&](std::size_t j) {
      const auto& q = t->rays[j];
      std::uint32_t k = 0;
      const std::uint32_t m = std::min(r.len, q.len);
      while (k < m && t->seq[r.begin + k] == t->seq[q.begin + k]) ++k;
      return k;
    };
    for (const long j : {static_cast<long>(i) - 1, static_cast<long>(i) - rx}) {
      if (j < 0 || (j == static_cast<long>(i) - 1 && i % static_cast<std::size_t>(rx) == 0)) continue;
      const std::uint32_t s = shared(static_cast<std::size_t>(j));
      if (s > r.shared) {
        r.shared = s;
        r.parent = static_cast<std::int32_t>(j);
      }
    }
  }
  t->ray_by_margin.resize(nrays);
  std::iota(t->ray_by_margin.begin(), t->ray_by_margin.end(), 0u);
  std::stable_sort(t->ray_by_margin.begin(), t->ray_by_margin.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return t->rays[a].margin < t->rays[b].margin; });
  return t;
}

bool rate_with_template(const RayTemplate& t, const Frame& f, const int ko[3], const RatingParams& p,
                        double res, const std::vector<double>& optical, RayKernel kernel,
                        const world::DenseView& view, const std::vector<float>& probability,
                        TemplateScratch& s, TemplateCounts& counts, Terms& out) {
  const int radius = t.radius, bits = t.bits, side = 1 << bits;
  for (int a = 0; a < 3; ++a)
    if (ko[a] - radius - 1 < 0 || ko[a] + radius + 1 > 2 * kKeyCenter - 1) return false;
  if (ko[2] != t.ko_ref[2]) return false;
  const std::uint32_t n = static_cast<std::uint32_t>(t.box.size());
  const std::size_t nrays = t.rays.size();
  const std::uint32_t mask = static_cast<std::uint32_t>(side - 1);
  const octomap::OcTreeKey& okey = view.origin_key();
  const Eigen::Vector3i& dims = view.dims();
  // View coordinates of box coordinate 0.
  const int vb[3] = {ko[0] - radius - okey[0], ko[1] - radius - okey[1], ko[2] - radius - okey[2]};
  const std::uint8_t* cells = view.cells().data();
  const Elevation el(p);
  const double rmin2 = p.rmin * p.rmin, rmax2 = p.rmax * p.rmax, rho2 = rho_square(p);

  // 1. The rays whose margin this configuration's rounding could reach: the DDA's own keys.
  // E of this configuration's coordinates and of the reference's (rounding_bound: full ulps where
  // rounding is to the nearest, half an ulp; over 25,011 rays whose keys were not the template's,
  // 0 to 1,550 m from the origin, the largest margin was 0.34 of this bound).
  const double bound =
      rounding_bound(
          std::max({std::fabs(f.sensor.x()), std::fabs(f.sensor.y()), std::fabs(f.sensor.z())}) + p.rmax,
          p.rmax) +
      t.error_ref + 1e-12;
  s.rewalked.assign(nrays, 0);
  s.actual.clear();
  s.actual_begin.resize(nrays);
  s.actual_len.resize(nrays);
  s.extras.clear();
  s.delta.clear();
  WalkLayout w;
  w.bstride[0] = 1;
  w.bstride[1] = side;
  w.bstride[2] = static_cast<std::int64_t>(side) * side;
  w.box_origin = static_cast<std::uint32_t>(radius * (w.bstride[0] + w.bstride[1] + w.bstride[2]));
  const int max_steps = 3 * side + 8;
  // A voxel id of box index b: the template's, else an extra one (its state, p, rho, eta here).
  auto id_of = [&](std::uint32_t b) -> std::uint32_t {
    const auto it = std::lower_bound(t.box.begin(), t.box.end(), b);
    if (it != t.box.end() && *it == b) return static_cast<std::uint32_t>(it - t.box.begin());
    for (std::size_t e = 0; e < s.extras.size(); ++e)
      if (s.extras[e].box == b) return n + static_cast<std::uint32_t>(e);
    const int bx = static_cast<int>(b & mask), by = static_cast<int>((b >> bits) & mask),
              bz = static_cast<int>(b >> (2 * bits));
    TemplateScratch::Extra x;
    x.box = b;
    x.p = 0.0f;
    x.state = kUnknown;
    if (view.inside(vb[0] + bx, vb[1] + by, vb[2] + bz)) {
      const std::size_t i = view.index(vb[0] + bx, vb[1] + by, vb[2] + bz);
      x.state = cells[i];
      if (!probability.empty()) x.p = probability[i];
    }
    const double ox = centre_offset(bx - radius, res, 0.0), oy = centre_offset(by - radius, res, 0.0),
                 oz = centre_offset(bz - radius, res, t.fraction_z);
    const double d2 = ox * ox + oy * oy + oz * oz;
    x.in = d2 >= rmin2 && d2 <= rmax2;
    x.psi = x.imin = 0;
    x.rho = rho_term(rho2, d2, ox * f.los.x() + oy * f.los.y() + oz * f.los.z());
    x.eta = el.on ? el.eta(ox * ox + oy * oy, oz * oz) : 1.0;
    s.extras.push_back(x);
    return n + static_cast<std::uint32_t>(s.extras.size() - 1);
  };
  std::size_t checked = 0;
  while (checked < nrays && t.rays[t.ray_by_margin[checked]].margin <= bound) ++checked;
  counts.rays_checked += checked;
  const int lanes = walk_lanes(kernel), groups = walk_groups(kernel), batch = lanes * groups;
  const std::size_t group_size = static_cast<std::size_t>(max_steps) * static_cast<std::size_t>(lanes);
  s.walk.resize(group_size * static_cast<std::size_t>(groups));
  RaySetup setups[16];
  const RaySetup* batch_rays[16];
  const RaySetup idle = idle_ray();
  for (std::size_t c0 = 0; c0 < checked; c0 += static_cast<std::size_t>(batch)) {
    for (int b = 0; b < batch; ++b) {
      batch_rays[b] = &idle;
      if (c0 + static_cast<std::size_t>(b) >= checked) continue;
      const std::uint32_t r = t.ray_by_margin[c0 + static_cast<std::size_t>(b)];
      if (setup_ray(f, f.end(&optical[3 * r]), res, ko, w, setups[b])) batch_rays[b] = &setups[b];
    }
    WalkOut wo[4];
    for (int g = 0; g < groups; ++g) wo[g].index = s.walk.data() + static_cast<std::size_t>(g) * group_size;
    walk_batch(kernel, batch_rays, w.box_origin, wo, max_steps);
    for (int b = 0; b < batch && c0 + static_cast<std::size_t>(b) < checked; ++b) {
      const std::uint32_t r = t.ray_by_margin[c0 + static_cast<std::size_t>(b)];
      const auto& tr = t.rays[r];
      const RaySetup& rs = *batch_rays[b];
      const int g = b / lanes, l = b % lanes;
      const std::int64_t* index = wo[g].index + l;
      auto key = [&](int k) {
        return static_cast<std::uint32_t>(index[static_cast<std::ptrdiff_t>(k) * lanes]);
      };
      int keys = 0;
      if (rs.valid) {  // computeRayKeys' end key rule
        keys = 1 + wo[g].count[l];
        if (rs.n_total < keys && key(rs.n_total) == rs.box_end) keys = rs.n_total;
      }
      const std::uint32_t* ts = t.seq.data() + tr.begin;
      bool same = static_cast<std::uint32_t>(keys) == tr.len;
      for (int k = 0; same && k < keys; ++k) same = key(k) == t.box[ts[k]];
      if (same) continue;
      ++counts.rays_different;
      s.rewalked[r] = 1;
      const std::size_t begin = s.actual.size();
      s.actual_begin[r] = static_cast<std::uint32_t>(begin);
      s.actual_len[r] = static_cast<std::uint32_t>(keys);
      for (int k = 0; k < keys; ++k) s.actual.push_back(id_of(key(k)));
      // Who crosses the template's voxels now: this ray no longer crosses some, and crosses others.
      const std::uint32_t* as = s.actual.data() + begin;
      for (std::uint32_t k = 0; k < tr.len; ++k)
        if (std::find(as, as + keys, ts[k]) == as + keys) s.delta.emplace_back(ts[k], -1);
      for (int k = 0; k < keys; ++k)
        if (as[k] < n && std::find(ts, ts + tr.len, as[k]) == ts + tr.len) s.delta.emplace_back(as[k], +1);
    }
  }

  // 2. The voxels' states, run by run (outside the view: unknown).
  s.state.resize(n);
  const std::size_t nruns = t.runs.size();
  s.run_base.resize(nruns);
  s.run_lo.resize(nruns);
  s.run_hi.resize(nruns);
  std::uint8_t* state = s.state.data();
  for (std::size_t q = 0; q < nruns; ++q) {
    const auto& run = t.runs[q];
    const int vy = vb[1] + run.by, vz = vb[2] + run.bz, vx0 = vb[0] + run.bx, len = run.len;
    int lo = 0, hi = 0;
    if (vy >= 0 && vy < dims.y() && vz >= 0 && vz < dims.z()) {
      lo = std::min(len, std::max(0, -vx0));  // [lo, hi): the run's voxels inside the view
      hi = std::max(lo, std::min(len, dims.x() - vx0));
    }
    const std::int64_t base =
        (static_cast<std::int64_t>(vz) * dims.y() + vy) * static_cast<std::int64_t>(dims.x()) + vx0;
    std::uint8_t* st = state + run.u0;
    if (lo > 0) std::memset(st, kUnknown, static_cast<std::size_t>(lo));
    if (hi > lo) std::memcpy(st + lo, cells + base + lo, static_cast<std::size_t>(hi - lo));
    if (len > hi) std::memset(st + hi, kUnknown, static_cast<std::size_t>(len - hi));
    s.run_base[q] = base;
    s.run_lo[q] = lo;
    s.run_hi[q] = hi;
  }

  // 3. The walk, ray after ray: which voxels are in Psi, which are some ray's first non-free one.
  s.psi.assign(n, 0);
  s.imin.assign(n, 0);
  std::uint8_t* psi = s.psi.data();
  std::uint8_t* imin = s.imin.data();
  s.f1.resize(nrays);
  s.f2.resize(nrays);
  std::uint32_t* f1 = s.f1.data();
  std::uint32_t* f2 = s.f2.data();
  for (std::size_t r = 0; r < nrays; ++r) {
    if (s.rewalked[r]) {  // on its own keys
      const std::uint32_t* as = s.actual.data() + s.actual_begin[r];
      bool passed_free = true;
      for (std::uint32_t k = 0; k < s.actual_len[r]; ++k) {
        const std::uint32_t v = as[k];
        TemplateScratch::Extra* x = v < n ? nullptr : &s.extras[v - n];
        const std::uint8_t st = x ? x->state : state[v];
        (x ? x->psi : psi[v]) = 1;
        if (st == kFree && passed_free) continue;
        if (passed_free && st == kUnknown) (x ? x->imin : imin[v]) = 1;
        passed_free = false;
        if (st == kOccupied) break;
      }
      f1[r] = f2[r] = kNone;  // its children walk from their first key
      continue;
    }
    const auto& tr = t.rays[r];
    const std::uint32_t* seq = t.seq.data() + tr.begin;
    const std::uint32_t len = tr.len;
    std::uint32_t k = 0, f1r = kNone, f2r = kNone;
    if (tr.parent >= 0 && !s.rewalked[static_cast<std::size_t>(tr.parent)]) {
      const std::uint32_t f1p = f1[tr.parent], f2p = f2[tr.parent];
      if (f2p < tr.shared) {  // occluded where it still is its parent
        f1[r] = f1p;
        f2[r] = f2p;
        continue;
      }
      k = tr.shared;  // the parent marked [0, shared)
      if (f1p < tr.shared) f1r = f1p;
    }
    if (f1r == kNone) {  // free voxels only so far
      for (; k < len; ++k) {
        const std::uint32_t v = seq[k];
        if (state[v] != kFree) break;
        psi[v] = 1;
      }
      if (k < len) {  // the first non-free voxel
        const std::uint32_t v = seq[k];
        const std::uint8_t st = state[v];
        psi[v] = 1;
        if (st == kUnknown) imin[v] = 1;
        f1r = k;
        if (st == kOccupied) f2r = k;
        ++k;
      }
    }
    if (f1r != kNone && f2r == kNone) {  // to the first occupied voxel
      for (; k < len; ++k) {
        const std::uint32_t v = seq[k];
        psi[v] = 1;
        if (state[v] == kOccupied) {
          f2r = k;
          break;
        }
      }
    }
    f1[r] = f1r;
    f2[r] = f2r;
  }

  // 4. N: the template's, less the voxels no ray crosses any more, plus the extra ones.
  std::uint32_t nn = t.n_in;
  if (!s.delta.empty()) {
    std::sort(s.delta.begin(), s.delta.end());
    for (std::size_t i = 0; i < s.delta.size();) {
      const std::uint32_t v = s.delta[i].first;
      int sum = 0;
      for (; i < s.delta.size() && s.delta[i].first == v; ++i) sum += s.delta[i].second;
      if (static_cast<int>(t.crossers[v]) + sum <= 0 && !t.out_of_range[v]) --nn;
    }
  }

  // 5. Imax and Imin over the voxels in range; DP over those in the view, run by run (p from the
  // view's rows).
  std::uint32_t i_min = 0, i_max = 0;
  const std::uint8_t* out_of_range = t.out_of_range.data();
  for (std::uint32_t v = 0; v < n; ++v) {
    const unsigned in = out_of_range[v] == 0;
    i_min += in & imin[v];
    i_max += in & psi[v] & static_cast<unsigned>(state[v] == kUnknown);
  }
  // DP without branches: a voxel out of Psi or out of range adds a term 0 (rho_in: 0 out of
  // range), which changes no limb.
  DpSum dp;
  if (!probability.empty()) {
    if (el.on)
      dp_runs<true>(t, probability.data(), psi, s, kernel, dp);
    else
      dp_runs<false>(t, probability.data(), psi, s, kernel, dp);
  }
  for (const auto& x : s.extras) {
    if (!x.in) continue;
    ++nn;
    i_min += x.imin;
    if (!x.psi) continue;
    i_max += x.state == kUnknown;
    if (x.p != 0.0f) {
      const double term = x.p * x.rho;
      dp.add(el.on ? term * x.eta : term);
    }
  }
  out.n = nn;
  out.i_min = i_min;
  out.i_max = i_max;
  out.dp = dp.total();
  return true;
}

}  // namespace vsearch::rating::detail
