// Rating a sensor configuration: the field of view by ray casting on a dense view (Rater) and the
// same with OctoMap's own ray casting on the octree (rate_with_octomap, the baseline).
//
// Both cast the same rays (Frame, optical_directions) and count with the same rules and the same
// floating-point expressions (centre_offset, rho_term, DpSum: ray_walk.hpp), so that their terms are
// equal exactly (no fused multiply-adds: CMakeLists.txt). Rater::rate walks the DDA of
// OcTreeBaseImpl::computeRayKeys (octomap 1.9, Amanatides & Woo) in two passes per batch of rays:
//   1. the DDA itself, with computeRayKeys' arithmetic on its types (float origin, end, direction
//      and length; double t_max, t_delta): several rays at once in SIMD lanes (kernels AVX2: 3 x 4
//      rays, SSE2: 3 x 2; scalar: one) without branches: each step goes along computeRayKeys'
//      axis (the smallest t_max, ties to the higher axis, t_a += dt_a where the mask is set, + 0.0
//      elsewhere) and writes the voxel's walk index, (view index << 32) + stamp box index; a lane
//      counts its steps until the exit distance passes the length; the end key, which only step
//      |end - origin|_1 can reach, is checked afterwards;
//   2. per ray, in ray order, the counting (voxel states, stamps, Psi's records), by segments of
//      keys counted alike. Whether a voxel's centre is in [rmin, rmax] is decided exactly (d^2
//      against rmin^2 and rmax^2, the baseline's expression) only where it can go either way: a
//      voxel the ray enters at t_in and leaves at t_out has its centre within sqrt(3)/2 voxel of
//      the ray's points in between, so voxels with t_out < rmin - 0.9 res are out, those with
//      t_in > rmin + 0.9 res and t_out < rmax - 0.9 res in (the key counts that bound these come
//      from t_max / t_delta, 3 keys kept in hand). A ray's keys in the view are an interval (each
//      box coordinate is monotone along the ray).
// DP is summed afterwards over Psi's voxels with p != 0 (DpSum: limbs summed as integers, so in
// any order the same; AVX2: four terms at a time).
// Configurations at a column centre are rated with ray templates instead (ray_template.hpp).
// The stamp box: voxels within R = ceil(rmax / res) + 2 of the sensor's voxel on each axis
// (every voxel a ray yields), 2^b a side, its fastest axis the one closest to the line of sight.
#include "vsearch/rating/rating.hpp"

#include "ray_template.hpp"
#include "ray_walk.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_set>

#if defined(__x86_64__)
#include <immintrin.h>
#define VSEARCH_RATING_X86 1
#endif

namespace vsearch::rating {

using namespace detail;

namespace {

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

RatingParams effective(RatingParams p, double resolution) {
  p.validate();
  p.rays_x = p.rays_across(resolution);
  p.rays_y = p.rays_down(resolution);
  return p;
}

Terms finish(const RatingParams& p, Terms t) {
  t.ni = new_information(t, p.alpha_avg, p.alpha_err);
  return t;
}

#ifdef VSEARCH_RATING_X86
constexpr int kGroups = 4;  // independent groups in flight (the DDA's dependency chain)

// W = 2 (SSE2), kGroups x 2 rays. The step: masks m0, m1, m2 of the axis each lane steps along,
// t_a += m_a & dt_a (adding +0.0 leaves t_a as it is), index += the chosen step.
void walk_sse2(const RaySetup* const* rays, std::int64_t start, WalkOut* out, int max_steps) {
  __m128d t0[kGroups], t1[kGroups], t2[kGroups], d0[kGroups], d1[kGroups], d2[kGroups], len[kGroups];
  __m128i x[kGroups], s0[kGroups], s1[kGroups], s2[kGroups], cnt[kGroups];
  for (int g = 0; g < kGroups; ++g) {
    const RaySetup& a = *rays[2 * g];
    const RaySetup& b = *rays[2 * g + 1];
    t0[g] = _mm_set_pd(b.t[0], a.t[0]);
    t1[g] = _mm_set_pd(b.t[1], a.t[1]);
    t2[g] = _mm_set_pd(b.t[2], a.t[2]);
    d0[g] = _mm_set_pd(b.dt[0], a.dt[0]);
    d1[g] = _mm_set_pd(b.dt[1], a.dt[1]);
    d2[g] = _mm_set_pd(b.dt[2], a.dt[2]);
    len[g] = _mm_set_pd(b.len, a.len);
    s0[g] = _mm_set_epi64x(b.step[0], a.step[0]);
    s1[g] = _mm_set_epi64x(b.step[1], a.step[1]);
    s2[g] = _mm_set_epi64x(b.step[2], a.step[2]);
    x[g] = _mm_set1_epi64x(start);
    cnt[g] = _mm_setzero_si128();
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out[g].index), x[g]);
  }
  const __m128d ones = _mm_castsi128_pd(_mm_set1_epi32(-1));
  for (int k = 1; k < max_steps; ++k) {
    int alive = 0;
    for (int g = 0; g < kGroups; ++g) {
      const __m128d c01 = _mm_cmplt_pd(t0[g], t1[g]), c02 = _mm_cmplt_pd(t0[g], t2[g]),
                    c12 = _mm_cmplt_pd(t1[g], t2[g]);
      const __m128d m0 = _mm_and_pd(c01, c02), m1 = _mm_andnot_pd(c01, c12);
      const __m128d m2 = _mm_andnot_pd(_mm_or_pd(m0, m1), ones);
      t0[g] = _mm_add_pd(t0[g], _mm_and_pd(m0, d0[g]));
      t1[g] = _mm_add_pd(t1[g], _mm_and_pd(m1, d1[g]));
      t2[g] = _mm_add_pd(t2[g], _mm_and_pd(m2, d2[g]));
      const __m128i st = _mm_or_si128(_mm_or_si128(_mm_and_si128(_mm_castpd_si128(m0), s0[g]),
                                                   _mm_and_si128(_mm_castpd_si128(m1), s1[g])),
                                      _mm_and_si128(_mm_castpd_si128(m2), s2[g]));
      x[g] = _mm_add_epi64(x[g], st);
      const __m128d dist = _mm_min_pd(_mm_min_pd(t0[g], t1[g]), t2[g]);
      const __m128d le = _mm_cmple_pd(dist, len[g]);
      cnt[g] = _mm_sub_epi64(cnt[g], _mm_castpd_si128(le));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out[g].index + 2 * k), x[g]);
      alive |= _mm_movemask_pd(le);
    }
    if (alive == 0) break;
  }
  for (int g = 0; g < kGroups; ++g) {
    alignas(16) std::int64_t c[2];
    _mm_store_si128(reinterpret_cast<__m128i*>(c), cnt[g]);
    for (int l = 0; l < 2; ++l) out[g].count[l] = static_cast<int>(c[l]);
  }
}

