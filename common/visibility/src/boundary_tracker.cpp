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
  // The voxels whose status may have changed: the changed ones and their 6-neighbours. Their
  // states (and their neighbours', 2 voxels around the changed ones) come from a dense copy of
  // the delta's box where that box is not much larger than the delta (a view's delta: tens of
  // thousands of voxels in a few metres), else from the octree.
  BoundaryChange change;
  if (delta.voxels.empty()) return change;
  int lo[3] = {65535, 65535, 65535}, hi[3] = {0, 0, 0};
  for (const auto& u : delta.voxels)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min<int>(lo[a], u.key[a]);
      hi[a] = std::max<int>(hi[a], u.key[a]);
    }
  double volume = 1.0;
  for (int a = 0; a < 3; ++a) volume *= hi[a] - lo[a] + 5;
  const bool dense = lo[0] >= 2 && lo[1] >= 2 && lo[2] >= 2 && hi[0] <= 65533 && hi[1] <= 65533 &&
                     hi[2] <= 65533 && volume <= 64.0 * static_cast<double>(delta.voxels.size()) + (1 << 22);
  auto settle = [&](std::uint64_t p, bool now) {
    const bool was = set_.count(p) != 0;
    if (now == was) return;
    const VoxelKey k{static_cast<int>(p >> 32), static_cast<int>((p >> 16) & 0xffff),
                     static_cast<int>(p & 0xffff)};
    if (now) {
      set_.insert(p);
      change.added.push_back(k);
    } else {
      set_.erase(p);
      change.removed.push_back(k);
    }
  };
  if (dense) {
    const double res = map.resolution();
    auto centre = [&](int k) { return (k - 32768 + 0.5) * res; };
    const world::Box box{{centre(lo[0] - 2), centre(lo[1] - 2), centre(lo[2] - 2)},
                         {centre(hi[0] + 2), centre(hi[1] + 2), centre(hi[2] + 2)}};
    const auto view = world::DenseView::of(map, box);
    const auto& o = view.origin_key();
    const auto& cells = view.cells();
    const std::int64_t sx = 1, sy = view.dims().x(),
                       sz = static_cast<std::int64_t>(view.dims().x()) * view.dims().y();
    const std::int64_t step[6] = {sx, -sx, sy, -sy, sz, -sz};
    constexpr auto kFree = static_cast<std::uint8_t>(world::VoxelState::kFree);
    seen_.assign(cells.size(), 0);
    for (const auto& u : delta.voxels) {
      const int x = u.key[0], y = u.key[1], z = u.key[2];
      for (int n = -1; n < 6; ++n) {
        const int vx = x + (n < 0 ? 0 : kSix[n][0]), vy = y + (n < 0 ? 0 : kSix[n][1]),
                  vz = z + (n < 0 ? 0 : kSix[n][2]);
        const std::int64_t i = view.index(vx - o[0], vy - o[1], vz - o[2]);
        if (seen_[i]) continue;
        seen_[i] = 1;
        bool now = false;
        if (cells[i] != kFree)
          for (std::int64_t d : step) now = now || cells[i + d] == kFree;
        settle(pack(vx, vy, vz), now);
      }
    }
    return change;
  }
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
  for (std::uint64_t p : touched) {
    const int x = static_cast<int>(p >> 32), y = static_cast<int>((p >> 16) & 0xffff), z = static_cast<int>(p & 0xffff);
    settle(p, is_boundary(map, x, y, z));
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
