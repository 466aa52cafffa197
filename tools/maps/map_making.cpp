// vsearch_map_making (see map_making.hpp): the map variants re-insert every voxel of the input,
// expanded to the finest resolution, into a new tree (free voxels first, then occupied ones, so
// that occupied wins where two land in one voxel), and the outdoor map is written column by
// column with periodic pruning so that a 200 x 200 m map at 0.2 m stays small in memory.
#include "map_making.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

namespace vsearch::maps {

namespace {

using octomap::OcTree;
using octomap::OcTreeKey;

constexpr double kPi = 3.14159265358979323846;
const char* const kBinaryHeader = "# Octomap OcTree binary file";

// OctoMap (Debian's build keeps its debug output) writes progress and error lines to stderr, with
// std::cerr and fprintf alike; file descriptor 2 goes to /dev/null while it reads or writes.
struct StderrSilencer {
  int saved = -1;
  StderrSilencer() {
    std::fflush(stderr);
    std::cerr.flush();
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd < 0) return;
    saved = ::dup(2);
    if (saved >= 0) ::dup2(null_fd, 2);
    ::close(null_fd);
  }
  ~StderrSilencer() {
    if (saved < 0) return;
    std::fflush(stderr);
    std::cerr.flush();
    ::dup2(saved, 2);
    ::close(saved);
  }
  StderrSilencer(const StderrSilencer&) = delete;
  StderrSilencer& operator=(const StderrSilencer&) = delete;
};

std::string fmt(const char* format, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, a);
  return buf;
}

int voxels_per_side(const OcTree& tree, unsigned depth) { return 1 << (tree.getTreeDepth() - depth); }

double lowest_occupied_z(const OcTree& tree) {
  double z = std::numeric_limits<double>::infinity();
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it)
    if (tree.isNodeOccupied(*it)) z = std::min(z, it.getZ() - it.getSize() / 2 + res / 2);
  return z;
}

// A new tree holding every finest voxel of `in` at target(key) (a voxel whose target returns false
// is dropped). Counts the voxels read and the ones dropped.
template <typename Target>
MapPtr remap(const OcTree& in, Target target, std::uint64_t* read = nullptr, std::uint64_t* dropped = nullptr) {
  MapPtr out = new_map(in.getResolution());
  const float occ = out->getClampingThresMaxLog(), fre = out->getClampingThresMinLog();
  std::uint64_t n_read = 0, n_dropped = 0, since_prune = 0;
  for (const bool occupied : {false, true}) {
    for (auto it = in.begin_leafs(); it != in.end_leafs(); ++it) {
      if (in.isNodeOccupied(*it) != occupied) continue;
      const OcTreeKey base = it.getIndexKey();
      const int n = voxels_per_side(in, it.getDepth());
      for (int dz = 0; dz < n; ++dz)
        for (int dy = 0; dy < n; ++dy)
          for (int dx = 0; dx < n; ++dx) {
            const OcTreeKey src(static_cast<octomap::key_type>(base[0] + dx), static_cast<octomap::key_type>(base[1] + dy),
                                static_cast<octomap::key_type>(base[2] + dz));
            OcTreeKey dst;
            ++n_read;
            if (!target(src, dst)) {
              ++n_dropped;
              continue;
            }
            out->setNodeValue(dst, occupied ? occ : fre, true);
          }
      since_prune += static_cast<std::uint64_t>(n) * n * n;
      if (since_prune > (4u << 20)) {  // keep the unpruned part small
        out->prune();
        since_prune = 0;
      }
    }
  }
  out->updateInnerOccupancy();
  out->prune();
  if (read) *read = n_read;
  if (dropped) *dropped = n_dropped;
  return out;
}

bool add_key(int k, int delta, octomap::key_type& out) {
  const int v = k + delta;
  if (v < 0 || v > 0xFFFF) return false;
  out = static_cast<octomap::key_type>(v);
  return true;
}

std::string dropped_note(std::uint64_t dropped) {
  return dropped == 0 ? std::string() : "; " + std::to_string(dropped) + " voxels fell outside the key range and were dropped";
}

}  // namespace

