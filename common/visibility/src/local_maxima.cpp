// Local maxima and clusters of the visibility map (see local_maxima.hpp).
// Fast path: the window maximum is separable (orientation window per cell, then x, then y), each
// step a flat loop over whole orientation vectors (compiled for AVX2 too, picked at run time);
// rows stream through a ring of window_xy rows so that the work stays in cache. Configurations
// equal to their window maximum survive; ties among them are settled greedily in candidate order.
#include "vsearch/visibility/local_maxima.hpp"

#include "clones.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace vsearch::visibility {

namespace {

void check(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable, const LocalMaximaParams& p) {
  if (p.window_xy < 1 || p.window_xy % 2 == 0)
    throw std::invalid_argument("local maxima: window_xy = " + std::to_string(p.window_xy) + " must be odd and >= 1");
  if (p.window_orientation < 1 || p.window_orientation % 2 == 0)
    throw std::invalid_argument("local maxima: window_orientation = " + std::to_string(p.window_orientation) +
                                " must be odd and >= 1");
  if (p.threads < 0 || p.threads > 64)
    throw std::invalid_argument("local maxima: threads = " + std::to_string(p.threads) +
                                " must be in 0..64 (0: the machine's cores)");
  if (!reachable.empty() && reachable.size() != map.grid().cells())
    throw std::invalid_argument("local maxima: reachable mask has " + std::to_string(reachable.size()) +
                                " cells, the grid " + std::to_string(map.grid().cells()));
}

bool is_reachable(const std::vector<std::uint8_t>& reachable, std::size_t cell) {
  return reachable.empty() || reachable[cell] != 0;
}

std::vector<Candidate> settle(const VisibilityMap& map, std::vector<std::size_t>& survivors,
                              const LocalMaximaParams& p) {
  const auto& v = map.values();
  std::sort(survivors.begin(), survivors.end(), [&](std::size_t a, std::size_t b) {
    return v[a] > v[b] || (v[a] == v[b] && a < b);
  });
  const int no = map.orientations(), np = map.pan_bins(), nt = map.tilt_bins();
  const int nx = map.grid().nx, ny = map.grid().ny;
  const int hxy = p.window_xy / 2, ho = p.window_orientation / 2;
  std::vector<Candidate> out;
  std::vector<std::size_t> taken;  // accepted, for ties: a survivor is dropped if an accepted one of equal value is in its window
  auto decode = [&](std::size_t idx) {
    Candidate c;
    const std::size_t cell = idx / no;
    const int o = static_cast<int>(idx % no);
    c.ix = static_cast<int>(cell % nx);
    c.iy = static_cast<int>(cell / nx);
    c.k = o / nt;
    c.j = o % nt;
    c.visibility = v[idx];
    return c;
  };
  auto in_window = [&](const Candidate& a, const Candidate& b) {
    if (std::abs(a.ix - b.ix) > hxy || std::abs(a.iy - b.iy) > hxy || std::abs(a.j - b.j) > ho) return false;
    const int dk = std::abs(a.k - b.k);
    return std::min(dk, np - dk) <= ho;
  };
  (void)ny;
  std::size_t run_start = 0;  // accepted candidates with the current visibility start here
  for (std::size_t idx : survivors) {
    Candidate c = decode(idx);
    if (!out.empty() && out.back().visibility != c.visibility) run_start = out.size();
    bool tie = false;
    for (std::size_t t = run_start; t < out.size() && !tie; ++t) tie = in_window(out[t], c);
    if (tie) continue;
    out.push_back(c);
    if (p.max_candidates && out.size() >= p.max_candidates) break;
  }
  return out;
}

}  // namespace

