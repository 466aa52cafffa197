// Projection of a dense view on the floor plane.
#include "vsearch/world_model/projection.hpp"

#include <algorithm>
#include <cmath>

namespace vsearch::world {

namespace {
// An occupied voxel without any occupied 26-neighbour: a lone stereo mismatch, not an obstacle.
bool isolated(const DenseView& v, int x, int y, int z) {
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if ((dx || dy || dz) && v.at(x + dx, y + dy, z + dz) == VoxelState::kOccupied) return false;
  return true;
}
}  // namespace

Grid2D project_obstacles(const DenseView& view, double z_min, double z_max, bool ignore_isolated,
                         const PartlySeen& partly) {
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
  // rank: free 0 < unknown 1 < occupied 2; a column takes its voxels' highest
  std::vector<std::uint8_t> rank(plane, 1);
  const int nz = view.dims().z();
  if (plane > 0 && nz > 0 && g.resolution > 0.0 && z_min <= z_max) {
    const double eps = 1e-9;
    // voxel z's centre: o.z + (z + 0.5) res
    const int zlo = std::max(0, static_cast<int>(std::ceil((z_min - o.z()) / g.resolution - 0.5 - eps)));
    const int zhi =
        std::min(nz - 1, static_cast<int>(std::floor((z_max - o.z()) / g.resolution - 0.5 + eps)));
    if (zlo <= zhi) {
      static constexpr std::uint8_t kRank[3] = {1, 0, 2};  // by VoxelState: unknown, free, occupied
      const std::uint8_t* cells = view.cells().data();
      std::fill(rank.begin(), rank.end(), 0);
      const bool partial = partly.min_known_free < 1.0;
      std::vector<std::uint16_t> known_free(partial ? plane : 0, 0), low_free(partial ? plane : 0, 0);
      // The low band: voxels whose centre is below z_min + low_band.
      const int zlow = std::min(zhi, static_cast<int>(std::floor((z_min + partly.low_band - o.z()) / g.resolution - 0.5 + eps)));
      for (int z = zlo; z <= zhi; ++z) {
        const std::uint8_t* slice = cells + static_cast<std::size_t>(z) * plane;
        for (std::size_t i = 0; i < plane; ++i) {
          std::uint8_t r = kRank[slice[i] % 3];
          if (r == 2 && ignore_isolated &&
              isolated(view, static_cast<int>(i % g.width), static_cast<int>(i / g.width), z))
            r = 1;  // unknown: what is behind the mismatch was not seen either
          rank[i] = std::max(rank[i], r);
          if (partial && r == 0) {
            ++known_free[i];
            if (z <= zlow) ++low_free[i];
          }
        }
      }
      // Partly seen columns: free when enough of them was seen free and nothing occupied.
      if (partial) {
        const double need = partly.min_known_free * (zhi - zlo + 1) - 1e-9;
        const double need_low = partly.low_min_known_free * std::max(0, zlow - zlo + 1) - 1e-9;
        for (std::size_t i = 0; i < plane; ++i)
          if (rank[i] == 1 && known_free[i] >= need && low_free[i] >= need_low) rank[i] = 0;
      }
    }
  }
  static constexpr std::uint8_t kCell[3] = {static_cast<std::uint8_t>(Cell2D::kFree),
                                            static_cast<std::uint8_t>(Cell2D::kUnknown),
                                            static_cast<std::uint8_t>(Cell2D::kOccupied)};
  g.cells.resize(plane);
  for (std::size_t i = 0; i < plane; ++i) g.cells[i] = kCell[rank[i]];
  return g;
}

}  // namespace vsearch::world