void MapDeleter::operator()(octomap::OcTree* tree) const { delete tree; }

MapPtr new_map(double resolution) {
  if (!(resolution > 0) || !std::isfinite(resolution)) throw MapError("resolution " + fmt("%g", resolution) + " must be > 0");
  return MapPtr(new OcTree(resolution));
}

MapPtr make_bad(const std::string& kind, double resolution) {
  MapPtr t = new_map(resolution);
  const double r = resolution;
  if (kind == "no-floor") {  // a scan of free space only: nothing to stand on
    for (double x = r / 2; x < 4.0; x += r)
      for (double y = r / 2; y < 4.0; y += r)
        for (double z = r / 2; z < 2.0; z += r) t->updateNode(octomap::point3d(x, y, z), false);
  } else if (kind == "no-free") {  // a solid block filling its bounds: no room for a body
    for (double x = r / 2; x < 4.0; x += r)
      for (double y = r / 2; y < 4.0; y += r)
        for (double z = r / 2; z < 2.0; z += r) t->updateNode(octomap::point3d(x, y, z), true);
  } else if (kind == "huge") {  // two patches of floor 4 km apart: bounds no grid can hold at this resolution
    for (double c : {-2000.0, 2000.0})
      for (double x = c; x < c + 2.0; x += r)
        for (double y = c; y < c + 2.0; y += r) t->updateNode(octomap::point3d(x, y, -r / 2), true);
  } else {
    throw MapError("unknown kind '" + kind + "' (no-floor, no-free, huge)");
  }
  t->updateInnerOccupancy();
  return t;
}

MapPtr read_map(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw MapError(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapError(path + ": cannot be opened");
  std::string first;
  std::getline(in, first);
  if (first.rfind(kBinaryHeader, 0) != 0) throw MapError(path + ": not an OctoMap binary tree (.bt): no '" + kBinaryHeader + "' line");
  in.clear();
  in.seekg(0);
  MapPtr tree = new_map(0.1);
  bool ok = false;
  {
    StderrSilencer quiet;
    ok = tree->readBinary(in);
  }
  if (!ok || !(tree->getResolution() > 0)) throw MapError(path + ": not a readable OctoMap binary tree (.bt)");
  return tree;
}

void write_map(octomap::OcTree& tree, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw MapError(path + ": cannot be written");
  bool ok = false;
  {
    StderrSilencer quiet;
    ok = tree.writeBinary(out);
  }
  out.flush();
  if (!ok || !out) throw MapError(path + ": writing failed");
}

MapInfo map_info(const octomap::OcTree& tree, double bin) {
  MapInfo info;
  info.resolution = tree.getResolution();
  info.bin = bin;
  info.leaves = tree.getNumLeafNodes();
  if (tree.size() > 0) {
    tree.getMetricMin(info.min[0], info.min[1], info.min[2]);
    tree.getMetricMax(info.max[0], info.max[1], info.max[2]);
  }
  const double res = info.resolution;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::vector<std::uint64_t> bins;
  int bin0 = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const int n = voxels_per_side(tree, it.getDepth());
    const std::uint64_t layer = static_cast<std::uint64_t>(n) * n;
    if (!tree.isNodeOccupied(*it)) {
      info.free += layer * n;
      continue;
    }
    info.occupied += layer * n;
    const double z_first = it.getZ() - it.getSize() / 2 + res / 2;
    lo = std::min(lo, z_first);
    hi = std::max(hi, z_first + (n - 1) * res);
    for (int j = 0; j < n; ++j) {
      const int b = static_cast<int>(std::floor((z_first + j * res) / bin + 1e-9));  // centres on an edge: the bin above
      if (bins.empty()) bin0 = b;
      if (b < bin0) {
        bins.insert(bins.begin(), static_cast<std::size_t>(bin0 - b), 0);
        bin0 = b;
      }
      if (b - bin0 >= static_cast<int>(bins.size())) bins.resize(static_cast<std::size_t>(b - bin0 + 1), 0);
      bins[static_cast<std::size_t>(b - bin0)] += layer;
    }
  }
  info.min_occupied_z = info.occupied ? lo : std::nan("");
  info.max_occupied_z = info.occupied ? hi : std::nan("");
  for (std::size_t i = 0; i < bins.size(); ++i) info.z_histogram.emplace_back(bin0 + static_cast<int>(i), bins[i]);
  return info;
}

