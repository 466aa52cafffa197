// The map of record: an occupancy octree over OctoMap with three voxel states (free, occupied,
// unknown = never observed), a version that every change bumps, and deltas between versions
// that replay on a replica to the same map.
#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Core>

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace vsearch::world {

enum class VoxelState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct MapParams {
  double resolution = 0.05;       // metres, the finest voxel edge
  float prob_hit = 0.7f;          // sensor model: an endpoint
  float prob_miss = 0.4f;         // sensor model: a voxel a ray passed through
  float clamp_min = 0.12f;        // occupancy clamping (OctoMap's defaults)
  float clamp_max = 0.97f;
  float occupancy_threshold = 0.5f;
};

// A .bt stream or file that is not a valid map: the message says what was wrong.
class MapFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct VoxelUpdate {
  octomap::OcTreeKey key{0, 0, 0};
  float log_odds = 0.0f;  // the voxel's new log-odds
  VoxelState state = VoxelState::kUnknown;  // its state after the update
};

// Changes from base_version to version: every finest-depth voxel whose log-odds changed.
struct MapDelta {
  std::uint64_t base_version = 0;
  std::uint64_t version = 0;
  double resolution = 0.0;
  std::vector<VoxelUpdate> voxels;
  std::size_t state_changes = 0;  // how many of them changed state (unknown -> free, ...)
  std::size_t newly_known = 0;    // how many of them were unknown before (insert_cloud)
};

class OccupancyMap {
 public:
  explicit OccupancyMap(const MapParams& params = {});
  OccupancyMap(const OccupancyMap& other);
  OccupancyMap& operator=(const OccupancyMap& other);
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;
  ~OccupancyMap();

  // .bt (OctoMap binary) I/O. Reading validates the header, the resolution and the stream's
  // length, and throws MapFormatError naming what was wrong; writing is atomic on disk.
  // The format stores each leaf as free or occupied only: after a round trip every known voxel
  // has the clamping log-odds of its state (clamp_min / clamp_max), states are kept exactly.
  // The file holds no sensor model: read_bt(in) uses MapParams' defaults, read_bt(in, params)
  // the given ones (the resolution always comes from the file). load_bt's errors name the path;
  // a file that cannot be opened is a std::runtime_error.
  static OccupancyMap read_bt(std::istream& in);
  static OccupancyMap read_bt(std::istream& in, const MapParams& params);
  static OccupancyMap load_bt(const std::string& path);
  static OccupancyMap from_bt_bytes(const std::string& bytes);
  void write_bt(std::ostream& out) const;
  void save_bt(const std::string& path) const;
  std::string to_bt_bytes() const;
  // .ot (OctoMap's full format): log-odds kept exactly; what persistence uses.
  static OccupancyMap read_ot(std::istream& in, const MapParams& params = {});
  static OccupancyMap load_ot(const std::string& path, const MapParams& params = {});
  void write_ot(std::ostream& out) const;
  void save_ot(const std::string& path) const;
  // By the path's extension: .ot full, anything else .bt.
  static OccupancyMap load(const std::string& path, const MapParams& params = {});
  void save(const std::string& path) const;

  const MapParams& params() const { return params_; }
  double resolution() const { return params_.resolution; }
  std::uint64_t version() const { return version_; }
  void set_version(std::uint64_t v) { version_ = v; }

  VoxelState state(const octomap::OcTreeKey& key) const;
  VoxelState state_at(const Eigen::Vector3d& p) const;  // kUnknown outside the octree's range
  std::optional<octomap::OcTreeKey> key_of(const Eigen::Vector3d& p) const;
  Eigen::Vector3d center_of(const octomap::OcTreeKey& key) const;

  // Integrates one view seen from origin (world frame): every voxel a ray passes through is
  // observed free, the voxel of each endpoint occupied (an endpoint voxel wins over a free pass
  // in the same view). Rays longer than max_range are cut there and mark free only; free_ends
  // are ends of rays that saw nothing (free up to them, no hit). Bumps the version and returns
  // the delta from the previous version.
  // Same voxels and values as OcTree::insertPointCloud(cloud, origin, max_range, lazy_eval,
  // discretize=true): ends move to their voxel's centre (one ray per end voxel), a ray marks
  // its origin voxel up to, not including, its end voxel. max_range < 0: no limit. Throws
  // std::invalid_argument when origin is outside the octree; points outside it are skipped.
  // Inner nodes are refreshed along the touched paths; the tree is not pruned.
  MapDelta insert_cloud(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& points,
                        double max_range, const std::vector<Eigen::Vector3f>& free_ends = {});

  // Applies a delta whose base_version is version(); throws std::invalid_argument otherwise
  // (the caller resynchronises from a snapshot), or when its resolution (if set) differs.
  // Each voxel gets the delta's log-odds exactly; then version() == delta.version.
  void apply_delta(const MapDelta& delta);

  // Number of finest-depth voxels in each state inside the known part of the tree (a pruned
  // leaf at depth d counts 8^(16-d)); kUnknown: those of the known_bounds box not known.
  std::size_t count(VoxelState s) const;

  // Known-space bounds (metric, voxel-aligned); false when the map is empty.
  bool known_bounds(Eigen::Vector3d& min, Eigen::Vector3d& max) const;

  // True when both maps have the same voxels with the same log-odds (tests, replicas), compared
  // at the finest depth (a pruned block equals the same voxels unpruned).
  bool same_voxels(const OccupancyMap& other) const;

  // Merges blocks of 8 equal voxels into their parent (memory); no voxel, no version changes.
  void prune();

  const octomap::OcTree& octree() const { return *tree_; }

 private:
  MapParams params_;
  std::unique_ptr<octomap::OcTree> tree_;
  std::uint64_t version_ = 0;
  struct Scratch;  // per-map buffers reused by insert_cloud
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace vsearch::world
