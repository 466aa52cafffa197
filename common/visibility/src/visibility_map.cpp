// The visibility map: discretisation, per-layer stamps, row-wise difference arrays (see the header).
#include "vsearch/visibility/visibility_map.hpp"

#include "clones.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <tuple>

namespace vsearch::visibility {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kTreeMaxVal = 32768;  // OctoMap's key of coordinate 0 (16-bit keys)

std::string num(double v) { return std::to_string(v); }

// v sized n and zero. Its memory is reused while it holds n and n is at least half of it; a new
// buffer is asked for in huge pages (MADV_HUGEPAGE) before its first touch: the service's grid of
// 18.6 million configurations (74 MB) took 150 ms to fault in 4 KB pages, 6 ms in 2 MB ones.
void zero_values(std::vector<std::uint32_t>& v, std::size_t n) {
  if (v.capacity() >= n && 2 * n >= v.capacity()) {
    v.assign(n, 0u);
    return;
  }
  std::vector<std::uint32_t>().swap(v);
  v.reserve(n);
#ifdef __linux__
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  std::uintptr_t b = reinterpret_cast<std::uintptr_t>(v.data());
  std::uintptr_t e = b + n * sizeof(std::uint32_t);
  b = (b + kHuge - 1) & ~(kHuge - 1);
  e &= ~(kHuge - 1);
  if (e > b) madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);  // a hint: fine if refused
#endif
  v.assign(n, 0u);
}
}  // namespace

int VisibilityParams::pan_bins() const {
  return n_pan > 0 ? n_pan : std::max(1, static_cast<int>(std::lround(2 * kPi / (hfov / 2))));
}
int VisibilityParams::tilt_bins() const {
  return n_tilt > 0 ? n_tilt : std::max(1, static_cast<int>(std::lround(kPi / (vfov / 2))));
}
double VisibilityParams::pan_width() const { return 2 * kPi / pan_bins(); }
double VisibilityParams::tilt_width() const { return kPi / tilt_bins(); }
double VisibilityParams::pan_center(int k) const { return k * pan_width(); }
double VisibilityParams::tilt_center(int j) const { return -kPi / 2 + (j + 0.5) * tilt_width(); }

void VisibilityParams::validate() const {
  auto bad = [](const std::string& what, double v, const std::string& rule) {
    throw std::invalid_argument("visibility: " + what + " = " + num(v) + " " + rule);
  };
  if (!std::isfinite(rmin) || rmin < 0) bad("rmin", rmin, "must be >= 0");
  if (!std::isfinite(rmax) || rmax <= rmin) bad("rmax", rmax, "must be > rmin (" + num(rmin) + ")");
  if (rmax > 50) bad("rmax", rmax, "must be <= 50 metres");
  if (!std::isfinite(hfov) || hfov <= 0 || hfov > kPi) bad("hfov", hfov, "must be in (0, pi] radians");
  if (!std::isfinite(vfov) || vfov <= 0 || vfov > kPi) bad("vfov", vfov, "must be in (0, pi] radians");
  if (n_pan < 0 || n_pan > 360) bad("n_pan", n_pan, "must be in 0..360 (0: from hfov)");
  if (n_tilt < 0 || n_tilt > 180) bad("n_tilt", n_tilt, "must be in 0..180 (0: from vfov)");
  if (!std::isfinite(z_head)) bad("z_head", z_head, "must be finite");
}

ConfigGrid ConfigGrid::covering(double resolution, double x0, double y0, double x1, double y1) {
  if (!(resolution > 0) || !std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1) ||
      x1 < x0 || y1 < y0)
    throw std::invalid_argument("visibility: grid bounds [" + num(x0) + ", " + num(x1) + "] x [" + num(y0) + ", " +
                                num(y1) + "] at resolution " + num(resolution) + " are not a box");
  ConfigGrid g;
  g.resolution = resolution;
  // Column key k has its centre at (k - 32768 + 0.5) res: the first centre >= x0.
  g.key_x0 = static_cast<int>(std::ceil(x0 / resolution - 0.5)) + kTreeMaxVal;
  g.key_y0 = static_cast<int>(std::ceil(y0 / resolution - 0.5)) + kTreeMaxVal;
  const int kx1 = static_cast<int>(std::floor(x1 / resolution - 0.5)) + kTreeMaxVal;
  const int ky1 = static_cast<int>(std::floor(y1 / resolution - 0.5)) + kTreeMaxVal;
  g.nx = std::max(0, kx1 - g.key_x0 + 1);
  g.ny = std::max(0, ky1 - g.key_y0 + 1);
  return g;
}

