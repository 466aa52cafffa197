// OccupancyMap: state queries, the batched cloud insertion, deltas and comparisons.
// (.bt I/O lives in bt_io.cpp.)
#include "vsearch/world_model/occupancy_map.hpp"

#include "tree_walk.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace vsearch::world {

using octomap::OcTree;
using octomap::OcTreeKey;
using octomap::OcTreeNode;
using octomap::point3d;

namespace detail {

struct RayEnd {
  OcTreeKey end_key;
  point3d end;
};

void radix_sort(std::vector<WalkItem>& items, std::vector<WalkItem>& tmp) {
  const std::size_t n = items.size();
  if (n < 2) return;
  constexpr int kPasses = 6;  // 48-bit codes, 8-bit digits
  std::vector<std::uint32_t> hist(kPasses * 256, 0);
  for (const WalkItem& it : items) {
    for (int p = 0; p < kPasses; ++p) ++hist[p * 256 + ((it.code >> (8 * p)) & 0xFF)];
  }
  tmp.resize(n);
  WalkItem* src = items.data();
  WalkItem* dst = tmp.data();
  for (int p = 0; p < kPasses; ++p) {
    std::uint32_t* h = &hist[p * 256];
    const std::uint32_t first = h[(src[0].code >> (8 * p)) & 0xFF];
    if (first == n) continue;  // every item has this digit
    std::uint32_t sum = 0;
    for (int b = 0; b < 256; ++b) {
      const std::uint32_t c = h[b];
      h[b] = sum;
      sum += c;
    }
    for (std::size_t i = 0; i < n; ++i) dst[h[(src[i].code >> (8 * p)) & 0xFF]++] = src[i];
    std::swap(src, dst);
  }
  if (src != items.data()) std::copy(src, src + n, items.data());
}

}  // namespace detail

// Buffers reused by insert_cloud: one stamp per voxel of the frame's key box (marked in this
// frame when >= gen_free, an endpoint when == gen_hit), the rays, a hash set that
// deduplicates free-only rays, and the update list.
struct OccupancyMap::Scratch {
  std::vector<std::uint16_t> stamp;
  std::uint16_t generation = 0;
  std::vector<detail::RayEnd> hit_rays, free_rays;
  std::vector<std::uint64_t> free_set;
  std::vector<detail::WalkItem> items, tmp;
};

namespace {

void apply_params(OcTree& tree, const MapParams& p) {
  tree.setProbHit(p.prob_hit);
  tree.setProbMiss(p.prob_miss);
  tree.setClampingThresMin(p.clamp_min);
  tree.setClampingThresMax(p.clamp_max);
  tree.setOccupancyThres(p.occupancy_threshold);
}

constexpr int kTreeDepth = 16;
// Beyond this many voxels in a frame's box insert_cloud uses a hash map instead of stamps.
constexpr std::size_t kMaxStampCells = std::size_t{1} << 25;

// Calls f(node, depth, index_key) for every leaf (pruned or not) of the subtree.
template <class F>
void for_each_leaf(const OcTree& tree, const OcTreeNode* node, int depth, const OcTreeKey& base,
                   F& f) {
  if (!tree.nodeHasChildren(node)) {
    f(node, depth, base);
    return;
  }
  const unsigned half = 1u << (kTreeDepth - 1 - depth);
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    OcTreeKey k = base;
    if (i & 1) k.k[0] = static_cast<octomap::key_type>(k.k[0] + half);
    if (i & 2) k.k[1] = static_cast<octomap::key_type>(k.k[1] + half);
    if (i & 4) k.k[2] = static_cast<octomap::key_type>(k.k[2] + half);
    for_each_leaf(tree, tree.getNodeChild(node, i), depth + 1, k, f);
  }
}

template <class F>
void for_each_leaf(const OcTree& tree, F&& f) {
  if (tree.getRoot() == nullptr) return;
  for_each_leaf(tree, tree.getRoot(), 0, OcTreeKey(0, 0, 0), f);
}

