// The only translation unit with PCL headers: voxel grid, then radius outlier removal (ours, and
// PCL's own as the reference).
#include "vsearch/world_model/cloud_filter.hpp"

#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace vsearch::world {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// The finite input points as a PCL cloud, then pcl::VoxelGrid (the reference; buffers reused
// per thread so a frame does not fault in fresh pages).
const Cloud& voxel_grid_pcl(const std::vector<Eigen::Vector3f>& points, double leaf_size,
                            CloudFilterStats& st) {
  thread_local Cloud::Ptr in = std::make_shared<Cloud>();
  thread_local Cloud down;
  st.input = points.size();
  in->clear();
  in->reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) in->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  in->is_dense = true;  // non-finite points dropped above
  const Cloud* out = in.get();
  if (leaf_size > 0.0 && !in->empty()) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    const float leaf = static_cast<float>(leaf_size);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setDownsampleAllData(false);  // xyz is all there is
    grid.setInputCloud(in);
    grid.filter(down);
    down.is_dense = true;
    out = &down;
  }
  st.after_voxel_grid = out->size();
  return *out;
}

std::vector<Eigen::Vector3f> to_vectors(const Cloud& c) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(c.size());
  for (const auto& p : c.points) out.emplace_back(p.x, p.y, p.z);
  return out;
}

// The voxel grid of pcl::VoxelGrid (the centroid of each leaf, leaves in its order: z, then y,
// then x; a leaf is floor(coordinate / leaf) in float, as PCL computes it) without its copy into a
// PCL cloud and its sort of (leaf, point) pairs: leaf numbers relative to the cloud's box, a
// counting sort of 16 bits a pass (stable, so each leaf's points are summed in input order; PCL's
// sort is not stable, so a centroid may differ from PCL's in its last bit). A box of more than
// 2^32 leaves (where PCL gives up beyond 2^31 and returns the input) sorts 64-bit numbers.
std::vector<Eigen::Vector3f> voxel_grid(const std::vector<Eigen::Vector3f>& points, double leaf_size,
                                        CloudFilterStats& st) {
  st.input = points.size();
  const bool grid = leaf_size > 0.0;
  const float inv = grid ? 1.0f / static_cast<float>(leaf_size) : 0.0f;  // PCL's inverse_leaf_size_
  // Each finite point's leaf (clamped far beyond any map) and the box of leaves.
  constexpr float kLimit = 1e9f;
  auto leaf_of = [&](float v) {
    const float f = std::clamp(v * inv, -kLimit, kLimit);
    const std::int32_t i = static_cast<std::int32_t>(f);
    return i - (f < static_cast<float>(i));
  };
  thread_local std::vector<std::uint32_t> order, order_tmp;
  thread_local std::vector<std::int32_t> ijk;
  order.clear();
  ijk.clear();
  std::int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite()) continue;
    order.push_back(static_cast<std::uint32_t>(i));
    for (int a = 0; a < 3; ++a) {
      const std::int32_t l = leaf_of(p[a]);
      ijk.push_back(l);
      lo[a] = std::min(lo[a], l);
      hi[a] = std::max(hi[a], l);
    }
  }
  const std::size_t n = order.size();
  std::vector<Eigen::Vector3f> out;
  if (!grid || n == 0) {
    out.reserve(n);
    for (const std::uint32_t i : order) out.push_back(points[i]);
    st.after_voxel_grid = out.size();
    return out;
  }
  std::uint64_t span[3];
  for (int a = 0; a < 3; ++a)
    span[a] = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi[a]) - lo[a]) + 1;
  const bool narrow = span[0] * span[1] * span[2] <= (1ULL << 32);
  thread_local std::vector<std::uint64_t> keys, keys_tmp;
  keys.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint64_t x = static_cast<std::uint64_t>(static_cast<std::int64_t>(ijk[3 * j]) - lo[0]);
    const std::uint64_t y = static_cast<std::uint64_t>(static_cast<std::int64_t>(ijk[3 * j + 1]) - lo[1]);
    const std::uint64_t z = static_cast<std::uint64_t>(static_cast<std::int64_t>(ijk[3 * j + 2]) - lo[2]);
    keys[j] = narrow ? x + span[0] * (y + span[1] * z) : (z << 42) | (y << 21) | x;
  }
  keys_tmp.resize(n);
  order_tmp.resize(n);
  if (narrow) {  // one pass when the box has at most 2^16 leaves
    thread_local std::vector<std::uint32_t> count;
    const int passes = span[0] * span[1] * span[2] <= (1ULL << 16) ? 1 : 2;
    for (int pass = 0; pass < passes; ++pass) {
      const int shift = 16 * pass;
      count.assign(65537, 0);
      for (std::size_t j = 0; j < n; ++j) ++count[((keys[j] >> shift) & 0xFFFF) + 1];
      for (std::size_t b = 1; b < count.size(); ++b) count[b] += count[b - 1];
      for (std::size_t j = 0; j < n; ++j) {
        const std::uint32_t at = count[(keys[j] >> shift) & 0xFFFF]++;
        keys_tmp[at] = keys[j];
        order_tmp[at] = order[j];
      }
      keys.swap(keys_tmp);
      order.swap(order_tmp);
    }
  } else {
    thread_local std::vector<std::uint32_t> by;
    by.resize(n);
    for (std::uint32_t j = 0; j < n; ++j) by[j] = j;
    std::stable_sort(by.begin(), by.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
    for (std::size_t j = 0; j < n; ++j) {
      keys_tmp[j] = keys[by[j]];
      order_tmp[j] = order[by[j]];
    }
    keys.swap(keys_tmp);
    order.swap(order_tmp);
  }
  out.reserve(n / 8 + 16);
  for (std::size_t b = 0; b < n;) {
    std::size_t e = b;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (; e < n && keys[e] == keys[b]; ++e) sum += points[order[e]];
    out.push_back(sum / static_cast<float>(e - b));
    b = e;
  }
  st.after_voxel_grid = out.size();
  return out;
}