std::string summary_line(const MapInfo& m) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%llu occupied, %llu free voxels (%zu leaves) at %g m; bounds [%.2f, %.2f] x [%.2f, %.2f] x [%.2f, %.2f] m; "
                "occupied z %.3f .. %.3f m",
                static_cast<unsigned long long>(m.occupied), static_cast<unsigned long long>(m.free), m.leaves,
                m.resolution, m.min[0], m.max[0], m.min[1], m.max[1], m.min[2], m.max[2], m.min_occupied_z,
                m.max_occupied_z);
  return buf;
}

std::string info_text(const MapInfo& m) {
  std::ostringstream s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "resolution  %g m\n", m.resolution);
  s << buf;
  std::snprintf(buf, sizeof buf, "bounds      x [%.3f, %.3f]  y [%.3f, %.3f]  z [%.3f, %.3f] m\n", m.min[0], m.max[0],
                m.min[1], m.max[1], m.min[2], m.max[2]);
  s << buf;
  std::snprintf(buf, sizeof buf, "leaves      %zu\n", m.leaves);
  s << buf;
  std::snprintf(buf, sizeof buf, "voxels      %llu occupied, %llu free (at the finest resolution)\n",
                static_cast<unsigned long long>(m.occupied), static_cast<unsigned long long>(m.free));
  s << buf;
  std::snprintf(buf, sizeof buf, "occupied z  %.3f .. %.3f m (voxel centres)\n", m.min_occupied_z, m.max_occupied_z);
  s << buf;
  s << "occupied voxel centres per height (" << m.bin << " m bins):\n";
  std::uint64_t peak = 1;
  for (const auto& [i, n] : m.z_histogram) peak = std::max(peak, n);
  for (const auto& [i, n] : m.z_histogram) {
    std::snprintf(buf, sizeof buf, "  %7.2f .. %7.2f  %10llu  ", i * m.bin, (i + 1) * m.bin, static_cast<unsigned long long>(n));
    s << buf << std::string(static_cast<std::size_t>(40.0 * static_cast<double>(n) / static_cast<double>(peak) + 0.5), '#')
      << "\n";
  }
  return s.str();
}

MapPtr shift_z(const octomap::OcTree& tree, double dz, std::string* what) {
  const double res = tree.getResolution();
  const long steps = std::lround(dz / res);
  if (std::abs(steps) > 0xFFFF) throw MapError("--shift-z " + fmt("%g", dz) + " m is beyond the map's key range");
  std::uint64_t dropped = 0;
  MapPtr out = remap(
      tree,
      [&](const OcTreeKey& k, OcTreeKey& d) {
        d = k;
        return add_key(k[2], static_cast<int>(steps), d[2]);
      },
      nullptr, &dropped);
  if (what) *what = "shifted z by " + fmt("%.3f", steps * res) + " m (" + std::to_string(steps) + " voxels)" + dropped_note(dropped);
  return out;
}

std::pair<double, double> xy_centre(const octomap::OcTree& tree) {
  if (tree.size() == 0) return {0, 0};
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  return {(x0 + x1) / 2, (y0 + y1) / 2};
}