// The incremental phase of OcTree::computeRayKeys (same arithmetic, hence the same voxels) over
// the stamp box: marks each voxel after the origin's up to, not including, the end voxel.
// Keys stay within one voxel of the
// segment's box (a step past the end voxel's plane starts beyond the end point, so the length
// test stops the ray), max_steps only guards against pathological arithmetic.
void free_walk(std::ptrdiff_t end_idx, std::ptrdiff_t idx, const OcTreeKey& origin_key,
               const int step[3], const std::ptrdiff_t dstep[3], const double t_max[3],
               const double t_delta[3], float length, int max_steps, std::uint16_t* stamp,
               std::size_t cells, std::uint16_t gen_free, std::vector<detail::WalkItem>& items) {
  int cur[3] = {origin_key.k[0], origin_key.k[1], origin_key.k[2]};
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  const double dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
  const double len = length;
  for (int n = max_steps; n > 0; --n) {
    // dim = argmin(t_max) with computeRayKeys' tie-breaking
    int dim;
    if (tx < ty) dim = tx < tz ? 0 : 2;
    else dim = ty < tz ? 1 : 2;
    cur[dim] += step[dim];
    idx += dstep[dim];
    if (dim == 0) tx += dx;
    else if (dim == 1) ty += dy;
    else tz += dz;
    if (idx == end_idx) return;
    const double dist = std::min(std::min(tx, ty), tz);
    if (dist > len) return;
    if (static_cast<std::size_t>(idx) >= cells) return;  // cannot happen (see above)
    if (stamp[idx] < gen_free) {
      stamp[idx] = gen_free;
      items.push_back({detail::morton(OcTreeKey(static_cast<octomap::key_type>(cur[0]),
                                                static_cast<octomap::key_type>(cur[1]),
                                                static_cast<octomap::key_type>(cur[2]))),
                       0, 0});
    }
  }
}

// Steps 3 and 4 of insert_cloud on the stamp box at lo (nx * ny * ... cells): a voxel is marked
// in this frame when its stamp is >= gen_free, an endpoint when it is gen_free + 1.
void collect_dense(const OcTree& tree, const point3d& origin, const OcTreeKey& origin_key,
                   const int lo[3], std::ptrdiff_t nx, std::ptrdiff_t ny, std::size_t cells,
                   std::uint16_t* stamp, std::uint16_t gen_free, std::vector<detail::RayEnd>& hit_rays,
                   const std::vector<detail::RayEnd>& free_rays,
                   std::vector<detail::WalkItem>& items) {
  const std::uint16_t gen_hit = static_cast<std::uint16_t>(gen_free + 1);
  const std::ptrdiff_t stride[3] = {1, nx, nx * ny};
  auto index_of = [&](const OcTreeKey& k) {
    return (k.k[0] - lo[0]) * stride[0] + (k.k[1] - lo[1]) * stride[1] +
           (k.k[2] - lo[2]) * stride[2];
  };

  // 3. Endpoints first: an endpoint voxel wins over any free pass in this view.
  std::size_t n_hit = 0;
  for (const auto& r : hit_rays) {
    std::uint16_t& st = stamp[index_of(r.end_key)];
    if (st == gen_hit) continue;  // same voxel as an earlier point: same ray
    st = gen_hit;
    items.push_back({detail::morton(r.end_key), 1, 0});
    hit_rays[n_hit++] = r;
  }
  hit_rays.resize(n_hit);

  // 4. Free space: the voxels each ray passes, from its origin voxel to (excluding) its end
  //    voxel, cast like OcTree::computeRayKeys (same arithmetic, hence the same voxels).
  const double res = tree.getResolution();
  const std::ptrdiff_t origin_idx = index_of(origin_key);
  auto cast = [&](const point3d& end, const OcTreeKey& end_key) {
    if (end_key == origin_key) return;
    if (stamp[origin_idx] < gen_free) {
      stamp[origin_idx] = gen_free;
      items.push_back({detail::morton(origin_key), 0, 0});
    }
    point3d direction = end - origin;
    const float length = static_cast<float>(direction.norm());
    direction /= length;
    int step[3];
    double t_max[3], t_delta[3];
    std::ptrdiff_t dstep[3];
    int manhattan = 0;
    for (int i = 0; i < 3; ++i) {
      step[i] = direction(i) > 0.0 ? 1 : (direction(i) < 0.0 ? -1 : 0);
      dstep[i] = step[i] * stride[i];
      manhattan += std::abs(static_cast<int>(end_key.k[i]) - static_cast<int>(origin_key.k[i]));
      if (step[i] != 0) {
        double border = tree.keyToCoord(origin_key.k[i]);
        border += static_cast<float>(step[i] * res * 0.5);
        t_max[i] = (border - origin(i)) / direction(i);
        t_delta[i] = res / std::fabs(direction(i));
      } else {
        t_max[i] = std::numeric_limits<double>::max();
        t_delta[i] = std::numeric_limits<double>::max();
      }
    }
    free_walk(index_of(end_key), origin_idx, origin_key, step, dstep, t_max, t_delta, length,
              manhattan + 4, stamp, cells, gen_free, items);
  };
  for (const auto& r : hit_rays) cast(r.end, r.end_key);
  for (const auto& r : free_rays) cast(r.end, r.end_key);
}