// Keeps the points with at least min_neighbors others within radius: the criterion of
// pcl::RadiusOutlierRemoval on a dense cloud (the k = min_neighbors + 1 nearest, the point
// itself included, all within radius; float squared distances as FLANN's L2_Simple).
std::vector<Eigen::Vector3f> radius_outlier_removal(const std::vector<Eigen::Vector3f>& c, double radius,
                                                    int min_neighbors) {
  const std::size_t n = c.size();
  const double inv = 1.0 / radius;
  const double r2 = radius * radius;
  constexpr int kBias = 1 << 20;
  auto cell_of = [&](const Eigen::Vector3f& p, int(&ijk)[3]) {
    const float v[3] = {p.x(), p.y(), p.z()};
    for (int a = 0; a < 3; ++a) {
      const double q = std::floor(static_cast<double>(v[a]) * inv);
      ijk[a] = static_cast<int>(std::clamp(q, -kBias + 2.0, kBias - 2.0));
    }
  };
  auto code_of = [&](int i, int j, int k) {
    return (static_cast<std::uint64_t>(i + kBias) << 42) |
           (static_cast<std::uint64_t>(j + kBias) << 21) | static_cast<std::uint64_t>(k + kBias);
  };
  // points sorted by cell; each cell's range found through an open-addressing table
  thread_local std::vector<std::pair<std::uint64_t, std::uint32_t>> order;
  order.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    int ijk[3];
    cell_of(c[i], ijk);
    order[i] = {code_of(ijk[0], ijk[1], ijk[2]), i};
  }
  std::sort(order.begin(), order.end());
  struct Slot {
    std::uint64_t code = ~0ULL;
    std::uint32_t begin = 0, end = 0;
  };
  std::size_t cap = 64;
  while (cap < 2 * n) cap <<= 1;
  thread_local std::vector<Slot> table;
  table.assign(cap, Slot{});
  auto slot_of = [&](std::uint64_t code) {
    std::size_t h = (code * 0x9E3779B97F4A7C15ULL >> 17) & (cap - 1);
    while (table[h].code != ~0ULL && table[h].code != code) h = (h + 1) & (cap - 1);
    return h;
  };
  for (std::uint32_t b = 0; b < n;) {
    std::uint32_t e = b + 1;
    while (e < n && order[e].first == order[b].first) ++e;
    Slot& s = table[slot_of(order[b].first)];
    s = {order[b].first, b, e};
    b = e;
  }
  static const int kOffsets[27][3] = {
      {0, 0, 0},   {-1, 0, 0},  {1, 0, 0},   {0, -1, 0},  {0, 1, 0},   {0, 0, -1},  {0, 0, 1},
      {-1, -1, 0}, {-1, 1, 0},  {1, -1, 0},  {1, 1, 0},   {-1, 0, -1}, {-1, 0, 1},  {1, 0, -1},
      {1, 0, 1},   {0, -1, -1}, {0, -1, 1},  {0, 1, -1},  {0, 1, 1},   {-1, -1, -1}, {-1, -1, 1},
      {-1, 1, -1}, {-1, 1, 1},  {1, -1, -1}, {1, -1, 1},  {1, 1, -1},  {1, 1, 1}};
  std::vector<Eigen::Vector3f> out;
  out.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = c[i];
    int ijk[3];
    cell_of(p, ijk);
    int found = 0;
    for (const auto& o : kOffsets) {
      const Slot& s = table[slot_of(code_of(ijk[0] + o[0], ijk[1] + o[1], ijk[2] + o[2]))];
      if (s.code == ~0ULL) continue;
      for (std::uint32_t k = s.begin; k < s.end && found < min_neighbors; ++k) {
        const std::uint32_t j = order[k].second;
        if (j == i) continue;
        const Eigen::Vector3f& q = c[j];
        float d2 = 0.0f;
        const float dx = p.x() - q.x(), dy = p.y() - q.y(), dz = p.z() - q.z();
        d2 += dx * dx;
        d2 += dy * dy;
        d2 += dz * dz;
        if (static_cast<double>(d2) <= r2) ++found;
      }
      if (found >= min_neighbors) break;
    }
    if (found >= min_neighbors) out.push_back(p);
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector3f> filter_cloud(const std::vector<Eigen::Vector3f>& points,
                                          const CloudFilterParams& params,
                                          CloudFilterStats* stats) {
  CloudFilterStats st;
  std::vector<Eigen::Vector3f> down = voxel_grid(points, params.leaf_size, st);
  std::vector<Eigen::Vector3f> out;
  if (params.outlier_min_neighbors > 0 && params.outlier_radius > 0.0 && !down.empty())
    out = radius_outlier_removal(down, params.outlier_radius, params.outlier_min_neighbors);
  else
    out = std::move(down);
  st.after_outlier_removal = out.size();
  if (stats) *stats = st;
  return out;
}

std::vector<Eigen::Vector3f> filter_cloud_pcl(const std::vector<Eigen::Vector3f>& points,
                                              const CloudFilterParams& params,
                                              CloudFilterStats* stats) {
  CloudFilterStats st;
  auto down = std::make_shared<Cloud>(voxel_grid_pcl(points, params.leaf_size, st));
  Cloud kept;
  if (params.outlier_min_neighbors > 0 && params.outlier_radius > 0.0 && !down->empty()) {
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> ror;
    ror.setInputCloud(down);
    ror.setRadiusSearch(params.outlier_radius);
    ror.setMinNeighborsInRadius(params.outlier_min_neighbors);
    ror.filter(kept);
  } else {
    kept = *down;
  }
  st.after_outlier_removal = kept.size();
  if (stats) *stats = st;
  return to_vectors(kept);
}

}  // namespace vsearch::world