// W = 4 (AVX2), kGroups x 4 rays: the same step.
__attribute__((target("avx2"))) void walk_avx2(const RaySetup* const* rays, std::int64_t start, WalkOut* out,
                                               int max_steps) {
  __m256d t0[kGroups], t1[kGroups], t2[kGroups], d0[kGroups], d1[kGroups], d2[kGroups], len[kGroups];
  __m256i x[kGroups], s0[kGroups], s1[kGroups], s2[kGroups], cnt[kGroups];
  for (int g = 0; g < kGroups; ++g) {
    const RaySetup* const* r = rays + 4 * g;
    t0[g] = _mm256_set_pd(r[3]->t[0], r[2]->t[0], r[1]->t[0], r[0]->t[0]);
    t1[g] = _mm256_set_pd(r[3]->t[1], r[2]->t[1], r[1]->t[1], r[0]->t[1]);
    t2[g] = _mm256_set_pd(r[3]->t[2], r[2]->t[2], r[1]->t[2], r[0]->t[2]);
    d0[g] = _mm256_set_pd(r[3]->dt[0], r[2]->dt[0], r[1]->dt[0], r[0]->dt[0]);
    d1[g] = _mm256_set_pd(r[3]->dt[1], r[2]->dt[1], r[1]->dt[1], r[0]->dt[1]);
    d2[g] = _mm256_set_pd(r[3]->dt[2], r[2]->dt[2], r[1]->dt[2], r[0]->dt[2]);
    len[g] = _mm256_set_pd(r[3]->len, r[2]->len, r[1]->len, r[0]->len);
    s0[g] = _mm256_set_epi64x(r[3]->step[0], r[2]->step[0], r[1]->step[0], r[0]->step[0]);
    s1[g] = _mm256_set_epi64x(r[3]->step[1], r[2]->step[1], r[1]->step[1], r[0]->step[1]);
    s2[g] = _mm256_set_epi64x(r[3]->step[2], r[2]->step[2], r[1]->step[2], r[0]->step[2]);
    x[g] = _mm256_set1_epi64x(start);
    cnt[g] = _mm256_setzero_si256();
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out[g].index), x[g]);
  }
  const __m256d ones = _mm256_castsi256_pd(_mm256_set1_epi32(-1));
  for (int k = 1; k < max_steps; ++k) {
    int alive = 0;
    for (int g = 0; g < kGroups; ++g) {
      const __m256d c01 = _mm256_cmp_pd(t0[g], t1[g], _CMP_LT_OQ),
                    c02 = _mm256_cmp_pd(t0[g], t2[g], _CMP_LT_OQ),
                    c12 = _mm256_cmp_pd(t1[g], t2[g], _CMP_LT_OQ);
      const __m256d m0 = _mm256_and_pd(c01, c02), m1 = _mm256_andnot_pd(c01, c12);
      const __m256d m2 = _mm256_andnot_pd(_mm256_or_pd(m0, m1), ones);
      t0[g] = _mm256_add_pd(t0[g], _mm256_and_pd(m0, d0[g]));
      t1[g] = _mm256_add_pd(t1[g], _mm256_and_pd(m1, d1[g]));
      t2[g] = _mm256_add_pd(t2[g], _mm256_and_pd(m2, d2[g]));
      const __m256i st = _mm256_or_si256(_mm256_or_si256(_mm256_and_si256(_mm256_castpd_si256(m0), s0[g]),
                                                         _mm256_and_si256(_mm256_castpd_si256(m1), s1[g])),
                                         _mm256_and_si256(_mm256_castpd_si256(m2), s2[g]));
      x[g] = _mm256_add_epi64(x[g], st);
      const __m256d dist = _mm256_min_pd(_mm256_min_pd(t0[g], t1[g]), t2[g]);
      const __m256d le = _mm256_cmp_pd(dist, len[g], _CMP_LE_OQ);
      cnt[g] = _mm256_sub_epi64(cnt[g], _mm256_castpd_si256(le));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out[g].index + 4 * k), x[g]);
      alive |= _mm256_movemask_pd(le);
    }
    if (alive == 0) break;
  }
  for (int g = 0; g < kGroups; ++g) {
    alignas(32) std::int64_t c[4];
    _mm256_store_si256(reinterpret_cast<__m256i*>(c), cnt[g]);
    for (int l = 0; l < 4; ++l) out[g].count[l] = static_cast<int>(c[l]);
  }
}

