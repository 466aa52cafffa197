// Coverage of the environment by the map (see coverage.hpp).
#include "vsearch/world_model/coverage.hpp"

#include <cmath>
#include <stdexcept>

namespace vsearch::world {

Coverage::Coverage(const Box& bounds, double resolution) : resolution_(resolution) {
  if (!(resolution > 0) || !std::isfinite(resolution)) throw std::invalid_argument("coverage: bad resolution");
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(bounds.min[a]) || !std::isfinite(bounds.max[a]) || !(bounds.max[a] > bounds.min[a]))
      throw std::invalid_argument("coverage: the environment's box is empty or not finite");
    // voxels whose centre (k - 2^15 + 0.5) res lies in [min, max]
    kmin_[a] = static_cast<int>(std::ceil(bounds.min[a] / resolution - 0.5 - 1e-9)) + 32768;
    const int kmax = static_cast<int>(std::floor(bounds.max[a] / resolution - 0.5 + 1e-9)) + 32768;
    n_[a] = kmax - kmin_[a] + 1;
    if (n_[a] <= 0) throw std::invalid_argument("coverage: the box holds no voxel centre");
  }
  total_ = static_cast<std::uint64_t>(n_[0]) * n_[1] * n_[2];
  if (total_ > 2'000'000'000ull) throw std::invalid_argument("coverage: the box is too large");
  known_.assign(total_, 0);
}

std::int64_t Coverage::index(const octomap::OcTreeKey& k) const {
  const int i = k.k[0] - kmin_[0], j = k.k[1] - kmin_[1], l = k.k[2] - kmin_[2];
  if (i < 0 || j < 0 || l < 0 || i >= n_[0] || j >= n_[1] || l >= n_[2]) return -1;
  return (static_cast<std::int64_t>(l) * n_[1] + j) * n_[0] + i;
}

std::uint64_t Coverage::mark(const octomap::OcTreeKey& k) {
  const std::int64_t i = index(k);
  if (i < 0 || known_[i]) return 0;
  known_[i] = 1;
  ++known_count_;
  if (!mask_.empty() && mask_[i]) ++mask_known_;
  return 1;
}

void Coverage::set_mask(const octomap::OcTree& mask) {
  if (!enabled()) throw std::invalid_argument("coverage: a mask needs the environment's box first");
  if (std::abs(mask.getResolution() - resolution_) > 1e-9)
    throw std::invalid_argument("coverage mask resolution " + std::to_string(mask.getResolution()) +
                                " differs from the map's " + std::to_string(resolution_));
  mask_.assign(total_, 0);
  mask_count_ = mask_known_ = 0;
  const unsigned depth = mask.getTreeDepth();
  for (auto it = mask.begin_leafs(), end = mask.end_leafs(); it != end; ++it) {
    if (!mask.isNodeOccupied(*it)) continue;
    const int side = 1 << (depth - it.getDepth());
    const octomap::OcTreeKey base = it.getIndexKey();
    for (int dz = 0; dz < side; ++dz)
      for (int dy = 0; dy < side; ++dy)
        for (int dx = 0; dx < side; ++dx) {
          const octomap::OcTreeKey k(base.k[0] + dx, base.k[1] + dy, base.k[2] + dz);
          const std::int64_t i = index(k);
          if (i < 0 || mask_[i]) continue;
          mask_[i] = 1;
          ++mask_count_;
          mask_known_ += known_[i];
        }
  }
}

std::uint64_t Coverage::rebuild(const OccupancyMap& map) {
  if (!enabled()) return 0;
  std::uint64_t added = 0;
  const auto& tree = map.octree();
  const unsigned depth = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int side = 1 << (depth - it.getDepth());
    const octomap::OcTreeKey base = it.getIndexKey();
    for (int dz = 0; dz < side; ++dz)
      for (int dy = 0; dy < side; ++dy)
        for (int dx = 0; dx < side; ++dx)
          added += mark(octomap::OcTreeKey(base.k[0] + dx, base.k[1] + dy, base.k[2] + dz));
  }
  return added;
}

std::uint64_t Coverage::apply(const MapDelta& delta) {
  if (!enabled()) return 0;
  std::uint64_t added = 0;
  for (const auto& v : delta.voxels)
    if (v.state != VoxelState::kUnknown) added += mark(v.key);
  return added;
}

double Coverage::unknown_percent() const {
  if (!enabled()) return -1.0;
  return 100.0 * static_cast<double>(total_ - known_count_) / static_cast<double>(total_);
}

double Coverage::observable_unknown_percent() const {
  if (!has_mask()) return -1.0;
  return 100.0 * static_cast<double>(mask_count_ - mask_known_) / static_cast<double>(mask_count_);
}

}  // namespace vsearch::world