// The same for a box too large for stamps (a cloud without max_range spread over a large
// space): OcTree::computeRayKeys into a hash map.
void collect_sparse(const OcTree& tree, const point3d& origin,
                    const std::vector<detail::RayEnd>& hit_rays,
                    const std::vector<detail::RayEnd>& free_rays,
                    std::vector<detail::WalkItem>& items) {
  std::unordered_map<OcTreeKey, bool, OcTreeKey::KeyHash> marked;  // key -> endpoint
  for (const auto& r : hit_rays) marked[r.end_key] = true;
  octomap::KeyRay ray;
  for (const auto* rays : {&hit_rays, &free_rays}) {
    for (const auto& r : *rays) {
      if (!tree.computeRayKeys(origin, r.end, ray)) continue;
      for (const auto& k : ray) marked.emplace(k, false);
    }
  }
  for (const auto& [k, hit] : marked) items.push_back({detail::morton(k), hit ? 1u : 0u, 0});
}

// Grows [lo, hi] (inclusive keys) by the leaves under node; skips subtrees the box holds.
void grow_bounds(const OcTree& tree, const OcTreeNode* node, int depth, int bx, int by, int bz,
                 int (&lo)[3], int (&hi)[3]) {
  const int size = 1 << (kTreeDepth - depth);
  if (bx >= lo[0] && by >= lo[1] && bz >= lo[2] && bx + size - 1 <= hi[0] &&
      by + size - 1 <= hi[1] && bz + size - 1 <= hi[2])
    return;
  if (!tree.nodeHasChildren(node)) {
    const int b[3] = {bx, by, bz};
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], b[i]);
      hi[i] = std::max(hi[i], b[i] + size - 1);
    }
    return;
  }
  const int half = size >> 1;
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    grow_bounds(tree, tree.getNodeChild(node, i), depth + 1, bx + ((i & 1) ? half : 0),
                by + ((i & 2) ? half : 0), bz + ((i & 4) ? half : 0), lo, hi);
  }
}

// Every finest voxel under node is known with log-odds v.
bool subtree_uniform(const OcTree& tree, const OcTreeNode* node, int depth, float v) {
  if (!tree.nodeHasChildren(node)) return node->getLogOdds() == v;
  if (depth >= kTreeDepth) return false;
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) return false;
    if (!subtree_uniform(tree, tree.getNodeChild(node, i), depth + 1, v)) return false;
  }
  return true;
}

