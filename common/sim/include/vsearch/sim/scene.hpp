// The simulator's ground-truth world: a scene of solid primitives (room walls, boxes,
// cylinders, tables, shelves) read from a JSON scene file, or an OctoMap .bt used as truth.
// Scene files are documented in deploy/scenes/README.md.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <octomap/OcTree.h>

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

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

struct RobotStart {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

namespace detail {
// Per-solid data precomputed for ray casting (filled by Scene::from_json).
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
  // JSON scene (see deploy/scenes/README.md) or .bt truth, by the file's extension.
  // Throws std::runtime_error naming the file and what was wrong.
  static Scene load(const std::string& path);
  static Scene from_json(const nlohmann::json& j);
  static Scene from_octree(std::shared_ptr<const octomap::OcTree> truth);

  const std::string& name() const { return name_; }
  // The environment's bounding box (room inside walls for JSON scenes, tree bounds for .bt).
  const Eigen::Vector3d& bounds_min() const { return bounds_min_; }
  const Eigen::Vector3d& bounds_max() const { return bounds_max_; }
  const std::vector<Solid>& solids() const { return solids_; }
  const RobotStart& robot_start() const { return robot_start_; }

  // Distance along a unit direction from origin to the first surface, if one is within max_range.
  std::optional<double> raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                double max_range) const;
  // True when p is inside a solid (collision checks, ground truth occupancy).
  bool occupied(const Eigen::Vector3d& p) const;

  // The .bt truth, null for JSON scenes.
  const std::shared_ptr<const octomap::OcTree>& octree() const { return truth_; }

  // For renderers (culling per image tile): appends to out the indices of the solids whose
  // bounding sphere meets the cone (apex, unit axis, half_angle < pi/2) within max_range.
  void solids_in_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double half_angle,
                      double max_range, std::vector<std::uint32_t>& out) const;
  // raycast() among the given solids only (indices into solids()); .bt scenes ignore the list.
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
  std::vector<detail::SolidGeom> geom_;           // parallel to solids_
};

}  // namespace vsearch::sim
