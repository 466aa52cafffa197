// Projection of a dense view on the floor plane.
#include "vsearch/world_model/projection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace vsearch::world {

namespace {
// An occupied voxel without any occupied 26-neighbour: a lone stereo mismatch, not an obstacle.
// A speck: the voxel's 26-connected set of occupied voxels has at most kSpeck of them (a bounded
// search from it). Real surfaces are never so small; stereo mismatches are, alone or two or three
// together where several views' outliers met.
constexpr int kSpeck = 3;
bool isolated(const DenseView& v, int x, int y, int z) {
  std::array<Eigen::Vector3i, kSpeck + 1> found;
  int n = 0;
  found[n++] = {x, y, z};
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3i c = found[k];
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!(dx || dy || dz)) continue;
          const Eigen::Vector3i q(c.x() + dx, c.y() + dy, c.z() + dz);
          if (v.at(q.x(), q.y(), q.z()) != VoxelState::kOccupied) continue;
          bool seen = false;
          for (int j = 0; j < n && !seen; ++j) seen = found[j] == q;
          if (seen) continue;
          if (n == kSpeck) return false;  // a fourth: not a speck
          found[n++] = q;
        }
  }
  return true;
}

// An unknown sliver: an unknown voxel with known free ones right above and below it and on both
// sides along x or along y. Whatever it hides is at most a voxel thick in two directions and
// floats in free space: no obstacle for a body, no object standing there (rays that grazed past a
// thin gap left it, and the head cannot look at it again from close by).
bool sliver(const DenseView& v, int x, int y, int z) {
  auto free = [&](int a, int b, int c) { return v.at(a, b, c) == VoxelState::kFree; };
  if (!free(x, y, z - 1) || !free(x, y, z + 1)) return false;
  return (free(x - 1, y, z) && free(x + 1, y, z)) || (free(x, y - 1, z) && free(x, y + 1, z));
}
}  // namespace