namespace {

// The orientation window's maximum for one cell: tilt neighbours (clamped) then pan neighbours
// (wrapped), each as flat loops over the cell's vector; the few tilt entries whose flat
// neighbours belong to another pan bin are redone. pad: no + 2 nt ho scratch values.
// 0: all zero; else the bits of all values or-ed (> 0xffff: they do not fit 16 bits).
VSEARCH_CLONES std::uint32_t or_all(const std::uint32_t* v, int n) {
  std::uint32_t any = 0;
  for (int o = 0; o < n; ++o) any |= v[o];
  return any;
}

// Returns false when a value does not fit T (out is then meaningless).
template <typename T>
VSEARCH_CLONES bool orientation_max(const std::uint32_t* v, T* out, int np, int nt, int ho, T* pad) {
  const int no = np * nt;
  const std::uint32_t bits = or_all(v, no);
  if (bits == 0) {  // common in partly explored maps
    std::fill_n(out, no, T{0});
    return true;
  }
  if (bits > std::numeric_limits<T>::max()) return false;
  if (ho == 1 && nt >= 2 && np >= 3) {  // the paper's 3 x 3 window, branch-free
    T* u = pad + nt;  // u[-nt .. no + nt): tilt maxima with the pan wrap copied in
    u[0] = static_cast<T>(std::max(v[0], v[1]));
    for (int o = 1; o < no - 1; ++o) u[o] = static_cast<T>(std::max(v[o], std::max(v[o - 1], v[o + 1])));
    u[no - 1] = static_cast<T>(std::max(v[no - 1], v[no - 2]));
    for (int k = 0; k < np; ++k) {  // the ends of each tilt vector: their flat neighbours belong to other pans
      u[k * nt] = static_cast<T>(std::max(v[k * nt], v[k * nt + 1]));
      u[k * nt + nt - 1] = static_cast<T>(std::max(v[k * nt + nt - 1], v[k * nt + nt - 2]));
    }
    std::copy_n(u + no - nt, nt, u - nt);
    std::copy_n(u, nt, u + no);
    for (int o = 0; o < no; ++o) out[o] = std::max(u[o], std::max(u[o - nt], u[o + nt]));
    return true;
  }
  T* t = pad + nt * ho;  // t[-nt ho .. no + nt ho) with the pan wrap copied in
  for (int o = 0; o < no; ++o) out[o] = static_cast<T>(v[o]);
  for (int d = 1; d <= ho && d < no; ++d) {
    // branch-free over the inner entries, so that it vectorises; the edges below
    for (int o = d; o < no - d; ++o) out[o] = std::max(out[o], static_cast<T>(std::max(v[o - d], v[o + d])));
    for (int o = 0; o < d; ++o) out[o] = std::max(out[o], static_cast<T>(v[o + d]));
    for (int o = no - d; o < no; ++o) out[o] = std::max(out[o], static_cast<T>(v[o - d]));
  }
  for (int k = 0; k < np; ++k)
    for (int j : {0, nt - 1}) {
      for (int e = 0; e < ho && e < nt; ++e) {
        const int jj = j == 0 ? e : nt - 1 - e;
        std::uint32_t m = 0;
        for (int q = std::max(0, jj - ho); q <= std::min(nt - 1, jj + ho); ++q) m = std::max(m, v[k * nt + q]);
        out[k * nt + jj] = static_cast<T>(m);
      }
    }
  std::copy_n(out, no, t);
  for (int d = 1; d <= ho; ++d) {
    std::copy_n(t + no - d * nt, d * nt, t - d * nt);
    std::copy_n(t, d * nt, t + no);
  }
  for (int o = 0; o < no; ++o) {
    T m = t[o];
    for (int d = 1; d <= ho; ++d) m = std::max(m, std::max(t[o - d * nt], t[o + d * nt]));
    out[o] = m;
  }
  return true;
}

// out[x] = max of in[x - h .. x + h] (clamped) over n vectors of len.
template <typename T>
VSEARCH_CLONES void window_max_x(const T* in, T* out, int n, int len, int h) {
  for (int x = 0; x < n; ++x) {
    T* o = out + static_cast<std::size_t>(x) * len;
    const int lo = std::max(0, x - h), hi = std::min(n - 1, x + h);
    std::copy_n(in + static_cast<std::size_t>(lo) * len, len, o);
    for (int k = lo + 1; k <= hi; ++k) {
      const T* a = in + static_cast<std::size_t>(k) * len;
      for (int e = 0; e < len; ++e) o[e] = std::max(o[e], a[e]);
    }
  }
}

template <typename T>
VSEARCH_CLONES void max_into(T* o, const T* a, std::size_t n) {
  for (std::size_t e = 0; e < n; ++e) o[e] = std::max(o[e], a[e]);
}

// Whether any of the cell's configurations is nonzero and equal to its window maximum.
template <typename T>
VSEARCH_CLONES bool any_survivor(const std::uint32_t* v, const T* m, int no) {
  int any = 0;
  for (int o = 0; o < no; ++o) any |= (v[o] != 0) & (v[o] == m[o]);
  return any != 0;
}

// The box of the reachable cells: values elsewhere count as 0 in every window.
struct Box {
  int x0, x1, y0, y1;
  bool empty() const { return x1 < x0; }
};
Box reachable_box(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable) {
  const int nx = map.grid().nx, ny = map.grid().ny;
  Box b{nx, -1, ny, -1};
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix)
      if (is_reachable(reachable, static_cast<std::size_t>(iy) * nx + ix)) {
        b.x0 = std::min(b.x0, ix);
        b.x1 = std::max(b.x1, ix);
        b.y0 = std::min(b.y0, iy);
        b.y1 = std::max(b.y1, iy);
      }
  return b;
}