MapPtr tilt_about_y(const octomap::OcTree& tree, double degrees, std::string* what) {
  double x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
  if (tree.size() > 0) {
    tree.getMetricMin(x0, y0, z0);
    tree.getMetricMax(x1, y1, z1);
  }
  const double cx = (x0 + x1) / 2, cz = (z0 + z1) / 2;
  const double c = std::cos(degrees * kPi / 180), s = std::sin(degrees * kPi / 180);
  std::uint64_t read = 0, dropped = 0;
  MapPtr out = remap(
      tree,
      [&](const OcTreeKey& k, OcTreeKey& d) {
        const double x = tree.keyToCoord(k[0]) - cx, z = tree.keyToCoord(k[2]) - cz;
        return tree.coordToKeyChecked(cx + c * x + s * z, tree.keyToCoord(k[1]), cz - s * x + c * z, d);
      },
      &read, &dropped);
  if (what) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "tilted %.3f deg about y through (x %.2f, z %.2f)", degrees, cx, cz);
    *what = buf + dropped_note(dropped);
  }
  return out;
}

std::size_t add_stray(octomap::OcTree& tree, int n, double depth, std::mt19937_64& rng, std::string* what) {
  if (n < 0) throw MapError("--stray " + std::to_string(n) + " must be >= 0");
  if (!(depth >= 0.1)) throw MapError("--stray-depth " + fmt("%g", depth) + " must be >= 0.1 m");
  const double floor_z = lowest_occupied_z(tree);
  if (!std::isfinite(floor_z)) throw MapError("--stray: the map has no occupied voxel to put strays below");
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uz(floor_z - depth, floor_z - 0.1);
  const float occ = tree.getClampingThresMaxLog();
  std::size_t placed = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (long attempt = 0; placed < static_cast<std::size_t>(n) && attempt < 100L * n + 100; ++attempt) {
    OcTreeKey key;
    const double x = ux(rng), y = uy(rng), z = uz(rng);
    if (!tree.coordToKeyChecked(x, y, z, key)) continue;
    bool isolated = true;
    for (int dz = -1; dz <= 1 && isolated; ++dz)
      for (int dy = -1; dy <= 1 && isolated; ++dy)
        for (int dx = -1; dx <= 1 && isolated; ++dx) {
          OcTreeKey nb;
          if (!add_key(key[0], dx, nb[0]) || !add_key(key[1], dy, nb[1]) || !add_key(key[2], dz, nb[2])) continue;
          const octomap::OcTreeNode* node = tree.search(nb);
          if (node && tree.isNodeOccupied(node)) isolated = false;
        }
    if (!isolated) continue;
    tree.setNodeValue(key, occ);
    lo = std::min(lo, tree.keyToCoord(key[2]));
    hi = std::max(hi, tree.keyToCoord(key[2]));
    ++placed;
  }
  if (what) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%zu stray voxels at z %.3f .. %.3f m (below the lowest occupied z %.3f m)", placed, lo, hi,
                  floor_z);
    *what = buf;
  }
  return placed;
}