bool same_subtree(const OcTree& ta, const OcTreeNode* a, const OcTree& tb, const OcTreeNode* b,
                  int depth) {
  const bool ca = ta.nodeHasChildren(a), cb = tb.nodeHasChildren(b);
  if (!ca && !cb) return a->getLogOdds() == b->getLogOdds();
  if (!ca) return subtree_uniform(tb, b, depth, a->getLogOdds());
  if (!cb) return subtree_uniform(ta, a, depth, b->getLogOdds());
  for (unsigned i = 0; i < 8; ++i) {
    const bool ea = ta.nodeChildExists(a, i), eb = tb.nodeChildExists(b, i);
    if (ea != eb) return false;
    if (ea && !same_subtree(ta, ta.getNodeChild(a, i), tb, tb.getNodeChild(b, i), depth + 1))
      return false;
  }
  return true;
}

}  // namespace

OccupancyMap::OccupancyMap(const MapParams& params)
    : params_(params), tree_(std::make_unique<OcTree>(params.resolution)),
      scratch_(std::make_unique<Scratch>()) {
  if (!(params.resolution > 0.0) || !std::isfinite(params.resolution))
    throw std::invalid_argument("OccupancyMap: resolution must be positive and finite");
  apply_params(*tree_, params_);
}

OccupancyMap::OccupancyMap(const OccupancyMap& other)
    : params_(other.params_), tree_(std::make_unique<OcTree>(*other.tree_)),
      version_(other.version_), scratch_(std::make_unique<Scratch>()) {}

OccupancyMap& OccupancyMap::operator=(const OccupancyMap& other) {
  if (this != &other) {
    params_ = other.params_;
    tree_ = std::make_unique<OcTree>(*other.tree_);
    version_ = other.version_;
    if (!scratch_) scratch_ = std::make_unique<Scratch>();
  }
  return *this;
}

OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;
OccupancyMap::~OccupancyMap() = default;

VoxelState OccupancyMap::state(const OcTreeKey& key) const {
  const OcTreeNode* n = tree_->search(key);
  if (n == nullptr) return VoxelState::kUnknown;
  return tree_->isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree;
}

VoxelState OccupancyMap::state_at(const Eigen::Vector3d& p) const {
  const auto k = key_of(p);
  return k ? state(*k) : VoxelState::kUnknown;
}

std::optional<OcTreeKey> OccupancyMap::key_of(const Eigen::Vector3d& p) const {
  OcTreeKey k;
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) return std::nullopt;
  if (!tree_->coordToKeyChecked(p.x(), p.y(), p.z(), k)) return std::nullopt;
  return k;
}

Eigen::Vector3d OccupancyMap::center_of(const OcTreeKey& key) const {
  return {tree_->keyToCoord(key.k[0]), tree_->keyToCoord(key.k[1]), tree_->keyToCoord(key.k[2])};
}

