// DenseView: one pass over the octree's leaves inside a box; boundary voxels on the dense copy.
#include "vsearch/world_model/dense_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace vsearch::world {

namespace {

constexpr int kTreeDepth = 16;
constexpr int kKeyCenter = 1 << (kTreeDepth - 1);  // key of coordinate 0

struct Filler {
  const octomap::OcTree& tree;
  int lo[3];   // inclusive key box of the view
  int hi[3];
  int dims[3];
  std::uint8_t* cells;

  void visit(const octomap::OcTreeNode* node, int depth, int bx, int by, int bz) {
    const int size = 1 << (kTreeDepth - depth);
    if (bx > hi[0] || by > hi[1] || bz > hi[2] || bx + size - 1 < lo[0] || by + size - 1 < lo[1] ||
        bz + size - 1 < lo[2])
      return;
    if (!tree.nodeHasChildren(node)) {
      const std::uint8_t v = static_cast<std::uint8_t>(
          tree.isNodeOccupied(node) ? VoxelState::kOccupied : VoxelState::kFree);
      const int x0 = std::max(bx, lo[0]) - lo[0], x1 = std::min(bx + size - 1, hi[0]) - lo[0];
      const int y0 = std::max(by, lo[1]) - lo[1], y1 = std::min(by + size - 1, hi[1]) - lo[1];
      const int z0 = std::max(bz, lo[2]) - lo[2], z1 = std::min(bz + size - 1, hi[2]) - lo[2];
      if (x0 == x1 && y0 == y1 && z0 == z1) {
        cells[(static_cast<std::size_t>(z0) * dims[1] + y0) * dims[0] + x0] = v;
        return;
      }
      for (int z = z0; z <= z1; ++z)
        for (int y = y0; y <= y1; ++y)
          std::memset(cells + (static_cast<std::size_t>(z) * dims[1] + y) * dims[0] + x0, v,
                      static_cast<std::size_t>(x1 - x0 + 1));
      return;
    }
    const int half = size >> 1;
    for (unsigned i = 0; i < 8; ++i) {
      if (!tree.nodeChildExists(node, i)) continue;
      visit(tree.getNodeChild(node, i), depth + 1, bx + ((i & 1) ? half : 0),
            by + ((i & 2) ? half : 0), bz + ((i & 4) ? half : 0));
    }
  }
};

}  // namespace

DenseView DenseView::of(const OccupancyMap& map, const Box& region) {
  DenseView v;
  v.resolution_ = map.resolution();
  const double res = v.resolution_;
  int lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(region.min[i]) || !std::isfinite(region.max[i]) ||
        region.max[i] < region.min[i])
      return v;
    const double a = std::floor(region.min[i] / res + 1e-6);
    const double b = std::max(a, std::ceil(region.max[i] / res - 1e-6) - 1.0);
    lo[i] = static_cast<int>(std::clamp(a + kKeyCenter, 0.0, 65535.0));
    hi[i] = static_cast<int>(std::clamp(b + kKeyCenter, 0.0, 65535.0));
    if (hi[i] < lo[i]) return v;
  }
  v.dims_ = Eigen::Vector3i(hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1);
  v.origin_key_ = octomap::OcTreeKey(static_cast<octomap::key_type>(lo[0]),
                                     static_cast<octomap::key_type>(lo[1]),
                                     static_cast<octomap::key_type>(lo[2]));
  v.cells_.assign(static_cast<std::size_t>(v.dims_.x()) * v.dims_.y() * v.dims_.z(),
                  static_cast<std::uint8_t>(VoxelState::kUnknown));
  const octomap::OcTree& tree = map.octree();
  if (tree.getRoot() != nullptr) {
    Filler f{tree, {lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]},
             {v.dims_.x(), v.dims_.y(), v.dims_.z()}, v.cells_.data()};
    f.visit(tree.getRoot(), 0, 0, 0, 0);
  }
  return v;
}

DenseView DenseView::of_known(const OccupancyMap& map) {
  Box b;
  if (!map.known_bounds(b.min, b.max)) {
    DenseView v;
    v.resolution_ = map.resolution();
    return v;
  }
  return of(map, b);
}