// DP's terms p rho over Psi's records [0, m - m % 4), four at a time, into DpSum's limbs: the
// centre offsets computed as centre_offset does (the tables' values), then rho_term's expression
// lane by lane (max / min as its comparisons: NaN to 0), then DpSum::add.
struct DpGeometry {
  int base[3];  // key difference to the sensor's key of box coordinate 0
  int shift[3];
  std::uint32_t mask;
  double res, fraction[3], los[3], rho2;
};

__attribute__((target("avx2"))) std::size_t dp_avx2(const std::uint32_t* box, const float* p, std::size_t m,
                                                    const DpGeometry& g, DpSum& sum) {
  const __m128i mask = _mm_set1_epi32(static_cast<int>(g.mask));
  const __m256d res = _mm256_set1_pd(g.res), rho2 = _mm256_set1_pd(g.rho2), zero = _mm256_setzero_pd(),
                one = _mm256_set1_pd(1.0);
  __m128i shift[3], base[3];
  __m256d fraction[3], los[3];
  for (int a = 0; a < 3; ++a) {
    shift[a] = _mm_cvtsi32_si128(g.shift[a]);
    base[a] = _mm_set1_epi32(g.base[a]);
    fraction[a] = _mm256_set1_pd(g.fraction[a]);
    los[a] = _mm256_set1_pd(g.los[a]);
  }
  std::size_t i = 0;
  for (; i + 4 <= m; i += 4) {
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(box + i));
    __m256d o[3];
    for (int a = 0; a < 3; ++a) {
      const __m128i l = _mm_add_epi32(_mm_and_si128(_mm_srl_epi32(b, shift[a]), mask), base[a]);
      o[a] = _mm256_add_pd(_mm256_mul_pd(_mm256_cvtepi32_pd(l), res), fraction[a]);
    }
    const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(o[0], o[0]), _mm256_mul_pd(o[1], o[1])),
                                     _mm256_mul_pd(o[2], o[2]));
    const __m256d dt = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(o[0], los[0]), _mm256_mul_pd(o[1], los[1])),
                                     _mm256_mul_pd(o[2], los[2]));
    const __m256d r = _mm256_div_pd(_mm256_mul_pd(rho2, dt), _mm256_mul_pd(d2, _mm256_sqrt_pd(d2)));
    const __m256d c = _mm256_min_pd(_mm256_max_pd(r, zero), one);
    alignas(32) double t[4];
    _mm256_store_pd(t, _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(p + i)), c));
    for (int k = 0; k < 4; ++k) sum.add(t[k]);
  }
  return i;
}

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }
#endif

// ---------------------------------------------------------------------------------------------
// Pass 2: counting along one ray.

struct Count {
  Stamp* stamp;
  unsigned gen;  // generation << kFlagBits
  const std::uint8_t* cells;
  unsigned dims[3];
  int vbase[3];  // view coordinates of box coordinate 0
  int shift[3];  // box coordinate of axis a: (box index >> shift[a]) & mask
  std::uint32_t mask;
  const double* sq[3];  // per axis and box coordinate: centre offset squared
  double rmin2, rmax2, rho2;
  std::uint32_t n = 0, i_min = 0, i_max = 0;
  // Psi's voxels in the view in the order they were counted, their walk indices (p is looked up
  // afterwards: most keys a ray yields were counted already).
  std::int64_t* rec_index;
  std::size_t records = 0;
};

// One ray's keys [0, keys), index[k * lanes] their walk indices, cut into segments where the
// way to count is the same: the zone (centre out of range, to be decided, in range) and whether
// the voxel is in the view (else unknown, p = 0). The phase: 0 free voxels only so far, 1 an
// unknown one seen, 2 the first occupied one passed (N only).
enum Zone { kOut, kExact, kIn };

struct RayCount {
  const std::int64_t* index;
  int lanes;
  int phase = 0;
};