double ConfigGrid::x_of(int ix) const { return (key_x0 + ix - kTreeMaxVal + 0.5) * resolution; }
double ConfigGrid::y_of(int iy) const { return (key_y0 + iy - kTreeMaxVal + 0.5) * resolution; }

bool ConfigGrid::cell_of(double x, double y, int& ix, int& iy) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return false;
  const double inv = 1.0 / resolution;  // OctoMap's coordToKey
  ix = static_cast<int>(std::floor(x * inv)) + kTreeMaxVal - key_x0;
  iy = static_cast<int>(std::floor(y * inv)) + kTreeMaxVal - key_y0;
  return ix >= 0 && iy >= 0 && ix < nx && iy < ny;
}

bool ConfigGrid::operator==(const ConfigGrid& o) const {
  return resolution == o.resolution && key_x0 == o.key_x0 && key_y0 == o.key_y0 && nx == o.nx && ny == o.ny;
}

VisibilityMap::VisibilityMap(const VisibilityParams& params, const ConfigGrid& grid) : params_(params), grid_(grid) {
  params_.validate();
  if (!(grid.resolution > 0) || grid.nx < 0 || grid.ny < 0 || grid.nx > 20000 || grid.ny > 20000)
    throw std::invalid_argument("visibility: grid " + std::to_string(grid.nx) + " x " + std::to_string(grid.ny) +
                                " at resolution " + num(grid.resolution) + " is not usable");
  n_pan_ = params_.pan_bins();
  n_tilt_ = params_.tilt_bins();
  n_elem_ = n_pan_ * (n_tilt_ + 1);
  reach_ = static_cast<int>(std::ceil(params_.rmax / grid_.resolution)) + 1;
  if (reach_ > 32000) throw std::invalid_argument("visibility: rmax / resolution is too large");
  rmin2_ = params_.rmin * params_.rmin;
  rmax2_ = params_.rmax * params_.rmax;
  wp_ = params_.pan_width();
  wt_ = params_.tilt_width();
  tilt0_ = params_.tilt_center(0);
  stamps_.resize(1 << 16);
  stamp_built_.assign(1 << 16, false);
  zero_values(values_, configurations());
  pad_ = 2 * reach_ + 2;
  set_threads(0);
}

void VisibilityMap::set_grid(const ConfigGrid& grid) {
  if (grid.resolution != grid_.resolution || grid.nx < 0 || grid.ny < 0 || grid.nx > 20000 || grid.ny > 20000)
    throw std::invalid_argument("visibility: set_grid to " + std::to_string(grid.nx) + " x " + std::to_string(grid.ny) +
                                " at resolution " + num(grid.resolution) + " from resolution " + num(grid_.resolution));
  grid_ = grid;
  zero_values(values_, configurations());
  for (auto& b : rows_) {
    b.row.assign(static_cast<std::size_t>(grid_.nx + 2 * pad_) * n_elem_, 0);
    b.row2.assign(b.row.size(), 0);
  }
}

void VisibilityMap::set_threads(int threads) {
  if (threads < 0 || threads > kMaxThreads)
    throw std::invalid_argument("visibility: threads = " + std::to_string(threads) + " must be in 0.." +
                                std::to_string(kMaxThreads) + " (0: the machine's cores)");
  if (threads == 0)
    threads = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, kDefaultThreads);
  threads_ = threads;
  rows_.resize(static_cast<std::size_t>(threads));
  for (auto& b : rows_)
    if (b.row.size() != static_cast<std::size_t>(grid_.nx + 2 * pad_) * n_elem_) {
      b.row.assign(static_cast<std::size_t>(grid_.nx + 2 * pad_) * n_elem_, 0);
      b.row2.assign(b.row.size(), 0);
    }
}

double VisibilityMap::dz_of(int key_z) const {
  return (key_z - kTreeMaxVal + 0.5) * grid_.resolution - params_.z_head;
}

int VisibilityMap::elementary_cell(int dx, int dy, double dz) const {
  const double x = dx * grid_.resolution, y = dy * grid_.resolution;
  const double h2 = x * x + y * y;
  const double d2 = h2 + dz * dz;
  if (d2 < rmin2_ || d2 > rmax2_) return -1;
  double az = std::atan2(y, x);
  if (az < 0) az += 2 * kPi;
  int a = static_cast<int>(std::floor(az / wp_));
  if (a >= n_pan_) a -= n_pan_;
  if (a < 0) a = 0;
  const double el = std::atan2(dz, std::sqrt(h2));
  int b = static_cast<int>(std::floor((el - tilt0_) / wt_)) + 1;
  b = std::clamp(b, 0, n_tilt_);
  return a * (n_tilt_ + 1) + b;
}