// Row by row: each row's orientation maxima, then its running maxima along x, kept in a ring of
// window_xy rows; a row's window maximum is the maximum over its ring neighbours. Everything but
// the visibility values themselves stays in cache. Box rows [row_begin, row_end) only (a thread's
// share: it makes the window_xy / 2 rows on either side of its share again).
// T: 16 bits when every value fits (half the memory traffic, twice the lanes), else 32.
// Returns false when T is too narrow for the values.
template <typename T>
bool survivors_of(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                  const LocalMaximaParams& params, const Box& box, int row_begin, int row_end,
                  std::vector<std::size_t>& survivors) {
  const int nx = map.grid().nx, np = map.pan_bins(), nt = map.tilt_bins(), no = np * nt;
  const int ho = std::min(params.window_orientation / 2, np);
  const int hxy = params.window_xy / 2;
  const auto& v = map.values();
  survivors.clear();
  if (box.empty() || row_end <= row_begin) return true;
  const int x0 = box.x0, y0 = box.y0;
  const int bw = box.x1 - box.x0 + 1, bh = box.y1 - box.y0 + 1;
  const std::size_t row_len = static_cast<std::size_t>(bw) * no;
  const int ring_n = 2 * hxy + 1;
  std::vector<T> orient(row_len), ring(static_cast<std::size_t>(ring_n) * row_len), m(row_len);
  std::vector<T> pad(static_cast<std::size_t>(no + 2 * nt * ho));
  std::vector<char> row_any(static_cast<std::size_t>(bh), 0);  // a row of the box with a reachable cell
  bool fits = true;
  auto make_row = [&](int by) {  // orientation + x maxima of box row by into its ring slot
    T* slot = ring.data() + static_cast<std::size_t>(by % ring_n) * row_len;
    bool any = false;
    for (int bx = 0; bx < bw; ++bx) {
      const std::size_t cell = static_cast<std::size_t>(by + y0) * nx + (bx + x0);
      T* oc = orient.data() + static_cast<std::size_t>(bx) * no;
      if (!is_reachable(reachable, cell)) {
        std::fill_n(oc, no, T{0});
        continue;
      }
      any = true;
      fits = orientation_max(v.data() + cell * no, oc, np, nt, ho, pad.data()) && fits;
    }
    row_any[static_cast<std::size_t>(by)] = any;
    if (any) {
      window_max_x(orient.data(), slot, bw, no, hxy);
    } else {
      std::fill_n(slot, row_len, T{0});
    }
  };
  for (int by = std::max(0, row_begin - hxy); by < std::min(bh, row_begin + hxy); ++by) make_row(by);
  for (int by = row_begin; by < row_end; ++by) {
    if (by + hxy < bh) make_row(by + hxy);
    if (!fits) return false;
    if (!row_any[static_cast<std::size_t>(by)]) continue;
    const int lo = std::max(0, by - hxy), hi = std::min(bh - 1, by + hxy);
    // The window's rows a block at a time: the block of m stays in L1 while each row's streams by
    // once (row by row over whole rows, m went through L2 once per row of the window).
    constexpr std::size_t kBlock = 2048;
    for (std::size_t e0 = 0; e0 < row_len; e0 += kBlock) {
      const std::size_t len = std::min(kBlock, row_len - e0);
      std::copy_n(ring.data() + static_cast<std::size_t>(lo % ring_n) * row_len + e0, len, m.data() + e0);
      for (int k = lo + 1; k <= hi; ++k)
        max_into(m.data() + e0, ring.data() + static_cast<std::size_t>(k % ring_n) * row_len + e0, len);
    }
    for (int bx = 0; bx < bw; ++bx) {
      const std::size_t cell = static_cast<std::size_t>(by + y0) * nx + (bx + x0);
      if (!is_reachable(reachable, cell)) continue;
      const std::uint32_t* vc = v.data() + cell * no;
      const T* mc = m.data() + static_cast<std::size_t>(bx) * no;
      if (!any_survivor(vc, mc, no)) continue;
      for (int o = 0; o < no; ++o)
        if (vc[o] != 0 && vc[o] == mc[o]) survivors.push_back(cell * no + o);
    }
  }
  return true;
}

