// The simulator's ground-truth world: a scene of solid primitives (room walls, boxes,
// cylinders, tables, shelves) read from a JSON scene file, or an OctoMap .bt used as truth.
// Scene files are documented in deploy/scenes/README.md.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <octomap/OcTree.h>

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::world {
class GroundModel;
struct Surfaces;
}

namespace vsearch::sim {

// A solid: an upright box turned by yaw about z, or an upright cylinder.
struct Solid {
  enum class Kind { kBox, kCylinder };
  Kind kind = Kind::kBox;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // box: half extents; cylinder: (r, r, h/2)
  double yaw = 0.0;                                       // box only
  std::string name;                                       // from the scene file ("table1/leg2")
};

// What a ray met first (Scene::raycast_hit), for renderers that shade and texture surfaces.
struct RayHit {
  static constexpr std::uint32_t kNoSolid = 0xFFFFFFFFu;  // .bt truth: an occupied voxel
  // The face the ray entered: box faces in the box's own frame (x, y turned by the box's yaw),
  // cylinder caps kPosZ / kNegZ and its side kSide, a voxel's faces along the world axes.
  enum Face : int { kPosX = 0, kNegX = 1, kPosY = 2, kNegY = 3, kPosZ = 4, kNegZ = 5, kSide = 6 };
  double distance = 0.0;           // along the unit ray, as raycast() returns it
  std::uint32_t solid = kNoSolid;  // index into solids(), kNoSolid for .bt scenes
  int face = kPosX;
  // Unit outward normal of the surface hit, world frame; -dir when the ray starts inside.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  // The hit point in the solid's own frame: relative to its centre, turned by -yaw about z (a
  // box face's point has |local[axis]| == half_size[axis]); for .bt scenes the world point.
  Eigen::Vector3d local = Eigen::Vector3d::Zero();
};

struct RobotStart {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

namespace detail {
// Per-solid data precomputed for ray casting (filled by Scene::from_json and add_solid).
struct SolidGeom {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  // box half extents; cylinder (r, r, h/2)
  double cos_yaw = 1.0;
  double sin_yaw = 0.0;
  double radius = 0.0;  // bounding sphere about center
  bool cylinder = false;
  bool rotated = false;
};
}  // namespace detail

class Scene {
 public:
  // JSON scene (see deploy/scenes/README.md) or .bt truth, by the file's extension. A .bt's
  // isolated occupied voxels (no occupied 26-neighbour: a scanner's stray returns, no surface
  // is one voxel alone) become free: a robot walks through them.
  // Throws std::runtime_error naming the file and what was wrong.
  static Scene load(const std::string& path);
  static Scene from_json(const nlohmann::json& j);
  static Scene from_octree(std::shared_ptr<const octomap::OcTree> truth);
  // Sets free the finest occupied voxels without an occupied 26-neighbour; returns how many.
  static std::size_t remove_isolated_voxels(octomap::OcTree& tree);
  // How many load() removed.
  std::size_t isolated_removed() const { return isolated_removed_; }

  const std::string& name() const { return name_; }
  // The environment's bounding box (room inside walls for JSON scenes, tree bounds for .bt).
  const Eigen::Vector3d& bounds_min() const { return bounds_min_; }
  const Eigen::Vector3d& bounds_max() const { return bounds_max_; }
  const std::vector<Solid>& solids() const { return solids_; }
  const RobotStart& robot_start() const { return robot_start_; }
  // The start chosen elsewhere (--start, sim::choose_start); the caller checks it (start_contact).
  void set_robot_start(const RobotStart& start) { robot_start_ = start; }