namespace {

// One cell of a row: the prefix sums along x (second order when acc2, then first order) give the
// cell's elementary counts acc; its visibilities are the 2 x 2 elementary neighbours, added to o.
// The difference cells it reads are zeroed for the next row. T: the rows' cells, 32 bits or 16
// (sums modulo 2^16: exact where every count fits, read as signed for an update's changes).
template <typename T, bool kSigned>
inline __attribute__((always_inline)) void fold_cell_body(T* acc, T* acc2, T* c1, T* c2, std::int32_t* pair,
                                                          std::uint32_t* o, int ne, int np, int nt) {
  T any = 0;
  if (acc2) {
    for (int e = 0; e < ne; ++e) {
      acc2[e] = static_cast<T>(acc2[e] + c2[e]);
      acc[e] = static_cast<T>(acc[e] + c1[e] + acc2[e]);
      c1[e] = 0;
      c2[e] = 0;
      any |= acc[e];
    }
  } else {
    for (int e = 0; e < ne; ++e) {
      acc[e] = static_cast<T>(acc[e] + c1[e]);
      c1[e] = 0;
      any |= acc[e];
    }
  }
  if (any == 0) return;  // nothing changes here
  auto wide = [](T v) {
    if constexpr (kSigned && sizeof(T) == 2)
      return static_cast<std::int32_t>(static_cast<std::int16_t>(v));
    else
      return static_cast<std::int32_t>(v);
  };
  // pairs over tilt, flat: pair[a (nt + 1) + j] = E[a][j] + E[a][j + 1] (j = nt unused)
  for (int e = 0; e + 1 < ne; ++e) pair[e] = wide(acc[e]) + wide(acc[e + 1]);
  const int nt1 = nt + 1;
  for (int k = 0; k < np; ++k) {
    const std::int32_t* lo = pair + (k == 0 ? np - 1 : k - 1) * nt1;
    const std::int32_t* hi = pair + k * nt1;
    std::uint32_t* ok = o + k * nt;
    for (int j = 0; j < nt; ++j) ok[j] += static_cast<std::uint32_t>(lo[j] + hi[j]);
  }
}
VSEARCH_CLONES void fold_cell(std::int32_t* acc, std::int32_t* acc2, std::int32_t* c1, std::int32_t* c2,
                              std::int32_t* pair, std::uint32_t* o, int ne, int np, int nt) {
  fold_cell_body<std::int32_t, true>(acc, acc2, c1, c2, pair, o, ne, np, nt);
}
VSEARCH_CLONES void fold_cell_u16(std::uint16_t* acc, std::uint16_t* acc2, std::uint16_t* c1,
                                  std::uint16_t* c2, std::int32_t* pair, std::uint32_t* o, int ne, int np,
                                  int nt) {
  fold_cell_body<std::uint16_t, false>(acc, acc2, c1, c2, pair, o, ne, np, nt);
}
VSEARCH_CLONES void fold_cell_s16(std::uint16_t* acc, std::uint16_t* acc2, std::uint16_t* c1,
                                  std::uint16_t* c2, std::int32_t* pair, std::uint32_t* o, int ne, int np,
                                  int nt) {
  fold_cell_body<std::uint16_t, true>(acc, acc2, c1, c2, pair, o, ne, np, nt);
}

}  // namespace

const VisibilityMap::Stamp& VisibilityMap::stamp(int key_z) {
  const int kz = key_z & 0xffff;
  Stamp& s = stamps_[kz];
  if (stamp_built_[kz]) return s;
  const double dz = dz_of(kz);
  s.row_begin.assign(2 * reach_ + 2, 0);
  for (int dy = -reach_; dy <= reach_; ++dy) {
    s.row_begin[dy + reach_] = static_cast<std::uint32_t>(s.runs.size());
    int open = -1, start = 0;
    for (int dx = -reach_; dx <= reach_ + 1; ++dx) {
      const int e = dx <= reach_ ? elementary_cell(-dx, -dy, dz) : -1;  // cell - voxel = (dx, dy)
      if (e == open) continue;
      if (open >= 0) s.runs.push_back({start * n_elem_ + open, dx * n_elem_ + open});
      open = e;
      start = dx;
    }
  }
  s.row_begin[2 * reach_ + 1] = static_cast<std::uint32_t>(s.runs.size());
  stamp_built_[kz] = true;
  return s;
}

