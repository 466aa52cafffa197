// Local maxima and clusters of the visibility map (see local_maxima.hpp).
// Fast path: the window maximum is separable; a max over the orientation window per cell, then
// running maxima (van Herk / Gil-Werman, three max operations per value whatever the window) along
// x and along y, each over the cell's whole orientation vector at once. Configurations equal to
// their window maximum survive; ties among them are settled greedily in candidate order.
#include "vsearch/visibility/local_maxima.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace vsearch::visibility {

namespace {

void check(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable, const LocalMaximaParams& p) {
  if (p.window_xy < 1 || p.window_xy % 2 == 0)
    throw std::invalid_argument("local maxima: window_xy = " + std::to_string(p.window_xy) + " must be odd and >= 1");
  if (p.window_orientation < 1 || p.window_orientation % 2 == 0)
    throw std::invalid_argument("local maxima: window_orientation = " + std::to_string(p.window_orientation) +
                                " must be odd and >= 1");
  if (!reachable.empty() && reachable.size() != map.grid().cells())
    throw std::invalid_argument("local maxima: reachable mask has " + std::to_string(reachable.size()) +
                                " cells, the grid " + std::to_string(map.grid().cells()));
}

bool is_reachable(const std::vector<std::uint8_t>& reachable, std::size_t cell) {
  return reachable.empty() || reachable[cell] != 0;
}

// Running maximum over a window of w = 2 h + 1 along one axis of n vectors of length len, the i-th
// at data + i * stride; out the same shape. Values outside [0, n) do not exist.
void running_max(const std::uint32_t* in, std::uint32_t* out, int n, std::size_t stride, int len, int h,
                 std::vector<std::uint32_t>& g, std::vector<std::uint32_t>& r) {
  if (h == 0) {
    for (int i = 0; i < n; ++i) std::copy_n(in + i * stride, len, out + i * stride);
    return;
  }
  const int w = 2 * h + 1;
  g.resize(static_cast<std::size_t>(n) * len);
  r.resize(static_cast<std::size_t>(n) * len);
  // g: prefix maxima within blocks of w; r: suffix maxima within blocks of w.
  for (int i = 0; i < n; ++i) {
    const std::uint32_t* a = in + i * stride;
    std::uint32_t* gi = g.data() + static_cast<std::size_t>(i) * len;
    if (i % w == 0) {
      std::copy_n(a, len, gi);
    } else {
      const std::uint32_t* gp = gi - len;
      for (int e = 0; e < len; ++e) gi[e] = std::max(gp[e], a[e]);
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    const std::uint32_t* a = in + i * stride;
    std::uint32_t* ri = r.data() + static_cast<std::size_t>(i) * len;
    if (i % w == w - 1 || i == n - 1) {
      std::copy_n(a, len, ri);
    } else {
      const std::uint32_t* rn = ri + len;
      for (int e = 0; e < len; ++e) ri[e] = std::max(rn[e], a[e]);
    }
  }
  // max over [i - h, i + h] = max(r[i - h], g[i + h]) (clamped at the ends: those blocks are partial).
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - h), hi = std::min(n - 1, i + h);
    const std::uint32_t* rl = r.data() + static_cast<std::size_t>(lo) * len;
    const std::uint32_t* gh = g.data() + static_cast<std::size_t>(hi) * len;
    std::uint32_t* o = out + i * stride;
    if (lo / w == hi / w) {
      // Window inside one block (only at the ends): g[hi] over the block start..hi covers it when
      // lo is the block's start, else take the direct maximum.
      if (lo % w == 0) {
        std::copy_n(gh, len, o);
      } else {
        std::copy_n(in + lo * stride, len, o);
        for (int k = lo + 1; k <= hi; ++k)
          for (int e = 0; e < len; ++e) o[e] = std::max(o[e], in[k * stride + e]);
      }
    } else {
      for (int e = 0; e < len; ++e) o[e] = std::max(rl[e], gh[e]);
    }
  }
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

std::vector<Candidate> local_maxima(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                                    const LocalMaximaParams& params) {
  check(map, reachable, params);
  const int nx = map.grid().nx, ny = map.grid().ny, np = map.pan_bins(), nt = map.tilt_bins(), no = np * nt;
  const int ho = std::min(params.window_orientation / 2, np);
  const int hxy = params.window_xy / 2;
  const auto& v = map.values();
  // Only the reachable cells' bounding box matters: values elsewhere count as 0 in every window.
  int x0 = nx, x1 = -1, y0 = ny, y1 = -1;
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix)
      if (is_reachable(reachable, static_cast<std::size_t>(iy) * nx + ix)) {
        x0 = std::min(x0, ix);
        x1 = std::max(x1, ix);
        y0 = std::min(y0, iy);
        y1 = std::max(y1, iy);
      }
  if (x1 < x0) return {};
  const int bw = x1 - x0 + 1, bh = y1 - y0 + 1;
  const std::size_t bcells = static_cast<std::size_t>(bw) * bh;
  thread_local std::vector<std::uint32_t> a, b, g, r;
  a.resize(bcells * no);
  b.resize(bcells * no);
  // 1. Per cell of the box, the maximum over the orientation window (tilt clamped, pan wrapped);
  //    0 where unreachable. Tilt first (shifted copies, vectorised over the whole vector), then pan.
  std::vector<std::uint32_t> t(static_cast<std::size_t>(no));
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      const std::size_t cell = static_cast<std::size_t>(by + y0) * nx + (bx + x0);
      std::uint32_t* ac = a.data() + (static_cast<std::size_t>(by) * bw + bx) * no;
      if (!is_reachable(reachable, cell)) {
        std::fill_n(ac, no, 0u);
        continue;
      }
      const std::uint32_t* vc = v.data() + cell * no;
      std::copy_n(vc, no, t.data());
      for (int dj = 1; dj <= ho; ++dj) {
        // t[o] = max(t[o], v[o - dj], v[o + dj]) within each pan bin's tilt vector
        for (int o = 0; o < no; ++o) {
          const int j = o % nt;
          std::uint32_t m = t[o];
          if (j >= dj) m = std::max(m, vc[o - dj]);
          if (j + dj < nt) m = std::max(m, vc[o + dj]);
          t[o] = m;
        }
      }
      std::copy_n(t.data(), no, ac);
      for (int dk = 1; dk <= ho; ++dk) {
        const int s = dk * nt;  // pan neighbours are whole tilt vectors apart, wrapping around
        for (int o = 0; o < no; ++o) {
          const std::uint32_t lo = t[(o - s + no) % no], hi = t[(o + s) % no];
          ac[o] = std::max(ac[o], std::max(lo, hi));
        }
      }
    }
  // 2. Along x, each row of the box; 3. along y, each column.
  for (int by = 0; by < bh; ++by) {
    const std::size_t row = static_cast<std::size_t>(by) * bw * no;
    running_max(a.data() + row, b.data() + row, bw, no, no, hxy, g, r);
  }
  for (int bx = 0; bx < bw; ++bx) {
    const std::size_t col = static_cast<std::size_t>(bx) * no;
    running_max(b.data() + col, a.data() + col, bh, static_cast<std::size_t>(bw) * no, no, hxy, g, r);
  }
  // 4. Survivors: reachable, > 0 and equal to their window's maximum.
  std::vector<std::size_t> survivors;
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      const std::size_t cell = static_cast<std::size_t>(by + y0) * nx + (bx + x0);
      if (!is_reachable(reachable, cell)) continue;
      const std::uint32_t* vc = v.data() + cell * no;
      const std::uint32_t* mc = a.data() + (static_cast<std::size_t>(by) * bw + bx) * no;
      for (int o = 0; o < no; ++o)
        if (vc[o] != 0 && vc[o] == mc[o]) survivors.push_back(cell * no + o);
    }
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