// Stamps: generations only grow (the box is cleared when they wrap), so a stamp older than this
// rating's is below gen: "not yet in N" is s < gen and counting it is s = max(s, gen).
template <int kZone, bool kInView, int kPhase>
int count_segment(RayCount& r, Count& w, int k, int end) {
  if (kZone == kOut && kPhase == 2) return end;  // nothing to count
  const int lanes = r.lanes;
  const std::int64_t* __restrict x = r.index + static_cast<std::ptrdiff_t>(k) * lanes;
  Stamp* __restrict const stamp = w.stamp;
  const std::uint8_t* __restrict const cells = w.cells;
  std::int64_t* __restrict const rec_index = w.rec_index;
  const unsigned gen = w.gen;
  unsigned n = 0, i_max = 0;
  std::size_t rec = w.records;
  for (; k < end; ++k, x += lanes) {
    const std::int64_t xi = *x;
    const std::uint32_t b = static_cast<std::uint32_t>(xi);
    unsigned st = kUnknown;
    if (kPhase < 2 && kInView) st = cells[static_cast<std::int32_t>(xi >> 32)];
    unsigned in = 0;
    if (kZone == kIn) {
      in = 1;
    } else if (kZone == kExact) {
      const double d2 = w.sq[0][(b >> w.shift[0]) & w.mask] + w.sq[1][(b >> w.shift[1]) & w.mask] +
                        w.sq[2][(b >> w.shift[2]) & w.mask];
      in = (d2 >= w.rmin2) & (d2 <= w.rmax2);
    }
    if (kPhase == 0 && st != kFree) {
      // The ray's first non-free voxel: N, Psi, and Imin when unknown, in range, new.
      if (in) {
        unsigned s = stamp[b];
        n += s < gen;
        s = std::max(s, gen);
        if (!(s & kPsiBit)) {
          s |= kPsiBit;
          i_max += st == kUnknown;
          if (kInView) rec_index[rec++] = xi;
        }
        if (st == kUnknown && !(s & kIminBit)) {
          s |= kIminBit;
          ++w.i_min;
        }
        stamp[b] = static_cast<Stamp>(s);
      }
      r.phase = st == kOccupied ? 2 : 1;
      ++k;
      break;
    }
    if (kZone == kIn) {
      const unsigned s = stamp[b];
      n += s < gen;
      const unsigned t = std::max(s, gen);
      if (kPhase < 2) {
        const unsigned new_psi = ~t & kPsiBit;
        if (kPhase == 1) i_max += new_psi & static_cast<unsigned>(st == kUnknown);
        if (kInView) {
          rec_index[rec] = xi;
          rec += new_psi;
        }
        stamp[b] = static_cast<Stamp>(t | kPsiBit);
      } else {
        stamp[b] = static_cast<Stamp>(t);
      }
    } else if (kZone == kExact) {
      const unsigned s = stamp[b];
      const unsigned m = 0u - in;  // all ones when in range
      n += in & static_cast<unsigned>(s < gen);
      const unsigned t = std::max(s, gen & m);
      if (kPhase < 2) {
        const unsigned new_psi = ~t & in & kPsiBit;
        if (kPhase == 1) i_max += new_psi & static_cast<unsigned>(st == kUnknown);
        if (kInView) {
          rec_index[rec] = xi;
          rec += new_psi;
        }
        stamp[b] = static_cast<Stamp>(t | new_psi);
      } else {
        stamp[b] = static_cast<Stamp>(t);
      }
    }
    if (kPhase == 1 && st == kOccupied) {
      r.phase = 2;
      ++k;
      break;
    }
  }
  w.n += n;
  w.i_max += i_max;
  w.records = rec;
  return k;
}

template <int kZone, bool kInView>
int count_segment_in_phase(RayCount& r, Count& w, int k, int end) {
  switch (r.phase) {
    case 0:
      return count_segment<kZone, kInView, 0>(r, w, k, end);
    case 1:
      return count_segment<kZone, kInView, 1>(r, w, k, end);
    default:
      return count_segment<kZone, kInView, 2>(r, w, k, end);
  }
}

// Keys [0, keys): centres out of range for k < out_end, in range for k in [in_begin, in_end),
// to be decided elsewhere; in the view for k in [view_begin, view_end).
void count_ray(const std::int64_t* index, int lanes, int keys, int out_end, int in_begin, int in_end,
               int view_begin, int view_end, Count& w) {
  RayCount r{index, lanes, 0};
  // The segments' ends: the zone cuts (sorted) merged with the view's.
  const int zc[3] = {out_end, in_begin, in_end};
  const int vc[2] = {view_begin, view_end};
  int k = 0, i = 0, j = 0;
  while (k < keys) {
    int end = keys;
    while (i < 3 && zc[i] <= k) ++i;
    while (j < 2 && vc[j] <= k) ++j;
    if (i < 3) end = std::min(end, zc[i]);
    if (j < 2) end = std::min(end, vc[j]);
    const int zone = k < out_end ? kOut : (k >= in_begin && k < in_end) ? kIn : kExact;
    const bool in_view = k >= view_begin && k < view_end;
    while (k < end) {
      if (zone == kOut)
        k = in_view ? count_segment_in_phase<kOut, true>(r, w, k, end)
                    : count_segment_in_phase<kOut, false>(r, w, k, end);
      else if (zone == kExact)
        k = in_view ? count_segment_in_phase<kExact, true>(r, w, k, end)
                    : count_segment_in_phase<kExact, false>(r, w, k, end);
      else
        k = in_view ? count_segment_in_phase<kIn, true>(r, w, k, end)
                    : count_segment_in_phase<kIn, false>(r, w, k, end);
    }
  }
}

// The first k in [0, n) at which pred holds, n if none; pred monotone (false ... true). Without
// branches on pred (a bisection's branches are as good as random).
template <typename Pred>
int first_true(int n, Pred pred) {
  int lo = 0, len = n;
  while (len > 0) {
    const int half = len >> 1;
    const bool t = pred(lo + half);
    lo = t ? lo : lo + half + 1;
    len = t ? half : len - half - 1;
  }
  return lo;
}

// The keys [begin, end) of a ray in the view: along each axis its box coordinate is monotone,
// so the keys inside the view's slab of that axis are an interval, found by bisection.
void view_interval(const std::int64_t* index, int lanes, int keys, const Count& w, const int* steps,
                   int& begin, int& end) {
  begin = 0;
  end = keys;
  for (int a = 0; a < 3; ++a) {
    auto coord = [&](int k) {
      return static_cast<int>((static_cast<std::uint32_t>(index[k * lanes]) >> w.shift[a]) & w.mask) +
             w.vbase[a];
    };
    const int lo = 0, hi = static_cast<int>(w.dims[a]) - 1;  // view coordinates inside
    auto first = [&](auto pred) { return first_true(keys, [&](int k) { return pred(coord(k)); }); };
    int b, e;
    if (steps[a] > 0) {
      b = first([&](int c) { return c >= lo; });
      e = first([&](int c) { return c > hi; });
    } else if (steps[a] < 0) {
      b = first([&](int c) { return c <= hi; });
      e = first([&](int c) { return c < lo; });
    } else {
      const int c = coord(0);
      b = 0;
      e = c >= lo && c <= hi ? keys : 0;
    }
    begin = std::max(begin, b);
    end = std::min(end, e);
  }
  if (end < begin) end = begin;
}

}  // namespace