MapPtr make_uneven(const octomap::OcTree& tree, double amp, double patch, std::mt19937_64& rng, std::string* what,
                   bool smooth) {
  const double res = tree.getResolution();
  if (!(amp >= 0)) throw MapError("--uneven " + fmt("%g", amp) + " must be >= 0");
  if (!(patch >= res)) throw MapError("--patch " + fmt("%g", patch) + " must be at least the resolution " + fmt("%g", res) + " m");
  double x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
  if (tree.size() > 0) {
    tree.getMetricMin(x0, y0, z0);
    tree.getMetricMax(x1, y1, z1);
  }
  const int nx = static_cast<int>(std::floor((x1 - x0) / patch)) + 1, ny = static_cast<int>(std::floor((y1 - y0) / patch)) + 1;
  const long max_steps = static_cast<long>(std::floor(amp / res + 1e-9));
  std::uniform_real_distribution<double> u(-amp, amp);
  std::vector<int> offset(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  int lo = 0, hi = 0;
  for (auto& o : offset) {
    o = static_cast<int>(std::clamp(std::lround(u(rng) / res), -max_steps, max_steps));
    lo = std::min(lo, o);
    hi = std::max(hi, o);
  }
  // Smooth: the offsets belong to the tiles' corners and are interpolated bilinearly in between
  // (rounded to whole voxels per column): a continuous floor, no step higher than a voxel.
  std::vector<double> corner;
  if (smooth) {
    corner.resize(static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1));
    for (auto& c : corner) c = std::clamp(u(rng) / res, -static_cast<double>(max_steps), static_cast<double>(max_steps));
  }
  auto smooth_offset = [&](double x, double y) {
    const double fx = std::clamp((x - x0) / patch, 0.0, static_cast<double>(nx)), fy = std::clamp((y - y0) / patch, 0.0, static_cast<double>(ny));
    const int ix = std::min(nx - 1, static_cast<int>(fx)), iy = std::min(ny - 1, static_cast<int>(fy));
    const double ax = fx - ix, ay = fy - iy;
    auto c = [&](int a, int b) { return corner[static_cast<std::size_t>(b) * (nx + 1) + a]; };
    return static_cast<int>(std::lround((1 - ay) * ((1 - ax) * c(ix, iy) + ax * c(ix + 1, iy)) +
                                        ay * ((1 - ax) * c(ix, iy + 1) + ax * c(ix + 1, iy + 1))));
  };
  std::uint64_t dropped = 0;
  MapPtr out = remap(
      tree,
      [&](const OcTreeKey& k, OcTreeKey& d) {
        d = k;
        if (smooth) return add_key(k[2], smooth_offset(tree.keyToCoord(k[0]), tree.keyToCoord(k[1])), d[2]);
        const int tx = std::clamp(static_cast<int>(std::floor((tree.keyToCoord(k[0]) - x0) / patch)), 0, nx - 1);
        const int ty = std::clamp(static_cast<int>(std::floor((tree.keyToCoord(k[1]) - y0) / patch)), 0, ny - 1);
        return add_key(k[2], offset[static_cast<std::size_t>(ty) * nx + tx], d[2]);
      },
      nullptr, &dropped);
  if (smooth) {
    lo = hi = 0;
    for (const double c : corner) {
      lo = std::min(lo, static_cast<int>(std::lround(c)));
      hi = std::max(hi, static_cast<int>(std::lround(c)));
    }
  }
  if (what) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "uneven floor%s: %g m tiles (%d x %d) moved by %.3f .. %.3f m in whole voxels",
                  smooth ? " (smooth: corners interpolated)" : "", patch, nx, ny, lo * res, hi * res);
    *what = buf + dropped_note(dropped);
  }
  return out;
}

MapPtr empty_region(const octomap::OcTree& tree, double x, double y, double r, std::string* what) {
  if (!(r > 0)) throw MapError("--empty-region radius " + fmt("%g", r) + " must be > 0");
  std::uint64_t dropped = 0;
  MapPtr out = remap(
      tree,
      [&](const OcTreeKey& k, OcTreeKey& d) {
        d = k;
        const double dx = tree.keyToCoord(k[0]) - x, dy = tree.keyToCoord(k[1]) - y;
        return dx * dx + dy * dy > r * r;
      },
      nullptr, &dropped);
  if (what) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "emptied r %.2f m around (%.2f, %.2f): %llu voxels deleted", r, x, y,
                  static_cast<unsigned long long>(dropped));
    *what = buf;
  }
  return out;
}

// ---- the outdoor map ----

double Terrain::height(double x, double y) const {
  double h = 0;
  for (const auto& w : waves) h += w.amplitude * std::sin(w.kx * x + w.ky * y + w.phase);
  return h;
}

double Terrain::slope(double x, double y) const {
  double gx = 0, gy = 0;
  for (const auto& w : waves) {
    const double c = w.amplitude * std::cos(w.kx * x + w.ky * y + w.phase);
    gx += c * w.kx;
    gy += c * w.ky;
  }
  return std::hypot(gx, gy);
}

