// Internal helpers of vsearch_world_model: Morton codes of octree keys, a radix sort, and the
// batched octree update that visits keys in Morton order, reuses the path of the previous key
// and refreshes inner nodes only along the touched paths.
#pragma once

#include <octomap/OcTree.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vsearch::world::detail {

inline std::uint64_t spread3(std::uint64_t x) {
  x &= 0xFFFF;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

inline std::uint16_t compact3(std::uint64_t x) {
  x &= 0x1249249249249249ULL;
  x = (x ^ (x >> 2)) & 0x10c30c30c30c30c3ULL;
  x = (x ^ (x >> 4)) & 0x100f00f00f00f00fULL;
  x = (x ^ (x >> 8)) & 0x1f0000ff0000ffULL;
  x = (x ^ (x >> 16)) & 0x1f00000000ffffULL;
  x = (x ^ (x >> 32)) & 0x1fffffULL;
  return static_cast<std::uint16_t>(x);
}

// 48-bit Morton code; x in the lowest bit of each triple, as OctoMap's child index.
inline std::uint64_t morton(const octomap::OcTreeKey& k) {
  return spread3(k.k[0]) | (spread3(k.k[1]) << 1) | (spread3(k.k[2]) << 2);
}
inline octomap::OcTreeKey unmorton(std::uint64_t m) {
  return octomap::OcTreeKey(compact3(m), compact3(m >> 1), compact3(m >> 2));
}

struct WalkItem {
  std::uint64_t code = 0;  // Morton code of the key
  std::uint32_t payload = 0;
  std::uint32_t pad = 0;
};

// Stable LSD radix sort on code (48 bits), skipping digits all items share.
void radix_sort(std::vector<WalkItem>& items, std::vector<WalkItem>& tmp);

// Visits every item in order. decide(key, known, old_log_odds, payload, new_log_odds) says
// whether the voxel changes (and to what); when it does, the voxel is created (or its pruned
// block expanded) and set. Inner nodes on changed paths are refreshed (max of children).
template <class Decide>
void walk_sorted(octomap::OcTree& tree, const std::vector<WalkItem>& items, Decide&& decide) {
  using octomap::OcTreeKey;
  using octomap::OcTreeNode;
  constexpr int kDepth = 16;
  OcTreeNode* path[kDepth + 1] = {};
  int path_len = 0;         // valid entries of path (depth of the deepest + 1)
  std::uint32_t dirty = 0;  // bit d: inner node path[d] needs its occupancy refreshed
  OcTreeKey prev;

  auto flush_from = [&](int keep) {  // refresh dirty nodes at depth >= keep, deepest first
    for (int d = path_len - 1; d >= keep; --d) {
      if ((dirty >> d) & 1u) path[d]->updateOccupancyChildren();
    }
    dirty &= keep >= 32 ? ~0u : ((1u << keep) - 1u);
  };

  for (const WalkItem& it : items) {
    const OcTreeKey key = unmorton(it.code);
    float value = 0.0f;
    if (tree.getRoot() == nullptr) {
      if (!decide(key, false, 0.0f, it.payload, value)) continue;
      tree.setNodeValue(key, value, true);
      OcTreeNode* node = tree.getRoot();
      path[0] = node;
      for (int d = 0; d < kDepth; ++d) {
        node = tree.getNodeChild(node, octomap::computeChildIdx(key, kDepth - 1 - d));
        path[d + 1] = node;
      }
      node->setLogOdds(value);  // exact, setNodeValue clamps
      path_len = kDepth + 1;
      dirty = 0xFFFFu;
      prev = key;
      continue;
    }
    if (path_len == 0) {
      path[0] = tree.getRoot();
      path_len = 1;
    } else {
      const unsigned diff = static_cast<unsigned>((key.k[0] ^ prev.k[0]) | (key.k[1] ^ prev.k[1]) |
                                                  (key.k[2] ^ prev.k[2]));
      const int common = diff == 0 ? kDepth : kDepth - 1 - (31 - __builtin_clz(diff));
      const int start = common < path_len - 1 ? common : path_len - 1;
      flush_from(start + 1);
      path_len = start + 1;
    }
    prev = key;

    int d = path_len - 1;
    OcTreeNode* node = path[d];
    bool decided = false, created = false, skipped = false;
    while (d < kDepth) {
      const unsigned pos = octomap::computeChildIdx(key, kDepth - 1 - d);
      if (created) {
        node = tree.createNodeChild(node, pos);
      } else if (tree.nodeHasChildren(node)) {
        if (tree.nodeChildExists(node, pos)) {
          node = tree.getNodeChild(node, pos);
        } else {
          if (!decide(key, false, 0.0f, it.payload, value)) {
            skipped = true;
            break;
          }
          decided = created = true;
          node = tree.createNodeChild(node, pos);
        }
      } else {  // a pruned block covering the key
        if (!decide(key, true, node->getLogOdds(), it.payload, value)) {
          skipped = true;
          break;
        }
        decided = true;
        tree.expandNode(node);
        node = tree.getNodeChild(node, pos);
      }
      ++d;
      path[d] = node;
    }
    path_len = d + 1;
    if (skipped) continue;
    if (!decided && !decide(key, true, node->getLogOdds(), it.payload, value)) continue;
    node->setLogOdds(value);
    dirty = 0xFFFFu;
  }
  flush_from(0);
}

}  // namespace vsearch::world::detail