namespace detail {

int walk_lanes(RayKernel k) { return k == RayKernel::kAvx2 ? 4 : k == RayKernel::kSse2 ? 2 : 1; }

int walk_groups(RayKernel k) {
#ifdef VSEARCH_RATING_X86
  return k == RayKernel::kScalar ? 1 : kGroups;
#else
  (void)k;
  return 1;
#endif
}

void walk_batch(RayKernel k, const RaySetup* const* rays, std::int64_t start, WalkOut* out, int max_steps) {
#ifdef VSEARCH_RATING_X86
  if (k == RayKernel::kAvx2) return walk_avx2(rays, start, out, max_steps);
  if (k == RayKernel::kSse2) return walk_sse2(rays, start, out, max_steps);
#endif
  walk_scalar(*rays[0], start, out[0], max_steps);
}

}  // namespace detail

void RatingParams::validate() const {
  if (!std::isfinite(rmin) || rmin < 0.0) bad("rmin must be finite and >= 0", rmin);
  if (!std::isfinite(rmax) || rmax <= rmin) bad("rmax must be finite and > rmin", rmax);
  if (!std::isfinite(rho_range) || rho_range < 0.0) bad("rho_range must be finite and >= 0", rho_range);
  if (!(elevation_full >= 0.0 && elevation_full <= kPi / 2 + 1e-12))
    bad("elevation_full must be in [0, pi/2] radians", elevation_full);
  if (!(elevation_zero >= elevation_full && elevation_zero <= kPi / 2 + 1e-12))
    bad("elevation_zero must be in [elevation_full, pi/2] radians", elevation_zero);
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

double new_information(const Terms& t, double alpha_avg, double alpha_err) {
  return t.i_max == 0 ? 0.0
                      : alpha_avg * (static_cast<double>(t.i_max) + t.i_min) / (2.0 * t.n) +
                            alpha_err * static_cast<double>(t.i_min) / t.i_max;
}

double rho(const RatingParams& p, double d, double theta) {
  const double r0 = p.rho_range > 0.0 ? p.rho_range : p.rmin;
  const double f = d > r0 ? (r0 / d) * (r0 / d) : 1.0;
  return std::clamp(f * std::cos(theta), 0.0, 1.0);
}

struct RayTemplateCache::Impl {
  std::size_t max_bytes;
  bool on_demand = true;
  mutable std::mutex m;
  std::map<std::vector<double>, std::shared_ptr<const detail::RayTemplate>> held;
  struct Wanted {
    RatingParams p;
    double res, pan, tilt;
  };
  std::deque<Wanted> wanted;                        // wanted twice, oldest first
  std::map<std::vector<double>, int> wanted_count;  // ratings that went without it
  Stats stats;

  static std::vector<double> key_of(const RatingParams& p, double res, double pan, double tilt) {
    return {res,
            p.rmin,
            p.rmax,
            p.rho_range,
            p.elevation_full,
            p.elevation_zero,
            p.hfov,
            p.vfov,
            static_cast<double>(p.rays_x),
            static_cast<double>(p.rays_y),
            p.z_head,
            pan,
            tilt};
  }

  // The template of (p, res, pan, tilt); where it is missing, built (build: true) or wanted.
  std::shared_ptr<const detail::RayTemplate> get(const RatingParams& p, double res, double pan, double tilt,
                                                 bool build) {
    std::vector<double> key = key_of(p, res, pan, tilt);
    std::lock_guard<std::mutex> lock(m);
    if (const auto it = held.find(key); it != held.end()) return it->second;
    if (!build) {
      if (++wanted_count[key] == 2) wanted.push_back({p, res, pan, tilt});
      return nullptr;
    }
    wanted_count.erase(key);
    const auto t0 = std::chrono::steady_clock::now();
    auto t = detail::build_template(p, res, pan, tilt);
    stats.build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++stats.built;
    const std::size_t bytes = t ? t->bytes() : sizeof(key);
    if (stats.bytes + bytes > max_bytes) {
      held.clear();
      stats.bytes = 0;
      ++stats.emptied;
    }
    held.emplace(std::move(key), t);
    stats.bytes += bytes;
    stats.templates = held.size();
    return t;
  }
};

RayTemplateCache::RayTemplateCache(std::size_t max_bytes, bool build_on_demand)
    : impl_(std::make_unique<Impl>()) {
  impl_->max_bytes = max_bytes;
  impl_->on_demand = build_on_demand;
}
bool RayTemplateCache::prepare_wanted(double plane) {
  Impl::Wanted w;
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    while (!impl_->wanted.empty() && impl_->wanted.front().p.z_head != plane) {  // forgotten: wanted anew
      const Impl::Wanted& f = impl_->wanted.front();
      impl_->wanted_count.erase(Impl::key_of(f.p, f.res, f.pan, f.tilt));
      impl_->wanted.pop_front();
    }
    if (impl_->wanted.empty()) return false;
    w = impl_->wanted.front();
    impl_->wanted.pop_front();
  }
  return prepare(w.p, w.res, w.pan, w.tilt);
}
RayTemplateCache::~RayTemplateCache() = default;
bool RayTemplateCache::prepare(const RatingParams& params, double resolution, double pan, double tilt) {
  const std::uint64_t before = stats().built;
  impl_->get(params, resolution, pan, tilt, true);
  return stats().built > before;
}