namespace {

constexpr double kMaxSlope = 0.045;

Terrain make_terrain(const OutdoorOptions& o, std::mt19937_64& rng) {
  Terrain t;
  std::uniform_real_distribution<double> weight(0.5, 1.5), angle(0, 2 * kPi), stretch(0.3, 0.8);
  const double span = std::max(o.size_x, o.size_y);
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    const double w = weight(rng), theta = angle(rng), k = 2 * kPi / (stretch(rng) * span), phase = angle(rng);
    t.waves.push_back({w, k * std::cos(theta), k * std::sin(theta), phase});
    sum += w;
  }
  for (auto& w : t.waves) w.amplitude *= o.hills / sum;
  // The steepest slope over the map (sampled finely against the wavelengths); stretching the
  // waves by f < 1 keeps the map's maximum slope under f times the old one (the domain is
  // centred on 0), so one rescale suffices.
  const double step = std::max(o.resolution, span / 400);
  double steepest = 0;
  for (double x = -o.size_x / 2; x <= o.size_x / 2; x += step)
    for (double y = -o.size_y / 2; y <= o.size_y / 2; y += step) steepest = std::max(steepest, t.slope(x, y));
  if (steepest > kMaxSlope) {
    const double f = kMaxSlope / steepest * 0.999;
    for (auto& w : t.waves) {
      w.kx *= f;
      w.ky *= f;
    }
  }
  return t;
}

double rect_distance(double px, double py, double x0, double y0, double x1, double y1) {
  const double dx = std::max({x0 - px, px - x1, 0.0}), dy = std::max({y0 - py, py - y1, 0.0});
  return std::hypot(dx, dy);
}

}  // namespace