  // A region of interest of a large map: the bounds become their intersection with [lo, hi]
  // (throws std::invalid_argument when it is empty or not finite). For a .bt truth the ground
  // model is then found in the region only.
  void restrict_to(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

  // The floor's height under (x, y): a JSON scene's room floor (bounds_min.z); for a .bt truth
  // the ground model's (world_model/ground.hpp), found on first use over the bounds, and outside
  // it the median floor height. step_max: the robot's, set before the first use.
  double floor_at(double x, double y) const;
  // The highest floor under the square of half-size r about (x, y): where a body standing there
  // starts (on a slope its uphill edge is higher than its centre).
  double floor_under(double x, double y, double r) const;
  // The .bt truth's ground model (null for JSON scenes). Throws std::length_error for bounds too
  // large for a grid at the tree's resolution (the message suggests --bounds), std::runtime_error
  // when the tree has no floor (no occupied voxel with free space above).
  const world::GroundModel* ground() const;
  // The surfaces the ground model was found from (where a target can stand), null for JSON.
  const world::Surfaces* surfaces() const;
  // The robot's walking limits for the truth's ground model (before its first use): the highest
  // step and the footprint's area (world::GroundParams).
  void set_walking(double step_max, double body_area) {
    step_max_ = step_max;
    body_area_ = body_area;
  }

  // Distance along a unit direction from origin to the first surface, if one is within max_range.
  std::optional<double> raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                double max_range) const;
  // True when p is inside a solid (collision checks, ground truth occupancy).
  bool occupied(const Eigen::Vector3d& p) const;

  // raycast_among() that also says what was hit: the same distance (the same nearest solid
  // among the candidates), the solid's index, the face, its normal and the local hit point.
  // .bt scenes: the tree's voxel (solid = RayHit::kNoSolid, the voxel's face) unless a listed
  // solid added to it (a search's target) is nearer.
  std::optional<RayHit> raycast_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                    double max_range, const std::vector<std::uint32_t>& candidates) const;
  // The same against every solid (as raycast()); builds the index list per call: for tests and
  // one-off rays, renderers cull with solids_in_cone() and call the one above.
  std::optional<RayHit> raycast_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                    double max_range) const;

  // Appends a solid (the simulator's target, see target.hpp) after the scene's own and returns
  // its index in solids(); ray casts, occupied() and solids_in_cone() include it from then on.
  // Indices do not move: candidate lists taken before stay valid (without the new solid).
  // Throws std::invalid_argument for a solid with a non-finite centre or yaw or half sizes not
  // finite > 0 (a cylinder needs half_size.x == half_size.y). A .bt truth takes solids too (a
  // search's target): ray casts, occupied() and collisions see the tree and them.
  std::uint32_t add_solid(const Solid& solid);

  // The .bt truth, null for JSON scenes.
  const std::shared_ptr<const octomap::OcTree>& octree() const { return truth_; }

  // For renderers (culling per image tile): appends to out the indices of the solids whose
  // bounding sphere meets the cone (apex, unit axis, half_angle < pi/2) within max_range.
  void solids_in_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double half_angle,
                      double max_range, std::vector<std::uint32_t>& out) const;
  // raycast() among the given solids only (indices into solids()); for .bt scenes the tree and
  // the listed solids.
  std::optional<double> raycast_among(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                      double max_range,
                                      const std::vector<std::uint32_t>& candidates) const;

 private:
  void prepare();  // fills geom_ from solids_


  std::string name_;
  Eigen::Vector3d bounds_min_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d bounds_max_ = Eigen::Vector3d::Zero();
  std::vector<Solid> solids_;
  RobotStart robot_start_;
  std::shared_ptr<const octomap::OcTree> truth_;  // set for .bt scenes
  double step_max_ = 0.10;
  double body_area_ = 0.30;
  std::size_t isolated_removed_ = 0;
  // The .bt truth's ground, found once on first use (shared by copies).
  struct GroundOnce {
    std::once_flag once;
    std::shared_ptr<const world::GroundModel> model;
    std::shared_ptr<const world::Surfaces> surfaces;
    double median = 0.0;
  };
  std::shared_ptr<GroundOnce> ground_ = std::make_shared<GroundOnce>();
  std::vector<detail::SolidGeom> geom_;           // parallel to solids_
};

}  // namespace vsearch::sim