Eigen::Vector3d DenseView::origin() const {
  return Eigen::Vector3d((origin_key_.k[0] - kKeyCenter) * resolution_,
                         (origin_key_.k[1] - kKeyCenter) * resolution_,
                         (origin_key_.k[2] - kKeyCenter) * resolution_);
}

Eigen::Vector3d DenseView::center(int x, int y, int z) const {
  return Eigen::Vector3d((origin_key_.k[0] - kKeyCenter + x + 0.5) * resolution_,
                         (origin_key_.k[1] - kKeyCenter + y + 0.5) * resolution_,
                         (origin_key_.k[2] - kKeyCenter + z + 0.5) * resolution_);
}

Eigen::Vector3i DenseView::voxel_of(const Eigen::Vector3d& p) const {
  Eigen::Vector3i v;
  for (int i = 0; i < 3; ++i) {
    const double k = std::floor(p[i] / resolution_) + kKeyCenter - origin_key_.k[i];
    v[i] = std::isfinite(k) ? static_cast<int>(std::clamp(k, -1.0, 65536.0)) : -1;
  }
  return v;
}

octomap::OcTreeKey DenseView::key(int x, int y, int z) const {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(origin_key_.k[0] + x),
                            static_cast<octomap::key_type>(origin_key_.k[1] + y),
                            static_cast<octomap::key_type>(origin_key_.k[2] + z));
}

namespace {

// mask[x] = 1 where row[x] is not free and a 6-neighbour is; rows outside the view are given
// as a row of unknown voxels. Branch-free so that it vectorises.
void boundary_row(const std::uint8_t* __restrict row, const std::uint8_t* __restrict ym,
                  const std::uint8_t* __restrict yp, const std::uint8_t* __restrict zm,
                  const std::uint8_t* __restrict zp, int nx, std::uint8_t* __restrict mask) {
  constexpr std::uint8_t kF = static_cast<std::uint8_t>(VoxelState::kFree);
  auto at = [&](int x) {
    const int left = x > 0 ? row[x - 1] == kF : 0;
    const int right = x + 1 < nx ? row[x + 1] == kF : 0;
    return static_cast<std::uint8_t>((row[x] != kF) & (left | right | (ym[x] == kF) |
                                                       (yp[x] == kF) | (zm[x] == kF) |
                                                       (zp[x] == kF)));
  };
  mask[0] = at(0);
  for (int x = 1; x + 1 < nx; ++x) {
    mask[x] = static_cast<std::uint8_t>(
        (row[x] != kF) & ((row[x - 1] == kF) | (row[x + 1] == kF) | (ym[x] == kF) |
                          (yp[x] == kF) | (zm[x] == kF) | (zp[x] == kF)));
  }
  if (nx > 1) mask[nx - 1] = at(nx - 1);
}

}  // namespace

std::vector<Eigen::Vector3i> boundary_voxels(const DenseView& view) {
  std::vector<Eigen::Vector3i> out;
  const int nx = view.dims().x(), ny = view.dims().y(), nz = view.dims().z();
  if (nx <= 0 || ny <= 0 || nz <= 0) return out;
  const std::uint8_t* c = view.cells().data();
  const std::size_t sy = static_cast<std::size_t>(nx), sz = sy * ny;
  const std::vector<std::uint8_t> unknown_row(sy + 8, static_cast<std::uint8_t>(VoxelState::kUnknown));
  std::vector<std::uint8_t> mask(sy + 8, 0);
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      const std::uint8_t* row = c + z * sz + y * sy;
      boundary_row(row, y > 0 ? row - sy : unknown_row.data(),
                   y + 1 < ny ? row + sy : unknown_row.data(),
                   z > 0 ? row - sz : unknown_row.data(),
                   z + 1 < nz ? row + sz : unknown_row.data(), nx, mask.data());
      // collect the set bytes, a word at a time (boundary voxels are sparse)
      for (int x = 0; x < nx; x += 8) {
        std::uint64_t word;
        std::memcpy(&word, mask.data() + x, sizeof word);
        if (word == 0) continue;
        for (int k = x; k < std::min(nx, x + 8); ++k)
          if (mask[k]) out.emplace_back(k, y, z);
      }
    }
  }
  return out;
}

}  // namespace vsearch::world