MapDelta OccupancyMap::insert_cloud(const Eigen::Vector3d& origin_d,
                                    const std::vector<Eigen::Vector3f>& points, double max_range,
                                    const std::vector<Eigen::Vector3f>& free_ends) {
  OcTree& tree = *tree_;
  Scratch& s = *scratch_;
  MapDelta delta;
  delta.base_version = version_;
  delta.resolution = params_.resolution;

  const point3d origin(static_cast<float>(origin_d.x()), static_cast<float>(origin_d.y()),
                       static_cast<float>(origin_d.z()));
  OcTreeKey origin_key;
  if (!origin_d.allFinite() || !tree.coordToKeyChecked(origin, origin_key))
    throw std::invalid_argument("insert_cloud: sensor origin outside the octree");

  // 1. Ray ends, as OcTree::insertPointCloud(..., discretize=true) makes them: each point moves
  //    to its voxel's centre; a ray longer than max_range ends there and marks free space only.
  s.hit_rays.clear();
  s.free_rays.clear();
  int lo[3] = {origin_key.k[0], origin_key.k[1], origin_key.k[2]};
  int hi[3] = {lo[0], lo[1], lo[2]};
  auto grow = [&](const OcTreeKey& k) {
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min<int>(lo[i], k.k[i]);
      hi[i] = std::max<int>(hi[i], k.k[i]);
    }
  };
  // free-only rays: one per discretised end (open-addressing set of Morton codes + 1)
  std::size_t cap = 64;
  while (cap < 2 * (free_ends.size() + points.size() / 8 + 1)) cap <<= 1;
  bool free_set_ready = false;
  auto free_once = [&](const OcTreeKey& k) {
    if (!free_set_ready) {
      s.free_set.assign(cap, 0);
      free_set_ready = true;
    }
    if (s.free_rays.size() * 2 + 2 > s.free_set.size()) {  // grow and rehash
      std::vector<std::uint64_t> old;
      old.swap(s.free_set);
      s.free_set.assign(old.size() * 2, 0);
      for (std::uint64_t v : old) {
        if (v == 0) continue;
        std::size_t m = s.free_set.size() - 1, h = (v * 0x9E3779B97F4A7C15ULL >> 20) & m;
        while (s.free_set[h] != 0) h = (h + 1) & m;
        s.free_set[h] = v;
      }
    }
    const std::uint64_t v = detail::morton(k) + 1;
    const std::size_t m = s.free_set.size() - 1;
    std::size_t h = (v * 0x9E3779B97F4A7C15ULL >> 20) & m;
    while (s.free_set[h] != 0) {
      if (s.free_set[h] == v) return false;
      h = (h + 1) & m;
    }
    s.free_set[h] = v;
    return true;
  };
  auto add_ray = [&](const Eigen::Vector3f& pf, bool can_hit) {
    if (!pf.allFinite()) return;
    OcTreeKey k;
    if (!tree.coordToKeyChecked(point3d(pf.x(), pf.y(), pf.z()), k)) return;
    const point3d p = tree.keyToCoord(k);
    const bool in_range = max_range < 0.0 || (p - origin).norm() <= max_range;
    if (can_hit && in_range) {
      s.hit_rays.push_back({k, p});
      grow(k);
      return;
    }
    point3d end = p;
    if (!in_range) end = origin + (p - origin).normalized() * static_cast<float>(max_range);
    OcTreeKey ek;
    if (!tree.coordToKeyChecked(end, ek)) return;
    if (!free_once(k)) return;
    s.free_rays.push_back({ek, end});
    grow(ek);
  };
  for (const auto& p : points) add_ray(p, true);
  for (const auto& p : free_ends) add_ray(p, false);

  // 2. Stamp box: every key of a ray lies between the origin's and its end's (padded).
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::max(0, lo[i] - 2);
    hi[i] = std::min(65535, hi[i] + 2);
  }
  const std::ptrdiff_t nx = hi[0] - lo[0] + 1, ny = hi[1] - lo[1] + 1, nz = hi[2] - lo[2] + 1;
  const std::size_t cells = static_cast<std::size_t>(nx * ny * nz);
  s.items.clear();
  s.items.reserve(s.hit_rays.size() * 8 + 1024);
  if (cells > kMaxStampCells) {
    collect_sparse(tree, origin, s.hit_rays, s.free_rays, s.items);
  } else {
    if (s.stamp.size() < cells) s.stamp.resize(cells, 0);
    if (s.generation >= std::numeric_limits<std::uint16_t>::max() - 4) {
      std::fill(s.stamp.begin(), s.stamp.end(), 0);
      s.generation = 0;
    }
    s.generation = static_cast<std::uint16_t>(s.generation + 2);
    collect_dense(tree, origin, origin_key, lo, nx, ny, cells, s.stamp.data(), s.generation,
                  s.hit_rays, s.free_rays, s.items);
  }

  // 5. One update per voxel, in Morton order, inner nodes refreshed along the touched paths.
  detail::radix_sort(s.items, s.tmp);
  const float hit_log = tree.getProbHitLog(), miss_log = tree.getProbMissLog();
  const float cmin = tree.getClampingThresMinLog(), cmax = tree.getClampingThresMaxLog();
  const float occ = tree.getOccupancyThresLog();
  delta.voxels.reserve(s.items.size());
  auto decide = [&](const OcTreeKey& key, bool known, float old, std::uint32_t hit, float& out) {
    const float upd = hit ? hit_log : miss_log;
    if (known && ((upd >= 0 && old >= cmax) || (upd <= 0 && old <= cmin))) return false;
    float v = (known ? old : 0.0f) + upd;
    v = std::min(std::max(v, cmin), cmax);
    if (known && v == old) return false;
    out = v;
    const VoxelState ns = v >= occ ? VoxelState::kOccupied : VoxelState::kFree;
    delta.voxels.push_back({key, v, ns});
    if (!known || (old >= occ) != (v >= occ)) ++delta.state_changes;
    delta.newly_known += !known;
    return true;
  };
  detail::walk_sorted(tree, s.items, decide);

  version_++;
  delta.version = version_;
  return delta;
}