RayTemplateCache::Stats RayTemplateCache::stats() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->stats;
}

Rater::Rater(const world::DenseView& view, const std::vector<float>& probability, const RatingParams& params,
             std::shared_ptr<RayTemplateCache> templates)
    : view_(view),
      probability_(probability),
      params_(effective(params, view.resolution())),
      templates_(templates ? std::move(templates) : std::make_shared<RayTemplateCache>()),
      template_scratch_(std::make_shared<detail::TemplateScratch>()) {
  const std::size_t cells = view.cells().size();
  if (!probability.empty() && probability.size() != cells)
    throw std::invalid_argument("Rater: probability has " + std::to_string(probability.size()) +
                                " values, the view " + std::to_string(cells) + " voxels");
  if (cells >= (std::size_t{1} << 31))  // view indices are int32 in the walk
    throw std::invalid_argument("Rater: the view has " + std::to_string(cells) + " voxels (2^31 at most)");
  // Every voxel a ray yields is within ceil(rmax / res) + 1 of the sensor's on each axis.
  const double r = std::ceil(params_.rmax / view.resolution()) + 2.0;
  int bits = 1;
  while (bits <= kMaxBoxBits && static_cast<double>(1 << bits) < 2.0 * r + 1.0) ++bits;
  if (bits > kMaxBoxBits)
    throw std::invalid_argument("Rater: rmax / resolution too large (" + std::to_string(params_.rmax) +
                                " m at " + std::to_string(view.resolution()) + " m)");
  box_radius_ = static_cast<int>(r);
  box_bits_ = bits;
  stamp_.assign(std::size_t{1} << (3 * bits), Stamp{0});
  optical_ = optical_directions(params_);
  use_kernel(RayKernel::kAuto);
}

void Rater::use_kernel(RayKernel k) {
#ifdef VSEARCH_RATING_X86
  if (k == RayKernel::kAuto) k = cpu_has_avx2() ? RayKernel::kAvx2 : RayKernel::kSse2;
  if (k == RayKernel::kAvx2 && !cpu_has_avx2()) throw std::invalid_argument("Rater: this CPU has no AVX2");
#else
  if (k == RayKernel::kAuto) k = RayKernel::kScalar;
  if (k != RayKernel::kScalar) throw std::invalid_argument("Rater: SIMD kernels need x86-64");
#endif
  kernel_ = k;
}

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
  if (use_templates_ && sensor_fraction(ko[0], res, f.sensor.x()) == 0.0 &&
      sensor_fraction(ko[1], res, f.sensor.y()) == 0.0) {  // at a column centre
    const auto tmpl = templates_->impl_->get(p, res, c.pan, c.tilt, templates_->impl_->on_demand);
    detail::TemplateCounts tc;
    const bool done = tmpl && rate_with_template(*tmpl, f, ko, p, res, optical_, kernel_, view_, probability_,
                                                 *template_scratch_, tc, t);
    counts_.rays_checked += tc.rays_checked;
    counts_.rays_different += tc.rays_different;
    if (done) {
      ++counts_.templated;
      return finish(p, t);
    }
  }
  ++counts_.dda;

  if (++generation_ > kMaxGeneration) {
    std::fill(stamp_.begin(), stamp_.end(), Stamp{0});
    generation_ = 1;
  }
  const int rb = box_radius_, bits = box_bits_, side = 1 << bits;
  Count w;
  w.stamp = stamp_.data();
  w.gen = generation_ << kFlagBits;
  w.cells = view_.cells().data();
  w.mask = static_cast<std::uint32_t>(side - 1);
  int vlo[3], vhi[3];
  const std::int64_t vstride[3] = {1, view_.dims().x(),
                                   static_cast<std::int64_t>(view_.dims().x()) * view_.dims().y()};
  for (int a = 0; a < 3; ++a) {
    w.dims[a] = static_cast<unsigned>(view_.dims()[a]);
    vlo[a] = view_.origin_key()[a];
    vhi[a] = vlo[a] + view_.dims()[a] - 1;
    w.vbase[a] = ko[a] - rb - vlo[a];
  }
  // The box's fastest axis: the one closest to the line of sight (most steps go along it).
  std::int64_t bstride[3];
  {
    int order[3] = {0, 1, 2};
    std::sort(order, order + 3, [&](int a, int b) { return std::abs(f.los[a]) > std::abs(f.los[b]); });
    for (int i = 0; i < 3; ++i) {
      w.shift[order[i]] = i * bits;
      bstride[order[i]] = std::int64_t{1} << (i * bits);
    }
  }
  // Per axis and box coordinate: the centre's offset squared and times the line of sight.
  table_.resize(6 * static_cast<std::size_t>(side));
  const double fraction[3] = {sensor_fraction(ko[0], res, f.sensor.x()),
                              sensor_fraction(ko[1], res, f.sensor.y()),
                              sensor_fraction(ko[2], res, f.sensor.z())};
  const double* dot[3];
  for (int a = 0; a < 3; ++a) {
    double* sq = table_.data() + (2 * a) * side;
    double* dt = table_.data() + (2 * a + 1) * side;
    for (int l = 0; l < side; ++l) {
      const double o = centre_offset(l - rb, res, fraction[a]);
      sq[l] = o * o;
      dt[l] = o * f.los[a];
    }
    w.sq[a] = sq;
    dot[a] = dt;
  }
  w.rmin2 = p.rmin * p.rmin;
  w.rmax2 = p.rmax * p.rmax;
  w.rho2 = rho_square(p);
  // Where a voxel is surely out of / in range (see the top of the file), as exit distances.
  const double margin = 0.9 * res;
  const struct { double near_out, near_in, far_in; } zones{p.rmin - margin, p.rmin + margin, p.rmax - margin};

  const std::uint32_t box_origin = static_cast<std::uint32_t>(rb * (bstride[0] + bstride[1] + bstride[2]));
  const std::int64_t view_origin =
      (ko[0] - vlo[0]) * vstride[0] + (ko[1] - vlo[1]) * vstride[1] + (ko[2] - vlo[2]) * vstride[2];
  const std::int64_t start =
      static_cast<std::int64_t>(static_cast<std::uint64_t>(view_origin) << 32) + box_origin;

  WalkLayout layout;
  for (int a = 0; a < 3; ++a) {
    layout.vstride[a] = vstride[a];
    layout.bstride[a] = bstride[a];
    layout.vlo[a] = vlo[a];
    layout.vhi[a] = vhi[a];
  }
  layout.box_origin = box_origin;

  const int lanes = kernel_ == RayKernel::kAvx2 ? 4 : kernel_ == RayKernel::kSse2 ? 2 : 1;