Grid2D project_obstacles(const DenseView& view, double z_min, double z_max, bool ignore_isolated,
                         const PartlySeen& partly, const GroundModel* ground) {
  Grid2D g;
  g.resolution = view.resolution();
  const Eigen::Vector3d o = view.origin();
  g.origin_x = o.x();
  g.origin_y = o.y();
  g.width = view.dims().x();
  g.height = view.dims().y();
  g.z_min = z_min;
  g.z_max = z_max;
  const std::size_t plane = static_cast<std::size_t>(std::max(0, g.width)) * std::max(0, g.height);
  if (ground && (ground->nx() != g.width || ground->ny() != g.height)) ground = nullptr;  // not this view's grid
  // rank: free 0 < unknown 1 < occupied 2; a column takes its voxels' highest
  std::vector<std::uint8_t> rank(plane, 1);
  const int nz = view.dims().z();
  if (plane > 0 && nz > 0 && g.resolution > 0.0 && z_min <= z_max) {
    // voxel z's centre: o.z + (z + 0.5) res; per column, above its floor (0 without ground). A
    // thousandth of a voxel of tolerance: floors are voxel centres in floats, a band edge on a
    // centre must not flip a layer.
    const double eps = ground ? 1e-3 : 1e-9;
    auto layer_lo = [&](double base) {
      return std::max(0, static_cast<int>(std::ceil((base + z_min - o.z()) / g.resolution - 0.5 - eps)));
    };
    auto layer_hi = [&](double base, double top) {
      return std::min(nz - 1, static_cast<int>(std::floor((base + top - o.z()) / g.resolution - 0.5 + eps)));
    };
    std::vector<int> zlo(plane), zhi(plane), zlow(plane), zfloor(plane), zseen(plane);
    int z_first = nz, z_last = -1;
    std::vector<std::uint8_t> step(plane, 0);
    for (std::size_t i = 0; i < plane; ++i) {
      double base = 0.0;
      if (ground) {
        const int x = static_cast<int>(i % g.width), y = static_cast<int>(i / g.width);
        const auto k = ground->kind(x, y);
        const float h = ground->height(x, y);
        if (k == GroundModel::Kind::kStep) step[i] = 1;
        base = std::isfinite(h) ? h : 0.0;
        if (k == GroundModel::Kind::kNone) base = std::numeric_limits<double>::quiet_NaN();
      }
      if (!std::isfinite(base)) {  // no floor: nothing taken part, unknown
        zlo[i] = nz;
        zhi[i] = -1;
        zlow[i] = -1;
        continue;
      }
      zlo[i] = layer_lo(base);
      zfloor[i] = static_cast<int>(std::floor((base - o.z()) / g.resolution + eps));  // the floor's voxel (its top face at 0 without ground)
      zhi[i] = layer_hi(base, z_max);
      zlow[i] = std::min(zhi[i], layer_hi(base, z_min + partly.low_band));
      zseen[i] = std::min(zhi[i], layer_hi(base, partly.free_to));
      if (zlo[i] <= zhi[i]) {
        z_first = std::min(z_first, zlo[i]);
        z_last = std::max(z_last, zhi[i]);
      }
    }
    if (z_first <= z_last) {
      static constexpr std::uint8_t kRank[3] = {1, 0, 2};  // by VoxelState: unknown, free, occupied
      const std::uint8_t* cells = view.cells().data();
      std::fill(rank.begin(), rank.end(), 0);
      std::vector<std::uint8_t> speck(plane, 0), base_free(plane, 0);
      std::vector<int> run(plane, 0);  // voxels known free without a gap from the band's lowest
      const bool partial = partly.min_known_free < 1.0;
      std::vector<std::uint16_t> known_free(partial ? plane : 0, 0), low_free(partial ? plane : 0, 0);
      for (int z = z_first; z <= z_last; ++z) {
        const std::uint8_t* slice = cells + static_cast<std::size_t>(z) * plane;
        for (std::size_t i = 0; i < plane; ++i) {
          if (z < zlo[i] || z > zhi[i]) continue;
          std::uint8_t r = kRank[slice[i] % 3];
          if (r == 1 && partial &&
              sliver(view, static_cast<int>(i % g.width), static_cast<int>(i / g.width), z))
            r = 0;
          if (r == 2 && ignore_isolated &&
              isolated(view, static_cast<int>(i % g.width), static_cast<int>(i / g.width), z)) {
            r = 1;  // unknown: what is behind the mismatch was not seen either
            speck[i] = 1;
          }
          rank[i] = std::max(rank[i], r);
          if (partial && r == 0) {
            if (z == zlo[i]) base_free[i] = 1;
            if (z == zlo[i] + run[i]) ++run[i];
            ++known_free[i];
            if (z <= zlow[i]) ++low_free[i];
          }
        }
      }
      // The voxel under the band (between the floor and the band: an object lower than the band's
      // first voxel's top stands in it) must be known free as well, where the view holds it and it
      // is not the floor's own voxel (at 0.2 m the band starts one voxel above the floor's).
      for (std::size_t i = 0; i < plane && partial; ++i)
        if (zlo[i] >= 1 && zlo[i] - 1 > zfloor[i] && zlo[i] <= zhi[i] &&
            view.at(static_cast<int>(i % g.width), static_cast<int>(i / g.width), zlo[i] - 1) != VoxelState::kFree)
          base_free[i] = 0;
      for (std::size_t i = 0; i < plane; ++i) {
        if (zlo[i] > zhi[i]) rank[i] = 1;  // no voxel in the band: unknown
        // Partly seen columns: free when enough of them was seen free and nothing occupied.
        // (A column with a speck stays unknown: the speck may be the top of a low object; so does
        // one whose lowest voxel is not known free: an object one voxel high hides there, the
        // target on the floor among them, whatever share of the rest was seen.)
        if (partial && rank[i] == 1 && !speck[i] && base_free[i] && zlo[i] <= zhi[i]) {
          const double need = partly.min_known_free * (zhi[i] - zlo[i] + 1) - 1e-9;
          const double need_low = partly.low_min_known_free * std::max(0, zlow[i] - zlo[i] + 1) - 1e-9;
          const bool gapless = partly.free_to > 0.0 && zlo[i] + run[i] - 1 >= zseen[i];
          if (known_free[i] >= need && low_free[i] >= need_low) {
            rank[i] = 0;
          } else if (partly.seen_fraction <= 1.0 &&
                     known_free[i] >= partly.seen_fraction * (zhi[i] - zlo[i] + 1) - 1e-9 &&
                     gapless) {
            rank[i] = 3;
          }
        }
        if (step[i]) rank[i] = 2;  // a step the robot cannot climb
      }
    }
  }
  static constexpr std::uint8_t kCell[4] = {static_cast<std::uint8_t>(Cell2D::kFree),
                                            static_cast<std::uint8_t>(Cell2D::kUnknown),
                                            static_cast<std::uint8_t>(Cell2D::kOccupied),
                                            static_cast<std::uint8_t>(Cell2D::kSeen)};
  g.cells.resize(plane);
  for (std::size_t i = 0; i < plane; ++i) g.cells[i] = kCell[rank[i]];
  return g;
}

Grid2D project_on_ground(const OccupancyMap& map, double lo_x, double lo_y, double hi_x, double hi_y, double z_min,
                         double z_max, const GroundProjection& where, bool ignore_isolated, const PartlySeen& partly,
                         GroundModel* ground) {
  const DenseView view = DenseView::of(
      map, Box{{lo_x, lo_y, where.floor_z - where.ground_range}, {hi_x, hi_y, where.floor_z + where.ground_range + z_max}});
  const GroundModel model = GroundModel::grow(surfaces_of(view), where.x, where.y, where.floor_z, where.ground);
  Grid2D g = project_obstacles(view, z_min, z_max, ignore_isolated, partly, model.empty() ? nullptr : &model);
  if (model.empty()) {  // the robot outside the box: relative to its floor everywhere
    const DenseView flat = DenseView::of(map, Box{{lo_x, lo_y, where.floor_z + z_min}, {hi_x, hi_y, where.floor_z + z_max}});
    g = project_obstacles(flat, where.floor_z + z_min, where.floor_z + z_max, ignore_isolated, partly);
  }
  if (ground) *ground = model;
  return g;
}

}  // namespace vsearch::world