void OccupancyMap::apply_delta(const MapDelta& delta) {
  if (delta.base_version != version_) {
    std::ostringstream msg;
    msg << "apply_delta: delta from version " << delta.base_version << " to " << delta.version
        << " does not apply to map version " << version_;
    throw std::invalid_argument(msg.str());
  }
  if (delta.resolution != 0.0 && std::fabs(delta.resolution - params_.resolution) > 1e-9) {
    std::ostringstream msg;
    msg << "apply_delta: delta resolution " << delta.resolution << " != map resolution "
        << params_.resolution;
    throw std::invalid_argument(msg.str());
  }
  Scratch& s = *scratch_;
  s.items.clear();
  s.items.reserve(delta.voxels.size());
  for (std::uint32_t i = 0; i < delta.voxels.size(); ++i)
    s.items.push_back({detail::morton(delta.voxels[i].key), i, 0});
  detail::radix_sort(s.items, s.tmp);  // stable: a repeated key ends with its last value
  auto decide = [&](const OcTreeKey&, bool known, float old, std::uint32_t i, float& out) {
    out = delta.voxels[i].log_odds;
    return !known || old != out;
  };
  detail::walk_sorted(*tree_, s.items, decide);
  version_ = delta.version;
}

std::size_t OccupancyMap::count(VoxelState st) const {
  std::size_t n_free = 0, n_occ = 0;
  for_each_leaf(*tree_, [&](const OcTreeNode* node, int depth, const OcTreeKey&) {
    const std::size_t n = std::size_t{1} << (3 * (kTreeDepth - depth));
    if (tree_->isNodeOccupied(node)) n_occ += n;
    else n_free += n;
  });
  if (st == VoxelState::kFree) return n_free;
  if (st == VoxelState::kOccupied) return n_occ;
  Eigen::Vector3d mn, mx;
  if (!known_bounds(mn, mx)) return 0;
  const Eigen::Vector3d ext = (mx - mn) / params_.resolution;
  const std::size_t box = static_cast<std::size_t>(std::llround(ext.x())) *
                          static_cast<std::size_t>(std::llround(ext.y())) *
                          static_cast<std::size_t>(std::llround(ext.z()));
  return box - n_free - n_occ;
}

bool OccupancyMap::known_bounds(Eigen::Vector3d& min, Eigen::Vector3d& max) const {
  int lo[3] = {1 << 16, 1 << 16, 1 << 16}, hi[3] = {-1, -1, -1};
  if (tree_->getRoot() != nullptr) grow_bounds(*tree_, tree_->getRoot(), 0, 0, 0, 0, lo, hi);
  if (hi[0] < 0) return false;
  const double res = params_.resolution;
  constexpr int c = 1 << (kTreeDepth - 1);  // key of coordinate 0
  for (int i = 0; i < 3; ++i) {
    min[i] = (lo[i] - c) * res;
    max[i] = (hi[i] + 1 - c) * res;
  }
  return true;
}

void OccupancyMap::prune() { tree_->prune(); }

bool OccupancyMap::same_voxels(const OccupancyMap& other) const {
  if (std::fabs(params_.resolution - other.params_.resolution) > 1e-12) return false;
  const OcTreeNode* a = tree_->getRoot();
  const OcTreeNode* b = other.tree_->getRoot();
  if (a == nullptr || b == nullptr) {
    // an empty tree equals a tree without known voxels only (never built that way)
    return (a == nullptr) == (b == nullptr);
  }
  return same_subtree(*tree_, a, *other.tree_, b, 0);
}

}  // namespace vsearch::world