#ifdef VSEARCH_RATING_X86
  const int groups = kernel_ == RayKernel::kScalar ? 1 : kGroups;
#else
  const int groups = 1;
#endif
  const int batch = lanes * groups;
  const int max_steps = 3 * side + 8;  // > any ray's steps (about 3 (R + 2))
  const std::size_t group_size = static_cast<std::size_t>(max_steps) * lanes;
  walk_index_.resize(group_size * groups);
  const std::size_t rays = optical_.size() / 3;
  if (rec_index_.size() < 4096) rec_index_.resize(4096);

  RaySetup setups[16];
  const RaySetup* batch_rays[16];
  const RaySetup idle = idle_ray();

  for (std::size_t r0 = 0; r0 < rays; r0 += batch) {
    // computeRayKeys' initialisation, on the same types.
    for (int b = 0; b < batch; ++b) {
      batch_rays[b] = &idle;
      if (r0 + b >= rays) continue;
      RaySetup& r = setups[b];
      if (!setup_ray(f, f.end(&optical_[3 * (r0 + b)]), res, ko, layout, r)) continue;
      batch_rays[b] = &r;
    }

    WalkOut out[4];
    for (int g = 0; g < groups; ++g) out[g].index = walk_index_.data() + g * group_size;
#ifdef VSEARCH_RATING_X86
    if (kernel_ == RayKernel::kAvx2)
      walk_avx2(batch_rays, start, out, max_steps);
    else if (kernel_ == RayKernel::kSse2)
      walk_sse2(batch_rays, start, out, max_steps);
    else
#endif
      walk_scalar(*batch_rays[0], start, out[0], max_steps);

    for (int b = 0; b < batch; ++b) {
      const RaySetup& r = *batch_rays[b];
      if (!r.valid) continue;
      const int g = b / lanes, l = b % lanes;
      const std::int64_t* index = out[g].index + l;
      int keys = 1 + out[g].count[l];
      if (r.n_total < keys && static_cast<std::uint32_t>(index[r.n_total * lanes]) == r.box_end)
        keys = r.n_total;
      // Zones, 3 keys in hand: out of range below out_end, in range in [in_begin, in_end).
      const int out_end = std::clamp(keys_before(r, zones.near_out) - 3, 0, keys);
      const int in_begin = std::clamp(keys_before(r, zones.near_in) + 4, 0, keys);
      const int in_end = std::clamp(keys_before(r, zones.far_in) - 3, in_begin, keys);
      int view_begin = 0, view_end = keys;
      if (r.view == RaySetup::kOutside)
        view_end = 0;
      else if (r.view == RaySetup::kPartly)
        view_interval(index, lanes, keys, w, r.sign, view_begin, view_end);
      if (rec_index_.size() < w.records + keys) rec_index_.resize(2 * (w.records + keys));
      w.rec_index = rec_index_.data();
      count_ray(index, lanes, keys, out_end, in_begin, in_end, view_begin, view_end, w);
    }
  }

  // DP over Psi's voxels with p != 0: first their p, packed.
  DpSum dp;
  if (!probability_.empty()) {
    const float* prob = probability_.data();
    const std::int64_t* index = rec_index_.data();
    if (rec_box_.size() < w.records) {
      rec_box_.resize(rec_index_.size());
      rec_p_.resize(rec_index_.size());
    }
    std::uint32_t* box = rec_box_.data();
    float* rp = rec_p_.data();
    std::size_t m = 0;
    for (std::size_t i = 0; i < w.records; ++i) {
      const float pv = prob[static_cast<std::int32_t>(index[i] >> 32)];
      box[m] = static_cast<std::uint32_t>(index[i]);
      rp[m] = pv;
      m += pv != 0.0f;
    }
    const int sh0 = w.shift[0], sh1 = w.shift[1], sh2 = w.shift[2];
    const std::uint32_t mask = w.mask;
    const Elevation el(p);
    auto term = [&](std::size_t i) {
      const std::uint32_t b = box[i];
      const std::uint32_t x = (b >> sh0) & mask, y = (b >> sh1) & mask, z = (b >> sh2) & mask;
      const double h2 = w.sq[0][x] + w.sq[1][y];
      const double d2 = h2 + w.sq[2][z];
      const double dt = dot[0][x] + dot[1][y] + dot[2][z];
      const double t = rp[i] * rho_term(w.rho2, d2, dt);
      return el.on ? t * el.eta(h2, w.sq[2][z]) : t;
    };
    std::size_t i = 0;
#ifdef VSEARCH_RATING_X86
    if (kernel_ == RayKernel::kAvx2 && !el.on) {  // the elevation factor: scalar (atan2)
      DpGeometry g;
      for (int a = 0; a < 3; ++a) {
        g.base[a] = -rb;
        g.shift[a] = w.shift[a];
        g.fraction[a] = fraction[a];
        g.los[a] = f.los[a];
      }
      g.mask = w.mask;
      g.res = res;
      g.rho2 = w.rho2;
      i = dp_avx2(box, rp, m, g, dp);
    }
#endif
    for (; i < m; ++i) dp.add(term(i));
  }
  t.n = w.n;
  t.i_min = w.i_min;
  t.i_max = w.i_max;
  t.dp = dp.total();
  return finish(p, t);
}