// The survivors of every box row, in row order: the rows cut into one share per thread.
template <typename T>
bool all_survivors(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                   const LocalMaximaParams& params, const Box& box, std::vector<std::size_t>& survivors) {
  const int bh = box.empty() ? 0 : box.y1 - box.y0 + 1;
  int threads = params.threads > 0 ? params.threads
                                   : std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1,
                                                LocalMaximaParams::kDefaultThreads);
  // A share of fewer rows than the window would make more rows again than it keeps.
  threads = std::max(1, std::min(threads, bh / std::max(1, params.window_xy)));
  if (threads == 1) return survivors_of<T>(map, reachable, params, box, 0, bh, survivors);
  std::vector<std::vector<std::size_t>> part(static_cast<std::size_t>(threads));
  std::vector<char> fits(static_cast<std::size_t>(threads), 1);
  auto share = [&](int t) {
    fits[static_cast<std::size_t>(t)] =
        survivors_of<T>(map, reachable, params, box, bh * t / threads, bh * (t + 1) / threads,
                        part[static_cast<std::size_t>(t)]);
  };
  std::vector<std::thread> workers;
  for (int t = 1; t < threads; ++t) workers.emplace_back(share, t);
  share(0);
  for (auto& w : workers) w.join();
  survivors.clear();
  for (int t = 0; t < threads; ++t) {
    if (!fits[static_cast<std::size_t>(t)]) return false;
    survivors.insert(survivors.end(), part[static_cast<std::size_t>(t)].begin(),
                     part[static_cast<std::size_t>(t)].end());
  }
  return true;
}

}  // namespace

std::vector<Candidate> local_maxima(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                                    const LocalMaximaParams& params) {
  check(map, reachable, params);
  const Box box = reachable_box(map, reachable);
  std::vector<std::size_t> survivors;
  if (!all_survivors<std::uint16_t>(map, reachable, params, box, survivors))
    all_survivors<std::uint32_t>(map, reachable, params, box, survivors);
  return settle(map, survivors, params);
}

std::vector<Candidate> local_maxima_reference(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                                              const LocalMaximaParams& params) {
  check(map, reachable, params);
  const int nx = map.grid().nx, ny = map.grid().ny, np = map.pan_bins(), nt = map.tilt_bins();
  const int hxy = params.window_xy / 2, ho = params.window_orientation / 2;
  std::vector<std::size_t> survivors;
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      if (!is_reachable(reachable, static_cast<std::size_t>(iy) * nx + ix)) continue;
      for (int k = 0; k < np; ++k)
        for (int j = 0; j < nt; ++j) {
          const std::uint32_t c = map.at(ix, iy, k, j);
          if (c == 0) continue;
          bool max = true;
          for (int y = std::max(0, iy - hxy); max && y <= std::min(ny - 1, iy + hxy); ++y)
            for (int x = std::max(0, ix - hxy); max && x <= std::min(nx - 1, ix + hxy); ++x) {
              if (!is_reachable(reachable, static_cast<std::size_t>(y) * nx + x)) continue;
              for (int dk = -ho; max && dk <= ho; ++dk)
                for (int jj = std::max(0, j - ho); max && jj <= std::min(nt - 1, j + ho); ++jj)
                  if (map.at(x, y, ((k + dk) % np + np) % np, jj) > c) max = false;
            }
          if (max) survivors.push_back(map.index(ix, iy, k, j));
        }
    }
  return settle(map, survivors, params);
}

std::vector<std::uint64_t> clusters(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable) {
  const int no = map.orientations();
  std::vector<std::uint64_t> out(map.grid().cells(), 0);
  for (std::size_t cell = 0; cell < out.size(); ++cell) {
    if (!is_reachable(reachable, cell)) continue;
    const std::uint32_t* vc = map.values().data() + cell * no;
    out[cell] = std::accumulate(vc, vc + no, std::uint64_t{0});
  }
  return out;
}

}  // namespace vsearch::visibility