void VisibilityMap::clear() { std::fill(values_.begin(), values_.end(), 0u); }

void VisibilityMap::compute(const std::vector<VoxelKey>& boundary) { accumulate(boundary, {}, true); }

void VisibilityMap::update(const std::vector<VoxelKey>& added, const std::vector<VoxelKey>& removed) {
  accumulate(added, removed, false);
}

void VisibilityMap::accumulate(const std::vector<VoxelKey>& added, const std::vector<VoxelKey>& removed,
                               bool fresh) {
  const int nx = grid_.nx, ny = grid_.ny, ne = n_elem_, no = orientations();
  if (nx == 0 || ny == 0) {
    if (fresh) clear();
    return;
  }
  // Voxels in x-runs: consecutive columns of one row and layer with the same sign. A run of
  // len voxels adds each stamp run as a trapezoid: four writes to a second-order difference row,
  // whatever len is. Voxels farther than reach from every cell contribute nothing.
  struct Item {
    int cx, cy, len;
    const Stamp* stamp;
    int sign;
  };
  std::vector<Item> items;
  {
    // Sorted by (cy, sign, z, cx), packed into one integer (cy and cx offset by reach, 20 bits
    // each: grids are far narrower than 2^20 cells; z the key's 16 bits; the sign's bit: removed
    // first).
    std::vector<std::uint64_t> keys;
    keys.reserve(added.size() + removed.size());
    for (int sign : {1, -1})
      for (const VoxelKey& v : sign > 0 ? added : removed) {
        const int cx = v.x - grid_.key_x0, cy = v.y - grid_.key_y0;
        if (cy < -reach_ || cy >= ny + reach_ || cx < -reach_ || cx >= nx + reach_) continue;
        keys.push_back(
            (static_cast<std::uint64_t>(cy + reach_) << 40) | (static_cast<std::uint64_t>(sign > 0) << 36) |
            (static_cast<std::uint64_t>(v.z & 0xffff) << 20) | static_cast<std::uint64_t>(cx + reach_));
      }
    std::sort(keys.begin(), keys.end());
    auto cy_of = [&](std::uint64_t k) { return static_cast<int>(k >> 40) - reach_; };
    auto cx_of = [&](std::uint64_t k) { return static_cast<int>(k & 0xfffff) - reach_; };
    for (std::size_t i = 0; i < keys.size();) {
      std::size_t j = i + 1;  // the same row, sign and layer, consecutive columns
      while (j < keys.size() && (keys[j] >> 20) == (keys[i] >> 20) && keys[j] == keys[j - 1] + 1) ++j;
      items.push_back({cx_of(keys[i]), cy_of(keys[i]), static_cast<int>(j - i),
                       &stamp(static_cast<int>((keys[i] >> 20) & 0xffff)), (keys[i] >> 36) & 1 ? 1 : -1});
      i = j;
    }
  }
  if (items.empty()) {
    if (fresh) clear();
    return;
  }

  // Rows are independent given the items: each worker folds rows iy = t, t + T, ... into its own
  // difference rows (left zeroed for the next row) and writes only those rows of values_.
  const int threads = std::max(1, std::min({threads_, ny, static_cast<int>(rows_.size())}));
  // The rows' cells: 16 bits where every count of this call fits (a full compute's counts are
  // at most the voxels, an update's changes at most its added or its removed ones), else 32.
  std::size_t plus = 0, minus = 0;
  for (const Item& it : items) (it.sign > 0 ? plus : minus) += static_cast<std::size_t>(it.len);
  const int width = fresh ? (plus <= 65535 ? 16 : 32) : (std::max(plus, minus) <= 32767 ? 16 : 32);
  const std::size_t row_cells = static_cast<std::size_t>(grid_.nx + 2 * pad_) * n_elem_;
  auto fold_rows = [&](int t, auto cell_type) {
    using T = decltype(cell_type);
    RowBuffer& buf = rows_[static_cast<std::size_t>(t)];
    T* row_data;
    T* row2_data;
    if constexpr (sizeof(T) == 2) {
      if (buf.row16.size() != row_cells) {
        buf.row16.assign(row_cells, 0);
        buf.row16b.assign(row_cells, 0);
      }
      row_data = buf.row16.data();
      row2_data = buf.row16b.data();
    } else {
      row_data = buf.row.data();
      row2_data = buf.row2.data();
    }
    std::vector<T> pair1(static_cast<std::size_t>(ne)), pair2(pair1.size());
    std::vector<std::int32_t> pair(static_cast<std::size_t>(ne));
    T* const row0 = row_data + static_cast<std::size_t>(pad_) * ne;  // column 0
    T* const row2 = row2_data + static_cast<std::size_t>(pad_) * ne;
    std::size_t first = 0;  // first item with cy >= iy - reach
    if (fresh)              // this worker's rows start from zero
      for (int iy = t; iy < ny; iy += threads)
        std::fill_n(values_.data() + static_cast<std::size_t>(iy) * nx * no,
                    static_cast<std::size_t>(nx) * no, 0u);
    for (int iy = t; iy < ny; iy += threads) {
      while (first < items.size() && items[first].cy < iy - reach_) ++first;
      if (first == items.size()) break;
      if (items[first].cy > iy + reach_) continue;
      // Every voxel's runs land in [cx - reach, cx + reach + 1] (the buffer has room on both sides);
      // writes right of the grid are never read, writes left of it are folded into column 0.
      int xmin = nx, xmax = -1, left = 0, xmax2 = -1, left2 = 0;
      for (std::size_t i = first; i < items.size() && items[i].cy <= iy + reach_; ++i) {
        const Item& it = items[i];
        const Stamp& s = *it.stamp;
        const int dy = iy - it.cy;
        const Run* r = s.runs.data() + s.row_begin[dy + reach_];
        const Run* end = s.runs.data() + s.row_begin[dy + reach_ + 1];
        if (r == end) continue;
        const int sign = it.sign;
        if (it.len == 1) {
          T* base = row0 + static_cast<std::ptrdiff_t>(it.cx) * ne;
          for (; r != end; ++r) {
            base[r->first] = static_cast<T>(base[r->first] + sign);
            base[r->past] = static_cast<T>(base[r->past] - sign);
          }
          left = std::max(left, reach_ - it.cx);
        } else {
          T* base = row2 + static_cast<std::ptrdiff_t>(it.cx) * ne;
          T* shifted = base + static_cast<std::ptrdiff_t>(it.len) * ne;
          for (; r != end; ++r) {
            base[r->first] = static_cast<T>(base[r->first] + sign);
            shifted[r->first] = static_cast<T>(shifted[r->first] - sign);
            base[r->past] = static_cast<T>(base[r->past] - sign);
            shifted[r->past] = static_cast<T>(shifted[r->past] + sign);
          }
          left2 = std::max(left2, reach_ - it.cx);
          xmax2 = std::max(xmax2, std::min(nx - 1, it.cx + it.len + reach_ + 1));
        }
        xmin = std::min(xmin, std::max(0, it.cx - reach_));
        xmax = std::max(xmax, std::min(nx - 1, it.cx + it.len + reach_));
      }
      if (xmax < xmin) continue;
      // Fold the writes left of column 0 into it (second-order ones after their first prefix sum).
      T* acc2 = pair2.data();  // running first prefix of the second-order row
      const bool runs = xmax2 >= 0;
      if (runs) {
        left = std::max(left, left2);
        std::fill(pair2.begin(), pair2.end(), 0);
        for (int x = -left2; x < 0; ++x) {
          T* c2 = row2 + static_cast<std::ptrdiff_t>(x) * ne;
          T* c1 = row0 + static_cast<std::ptrdiff_t>(x) * ne;
          for (int e = 0; e < ne; ++e) {
            acc2[e] = static_cast<T>(acc2[e] + c2[e]);
            c1[e] = static_cast<T>(c1[e] + acc2[e]);
            c2[e] = 0;
          }
        }
      }
      for (int x = -left; x < 0; ++x) {
        T* c = row0 + static_cast<std::ptrdiff_t>(x) * ne;
        for (int e = 0; e < ne; ++e) {
          row0[e] = static_cast<T>(row0[e] + c[e]);
          c[e] = 0;
        }
      }
      // One pass along x: prefix sums (second order, then first), and each cell's visibilities as
      // its 2 x 2 elementary neighbours.
      T* acc = pair1.data();
      std::fill(pair1.begin(), pair1.end(), T{0});
      std::uint32_t* out = values_.data() + (static_cast<std::size_t>(iy) * nx) * no;
      const int nt = n_tilt_;
      for (int x = xmin; x <= xmax; ++x) {
        T* a2 = runs && x <= xmax2 ? acc2 : nullptr;
        T* c1 = row0 + static_cast<std::ptrdiff_t>(x) * ne;
        T* c2 = row2 + static_cast<std::ptrdiff_t>(x) * ne;
        std::uint32_t* o = out + static_cast<std::size_t>(x) * no;
        if constexpr (sizeof(T) == 4)
          fold_cell(acc, a2, c1, c2, pair.data(), o, ne, n_pan_, nt);
        else if (fresh)
          fold_cell_u16(acc, a2, c1, c2, pair.data(), o, ne, n_pan_, nt);
        else
          fold_cell_s16(acc, a2, c1, c2, pair.data(), o, ne, n_pan_, nt);
      }
      // fold_cell zeroed [xmin, xmax]; what is left: second-order writes past xmax2 and writes right of the
      // grid.
      if (runs)
        std::fill(row2 + static_cast<std::ptrdiff_t>(xmax2 + 1) * ne,
                  row2 + static_cast<std::ptrdiff_t>(nx + pad_) * ne, T{0});
      if (xmax == nx - 1)
        std::fill(row0 + static_cast<std::ptrdiff_t>(nx) * ne,
                  row0 + static_cast<std::ptrdiff_t>(nx + pad_) * ne, T{0});
    }
  };
  auto fold = [&](int t) {
    if (width == 16)
      fold_rows(t, std::uint16_t{0});
    else
      fold_rows(t, std::int32_t{0});
  };
  if (threads == 1) {
    fold(0);
    return;
  }
  std::vector<std::thread> workers;
  for (int t = 1; t < threads; ++t) workers.emplace_back(fold, t);
  fold(0);
  for (auto& w : workers) w.join();
}