Terms rate_with_octomap(const octomap::OcTree& tree, const world::DenseView& view,
                        const std::vector<float>& probability, const RatingParams& params,
                        const core::SensorConfiguration& c) {
  const RatingParams p = effective(params, view.resolution());
  if (tree.getResolution() != view.resolution())
    throw std::invalid_argument("rate_with_octomap: the tree's resolution " +
                                std::to_string(tree.getResolution()) + " differs from the view's " +
                                std::to_string(view.resolution()));
  if (!probability.empty() && probability.size() != view.cells().size())
    throw std::invalid_argument("rate_with_octomap: probability has " + std::to_string(probability.size()) +
                                " values, the view " + std::to_string(view.cells().size()) + " voxels");
  Terms t;
  if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.pan) || !std::isfinite(c.tilt)) return t;
  const Frame f(p, c);
  const std::vector<double> optical = optical_directions(p);
  const double res = tree.getResolution();
  const double rmin2 = p.rmin * p.rmin, rmax2 = p.rmax * p.rmax, rho2 = rho_square(p);
  const octomap::OcTreeKey okey = view.origin_key();
  // The sensor's key, as computeRayKeys finds it (every ray yields nothing when it has none).
  int ko[3];
  for (int a = 0; a < 3; ++a)
    if (!to_key(1.0 / res, f.origin(a), ko[a])) return finish(p, t);
  const double fraction[3] = {sensor_fraction(ko[0], res, f.sensor.x()),
                              sensor_fraction(ko[1], res, f.sensor.y()),
                              sensor_fraction(ko[2], res, f.sensor.z())};
  using KeySet = std::unordered_set<octomap::OcTreeKey, octomap::OcTreeKey::KeyHash>;
  KeySet in_n, in_psi, in_imin;
  octomap::KeyRay ray;
  DpSum dp;
  const Elevation el(p);
  for (std::size_t r = 0; r < optical.size() / 3; ++r) {
    if (!tree.computeRayKeys(f.origin, f.end(&optical[3 * r]), ray)) continue;
    bool seen = false;  // a non-free voxel passed
    auto it = ray.begin();
    for (; it != ray.end(); ++it) {  // to the first occupied voxel: N, Psi, Imax, Imin
      const octomap::OcTreeKey& key = *it;
      const double ox = centre_offset(key[0] - ko[0], res, fraction[0]);
      const double oy = centre_offset(key[1] - ko[1], res, fraction[1]);
      const double oz = centre_offset(key[2] - ko[2], res, fraction[2]);
      const double d2 = ox * ox + oy * oy + oz * oz;
      const bool in_range = d2 >= rmin2 && d2 <= rmax2;
      const octomap::OcTreeNode* node = tree.search(key);
      const std::uint8_t st = node == nullptr ? kUnknown : tree.isNodeOccupied(node) ? kOccupied : kFree;
      if (in_range) {
        in_n.insert(key);
        if (in_psi.insert(key).second) {
          t.i_max += st == kUnknown;
          const int vx = key[0] - okey[0], vy = key[1] - okey[1], vz = key[2] - okey[2];
          const float pv =
              !probability.empty() && view.inside(vx, vy, vz) ? probability[view.index(vx, vy, vz)] : 0.0f;
          if (pv != 0.0f) {
            const double t = pv * rho_term(rho2, d2, ox * f.los.x() + oy * f.los.y() + oz * f.los.z());
            dp.add(el.on ? t * el.eta(ox * ox + oy * oy, oz * oz) : t);
          }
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
      const double ox = centre_offset(key[0] - ko[0], res, fraction[0]);
      const double oy = centre_offset(key[1] - ko[1], res, fraction[1]);
      const double oz = centre_offset(key[2] - ko[2], res, fraction[2]);
      const double d2 = ox * ox + oy * oy + oz * oz;
      if (d2 >= rmin2 && d2 <= rmax2) in_n.insert(key);
    }
  }
  t.n = static_cast<std::uint32_t>(in_n.size());
  t.dp = dp.total();
  return finish(p, t);
}

}  // namespace vsearch::rating