MapPtr make_outdoor(const OutdoorOptions& o, OutdoorLayout* layout_out) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw MapError(std::string(name) + " " + fmt("%g", v) + " must be > 0");
  };
  positive(o.size_x, "--size x");
  positive(o.size_y, "--size y");
  positive(o.size_z, "--size z");
  positive(o.resolution, "--resolution");
  if (!(o.hills >= 0) || !std::isfinite(o.hills)) throw MapError("--hills " + fmt("%g", o.hills) + " must be >= 0");
  if (o.buildings < 0) throw MapError("--buildings " + std::to_string(o.buildings) + " must be >= 0");
  if (o.trees < 0) throw MapError("--trees " + std::to_string(o.trees) + " must be >= 0");
  if (o.size_z < o.hills + o.air) throw MapError("--size z " + fmt("%g", o.size_z) + " must be at least --hills + " + fmt("%g", o.air) + " m");
  const double res = o.resolution;
  const long nx = std::lround(o.size_x / res), ny = std::lround(o.size_y / res);
  if (nx < 1 || ny < 1) throw MapError("--size is smaller than one voxel at --resolution " + fmt("%g", res));
  const double reach = std::max({o.size_x / 2, o.size_y / 2, o.size_z, o.hills + 1}) / res;
  if (reach >= 32000) throw MapError("--size / --resolution exceeds OctoMap's key range (32768 voxels from 0)");
  if (static_cast<double>(nx) * static_cast<double>(ny) > 25e6)
    throw MapError("--size / --resolution gives " + fmt("%.0f", static_cast<double>(nx) * ny) + " columns (at most 25e6)");

  std::mt19937_64 rng(o.seed);
  OutdoorLayout layout;
  layout.terrain = make_terrain(o, rng);
  MapPtr map = new_map(res);
  OcTree& t = *map;
  const float occ = t.getClampingThresMaxLog(), fre = t.getClampingThresMinLog();
  const int kx0 = t.coordToKey(-o.size_x / 2 + res / 2), ky0 = t.coordToKey(-o.size_y / 2 + res / 2);
  const int kz_min = t.coordToKey(-o.hills - 1 + res / 2), kz_max = t.coordToKey(o.size_z - res / 2);
  const int air = static_cast<int>(std::lround(o.air / res));
  auto key = [](long x, long y, long z) {
    return OcTreeKey(static_cast<octomap::key_type>(x), static_cast<octomap::key_type>(y), static_cast<octomap::key_type>(z));
  };
  auto col_x = [&](long ix) { return t.keyToCoord(static_cast<octomap::key_type>(kx0 + ix)); };
  auto col_y = [&](long iy) { return t.keyToCoord(static_cast<octomap::key_type>(ky0 + iy)); };
  auto index_x = [&](double x) { return std::clamp(static_cast<long>(std::floor((x + o.size_x / 2) / res)), 0L, nx - 1); };
  auto index_y = [&](double y) { return std::clamp(static_cast<long>(std::floor((y + o.size_y / 2) / res)), 0L, ny - 1); };

  // The ground voxel (key z) of every column: the voxel holding the terrain's height.
  std::vector<int> ground(static_cast<std::size_t>(nx * ny));
  for (long iy = 0; iy < ny; ++iy)
    for (long ix = 0; ix < nx; ++ix)
      ground[static_cast<std::size_t>(iy * nx + ix)] =
          std::clamp(static_cast<int>(t.coordToKey(layout.terrain.height(col_x(ix), col_y(iy)))), kz_min + 1, kz_max);
  auto ground_at = [&](long ix, long iy) { return ground[static_cast<std::size_t>(iy * nx + ix)]; };

  // Buildings: footprints on whole columns, 8 m clear of the centre and 2 m from each other.
  struct Box {
    long ix0, iy0, ix1, iy1;
    int base, top;
  };
  std::vector<Box> boxes;
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(nx * ny), 0);
  std::uniform_real_distribution<double> side(6, 20), tall(4, 15), unit(0, 1);
  for (int b = 0; b < o.buildings; ++b) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double w = side(rng), d = side(rng), h = tall(rng), u = unit(rng), v = unit(rng);
      const double free_x = o.size_x - 2 - w, free_y = o.size_y - 2 - d;
      if (free_x <= 0 || free_y <= 0) continue;
      const double cx = -o.size_x / 2 + 1 + w / 2 + u * free_x, cy = -o.size_y / 2 + 1 + d / 2 + v * free_y;
      Box box{index_x(cx - w / 2), index_y(cy - d / 2), index_x(cx + w / 2 - res / 2), index_y(cy + d / 2 - res / 2), 0, 0};
      const double ex0 = col_x(box.ix0) - res / 2, ex1 = col_x(box.ix1) + res / 2;
      const double ey0 = col_y(box.iy0) - res / 2, ey1 = col_y(box.iy1) + res / 2;
      if (rect_distance(0, 0, ex0, ey0, ex1, ey1) < 8) continue;
      bool clear = true;
      for (const auto& other : layout.buildings)
        if (ex0 < other.x1 + 2 && other.x0 - 2 < ex1 && ey0 < other.y1 + 2 && other.y0 - 2 < ey1) clear = false;
      if (!clear) continue;
      box.base = kz_max;
      for (long iy = box.iy0; iy <= box.iy1; ++iy)
        for (long ix = box.ix0; ix <= box.ix1; ++ix) {
          box.base = std::min(box.base, ground_at(ix, iy));
          covered[static_cast<std::size_t>(iy * nx + ix)] = 1;
        }
      box.top = std::min(kz_max, box.base + static_cast<int>(std::lround(h / res)));
      boxes.push_back(box);
      layout.buildings.push_back({ex0, ey0, ex1, ey1, t.keyToCoord(static_cast<octomap::key_type>(box.base)) - res / 2,
                                  t.keyToCoord(static_cast<octomap::key_type>(box.top)) + res / 2});
      break;
    }
  }

  // Trees: whole (crown included) 5 m clear of the centre, 0.5 m clear of buildings.
  std::uniform_real_distribution<double> trunk(2, 4), crown(1.5, 3);
  for (int n = 0; n < o.trees; ++n) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double th = trunk(rng), r = crown(rng), u = unit(rng), v = unit(rng);
      if (o.size_x <= 2 * r || o.size_y <= 2 * r) continue;
      const double x = -o.size_x / 2 + r + u * (o.size_x - 2 * r), y = -o.size_y / 2 + r + v * (o.size_y - 2 * r);
      if (std::hypot(x, y) < 5 + r) continue;
      bool clear = true;
      for (const auto& b : layout.buildings)
        if (rect_distance(x, y, b.x0, b.y0, b.x1, b.y1) < r + 0.5) clear = false;
      if (!clear) continue;
      const double ground_top = t.keyToCoord(static_cast<octomap::key_type>(ground_at(index_x(x), index_y(y)))) + res / 2;
      layout.trees.push_back({x, y, ground_top, th, r, ground_top + th + 0.75 * r});
      break;
    }
  }

  // The ground (two voxels) and the air above it, row by row, pruned every 32 rows.
  for (long iy = 0; iy < ny; ++iy) {
    for (long ix = 0; ix < nx; ++ix) {
      const int g = ground_at(ix, iy);
      const long kx = kx0 + ix, ky = ky0 + iy;
      if (!covered[static_cast<std::size_t>(iy * nx + ix)])
        for (int kz = g + 1; kz <= std::min(kz_max, g + air); ++kz) t.setNodeValue(key(kx, ky, kz), fre, true);
      t.setNodeValue(key(kx, ky, g), occ, true);
      if (g - 1 >= kz_min) t.setNodeValue(key(kx, ky, g - 1), occ, true);
    }
    if (iy % 32 == 31) t.prune();
  }
  // Buildings: walls one voxel thick from below the ground to the roof, and the roof.
  for (const auto& b : boxes) {
    for (long iy = b.iy0; iy <= b.iy1; ++iy)
      for (long ix = b.ix0; ix <= b.ix1; ++ix) {
        const bool wall = ix == b.ix0 || ix == b.ix1 || iy == b.iy0 || iy == b.iy1;
        for (int kz = wall ? std::max(kz_min, b.base - 1) : b.top; kz <= b.top; ++kz)
          t.setNodeValue(key(kx0 + ix, ky0 + iy, kz), occ, true);
      }
  }
  // Trees: the trunk from the ground to its height, the crown a solid sphere (clipped to the map).
  for (const auto& tr : layout.trees) {
    const long tx0 = index_x(tr.x - 0.2 + res / 2), tx1 = std::max(tx0, index_x(tr.x + 0.2 - res / 2));
    const long ty0 = index_y(tr.y - 0.2 + res / 2), ty1 = std::max(ty0, index_y(tr.y + 0.2 - res / 2));
    const int kz_ground = ground_at(index_x(tr.x), index_y(tr.y));
    const int kz_trunk = std::min(kz_max, static_cast<int>(t.coordToKey(tr.ground_z + tr.trunk_height - res / 2)));
    for (long iy = ty0; iy <= ty1; ++iy)
      for (long ix = tx0; ix <= tx1; ++ix)
        for (int kz = kz_ground + 1; kz <= kz_trunk; ++kz) t.setNodeValue(key(kx0 + ix, ky0 + iy, kz), occ, true);
    const double r = tr.crown_radius;
    for (long iy = index_y(tr.y - r); iy <= index_y(tr.y + r); ++iy)
      for (long ix = index_x(tr.x - r); ix <= index_x(tr.x + r); ++ix) {
        const double dx = col_x(ix) - tr.x, dy = col_y(iy) - tr.y;
        const double h2 = r * r - dx * dx - dy * dy;
        if (h2 < 0) continue;
        const double half = std::sqrt(h2);
        const int z0 = std::max(kz_min, static_cast<int>(t.coordToKey(tr.crown_z - half)));
        const int z1 = std::min(kz_max, static_cast<int>(t.coordToKey(tr.crown_z + half)));
        for (int kz = z0; kz <= z1; ++kz) {
          const double dz = t.keyToCoord(static_cast<octomap::key_type>(kz)) - tr.crown_z;
          if (dx * dx + dy * dy + dz * dz <= r * r) t.setNodeValue(key(kx0 + ix, ky0 + iy, kz), occ, true);
        }
      }
  }
  t.updateInnerOccupancy();
  t.prune();
  if (layout_out) *layout_out = std::move(layout);
  return map;
}

}  // namespace vsearch::maps
