// Boundary voxels kept up to date from map deltas (see boundary_tracker.hpp).
#include "vsearch/visibility/boundary_tracker.hpp"

#include "vsearch/world_model/dense_view.hpp"

#include <algorithm>

namespace vsearch::visibility {

namespace {
constexpr int kSix[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

bool inside_keys(int x, int y, int z) { return x >= 0 && y >= 0 && z >= 0 && x < 65536 && y < 65536 && z < 65536; }

world::VoxelState state(const world::OccupancyMap& map, int x, int y, int z) {
  if (!inside_keys(x, y, z)) return world::VoxelState::kUnknown;
  return map.state(octomap::OcTreeKey(static_cast<octomap::key_type>(x), static_cast<octomap::key_type>(y),
                                      static_cast<octomap::key_type>(z)));
}

bool is_boundary(const world::OccupancyMap& map, int x, int y, int z) {
  if (state(map, x, y, z) == world::VoxelState::kFree) return false;
  for (const auto& d : kSix)
    if (state(map, x + d[0], y + d[1], z + d[2]) == world::VoxelState::kFree) return true;
  return false;
}
}  // namespace

void BoundaryTracker::reset(const world::OccupancyMap& map) {
  set_.clear();
  // The known box grown by one voxel: unknown voxels just outside it can touch free ones inside.
  Eigen::Vector3d lo, hi;
  if (!map.known_bounds(lo, hi)) return;
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(map.resolution());
  const auto view = world::DenseView::of(map, world::Box{lo - pad, hi + pad});
  const auto& o = view.origin_key();
  for (const auto& v : world::boundary_voxels(view)) set_.insert(pack(o[0] + v.x(), o[1] + v.y(), o[2] + v.z()));
}

BoundaryChange BoundaryTracker::update(const world::OccupancyMap& map, const world::MapDelta& delta) {
  // The voxels whose status may have changed: the changed ones and their 6-neighbours.
  std::vector<std::uint64_t> touched;
  touched.reserve(delta.voxels.size() * 7);
  for (const auto& u : delta.voxels) {
    const int x = u.key[0], y = u.key[1], z = u.key[2];
    touched.push_back(pack(x, y, z));
    for (const auto& d : kSix)
      if (inside_keys(x + d[0], y + d[1], z + d[2])) touched.push_back(pack(x + d[0], y + d[1], z + d[2]));
  }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  BoundaryChange change;
  for (std::uint64_t p : touched) {
    const int x = static_cast<int>(p >> 32), y = static_cast<int>((p >> 16) & 0xffff), z = static_cast<int>(p & 0xffff);
    const bool now = is_boundary(map, x, y, z);
    const bool was = set_.count(p) != 0;
    if (now && !was) {
      set_.insert(p);
      change.added.push_back({x, y, z});
    } else if (!now && was) {
      set_.erase(p);
      change.removed.push_back({x, y, z});
    }
  }
  return change;
}

std::vector<VoxelKey> BoundaryTracker::voxels() const {
  std::vector<VoxelKey> out;
  out.reserve(set_.size());
  for (std::uint64_t p : set_)
    out.push_back({static_cast<int>(p >> 32), static_cast<int>((p >> 16) & 0xffff), static_cast<int>(p & 0xffff)});
  return out;
}

bool BoundaryTracker::key_bounds(VoxelKey& lo, VoxelKey& hi) const {
  if (set_.empty()) return false;
  lo = {65536, 65536, 65536};
  hi = {-1, -1, -1};
  for (std::uint64_t p : set_) {
    const int x = static_cast<int>(p >> 32), y = static_cast<int>((p >> 16) & 0xffff), z = static_cast<int>(p & 0xffff);
    lo = {std::min(lo.x, x), std::min(lo.y, y), std::min(lo.z, z)};
    hi = {std::max(hi.x, x), std::max(hi.y, y), std::max(hi.z, z)};
  }
  return true;
}

}  // namespace vsearch::visibility