namespace {
// Adds one voxel seen in elementary cell e to the 2 x 2 configurations around it.
void add_elementary(std::uint32_t* cell, int e, int n_pan, int n_tilt) {
  const int a = e / (n_tilt + 1), b = e % (n_tilt + 1);
  for (int k : {a, (a + 1) % n_pan})
    for (int j : {b - 1, b})
      if (j >= 0 && j < n_tilt) ++cell[k * n_tilt + j];
}
}  // namespace

std::vector<std::uint32_t> brute_force_visibility(const VisibilityParams& params, const ConfigGrid& grid,
                                                  const std::vector<VoxelKey>& boundary) {
  VisibilityMap shape(params, grid);  // the discretisation rule
  const int no = shape.orientations();
  std::vector<std::uint32_t> v(shape.configurations(), 0);
  for (int iy = 0; iy < grid.ny; ++iy)
    for (int ix = 0; ix < grid.nx; ++ix) {
      std::uint32_t* cell = v.data() + (static_cast<std::size_t>(iy) * grid.nx + ix) * no;
      for (const VoxelKey& b : boundary) {
        const int e = shape.elementary_cell(b.x - (grid.key_x0 + ix), b.y - (grid.key_y0 + iy), shape.dz_of(b.z));
        if (e >= 0) add_elementary(cell, e, shape.pan_bins(), shape.tilt_bins());
      }
    }
  return v;
}

std::vector<std::uint32_t> per_sphere_visibility(const VisibilityParams& params, const ConfigGrid& grid,
                                                 const std::vector<VoxelKey>& boundary) {
  VisibilityMap shape(params, grid);
  const int no = shape.orientations();
  const int reach = static_cast<int>(std::ceil(params.rmax / grid.resolution)) + 1;
  std::vector<std::uint32_t> v(shape.configurations(), 0);
  for (const VoxelKey& b : boundary) {
    const double dz = shape.dz_of(b.z);
    const int cx = b.x - grid.key_x0, cy = b.y - grid.key_y0;
    for (int iy = std::max(0, cy - reach); iy <= std::min(grid.ny - 1, cy + reach); ++iy)
      for (int ix = std::max(0, cx - reach); ix <= std::min(grid.nx - 1, cx + reach); ++ix) {
        const int e = shape.elementary_cell(cx - ix, cy - iy, dz);
        if (e >= 0)
          add_elementary(v.data() + (static_cast<std::size_t>(iy) * grid.nx + ix) * no, e, shape.pan_bins(),
                         shape.tilt_bins());
      }
  }
  return v;
}

}  // namespace vsearch::visibility
