// The knowledge of where the target is (the map server keeps it) (paper §III-H): the target presence
// probability p(v, t) on a coarse grid over the environment's box, updated with each view's
// detections from the recognizer, Ye & Tsotsos' way (common/probability): a view without
// detection lowers p where the detector would have seen the target (range, field of view,
// resolution, and occlusion by the map: a voxel counts as seen when every map voxel on the way
// from the camera to it is known free); a detection raises p around the detected position in
// proportion to its likelihood. The support prior (support_depth > 0, the search's default): the
// target rests on something, so p belongs on the voxels that can hold it, on supports (floor,
// table tops, shelf boards, box tops) and in unknown space where a support may still be. A voxel
// whose centre the map knows free (the target would make it occupied), or whose map voxels from
// one map voxel below its centre down to support_depth are all known free (it would hang in free
// space), or that is occupied from one map voxel above it up to support_depth (inside a wall or
// a cabinet's side: no room for the object), cannot: as the map grows such voxels keep
// kUnsupportedShare of their p, once, and the rest is renormalised onto those that still can.
// Where the map shows a thing of the object's size (a small occupied blob standing on a support:
// the target itself, or clutter like it), p is thing_evidence times what it would be otherwise:
// Bayes' rule with the map as evidence, so that the search looks at things, not only at space.
// After each update sum p = 1. The summary names the most probable places (places()), which the
// planner's wide search aims views at: places of exposed mass, p on the voxels a camera could see
// now (exposed()), so that the unknown inside a closed cabinet, which no view can see into, is no
// place to look at however much p it holds. Plain data: the map server wires it to DDS.
#pragma once

#include "vsearch/core/geometry.hpp"
#include "vsearch/probability/target_probability.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <limits>
#include <vector>

namespace vsearch::probability {

struct TargetBeliefParams {
  double resolution = 0.1;          // the probability grid's voxel edge (metres)
  double z_max = 2.0;               // the target can be up to this height above the box's floor
  DetectorModel detector;  // rmin / rmax: the recognizer's measured range; fov, z_head: the robot's
  double kernel_sigma = 0.1;        // a detection's kernel (metres)
  double confidence_radius = 0.25;  // confidence: the mass within this radius of the best position
  double support_depth = 0;         // > 0: the support prior (see the top; e.g. 0.25: the object's height and
                                    // a voxel); 0: off (uniform over the box)
  // The thing evidence (with the support prior; object_size > 0): the map showing a thing of the
  // object's size where p is (thing_sized()) is thing_evidence times likelier if the target is
  // there than if it is not (a scene's clutter covers a few hundredths of its supports), so p
  // there is thing_evidence times p elsewhere, for as long as the map shows it so.
  double object_size = 0;      // the object's largest horizontal extent, its footprint's diagonal (metres)
  double thing_evidence = 50;  // >= 1
};

// One view as the recognizer reports it.
struct ViewDetections {
  std::uint64_t view_id = 0;
  core::SensorConfiguration camera;  // where the view was taken from (x, y, pan, tilt)
  double camera_z = std::numeric_limits<double>::quiet_NaN();  // its height (NaN: the detector model's z_head)
  struct Pose {
    Eigen::Vector3d position;        // the object's centre, world frame
    double likelihood;
    std::uint32_t inliers;
  };
  std::vector<Pose> poses;           // empty: a miss
};

struct BeliefSummary {
  std::uint64_t version = 0, view_id = 0;
  bool detected = false;
  std::uint32_t detections = 0;
  bool has_position = false;
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double confidence = 0, max_voxel_p = 0, detection_prior = 0, likelihood = 0;
  std::uint32_t inliers = 0;
  std::vector<MassPlace> places;  // TargetBelief::places(), the most probable first
};

class TargetBelief {
 public:
  static constexpr double kUnsupportedShare = 1e-3;  // of its p a voxel found without support keeps

  // The prior: uniform over the grid's voxels in [box_min, box_max] up to z_max above box_min.z.
  // Throws std::invalid_argument on bad params or an empty box.
  TargetBelief(const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max, const TargetBeliefParams& params);

  // Updates with one view on the current map (occlusion); throws std::invalid_argument (naming
  // what) on a non-finite camera, position or likelihood outside [0, 1], leaving p unchanged.
  // A miss the view could not have had (the detector certain to see it) leaves p as it was and
  // is counted in resets(). Then the voxels without support lose their p (see the top), unless
  // that would leave nothing.
  BeliefSummary update(const ViewDetections& v, const world::OccupancyMap& map);

  const ProbabilityGrid& grid() const { return grid_; }
  const BeliefSummary& summary() const { return summary_; }
  const TargetBeliefParams& params() const { return params_; }
  std::uint64_t resets() const { return resets_; }

  // The mass of p within radius of x.
  double mass_near(const Eigen::Vector3d& x, double radius) const;
  // The places where the target most probably is, for views aimed at them (the planner's wide
  // search): mass_places with the confidence_radius and its defaults over the exposed mass (p on
  // the voxels exposed() on the last update's map; all of p before the first update or a load).
  std::vector<MassPlace> places() const;
  // Whether a camera could see the voxel centre q on this map now: along one of +z, +-x, +-y, a
  // free map voxel within reach (metres) of q's map voxel, reached through map voxels of q's own
  // state only (q unknown: through unknown; q occupied, a seen surface or the target's own: upwards
  // through occupied, sideways the next voxel free). The unknown inside a closed box is not exposed (its
  // shell is occupied), its top is; so are a seen floor or table top (free above), the target itself and the
  // unknown at a frontier.
  static bool exposed(const world::OccupancyMap& map, const Eigen::Vector3d& q, double reach);
  // Whether the map shows q in a thing of the object's size: q's map voxel is occupied, in a piece
  // of its layer (8-connected occupied voxels) no wider than size along x and along y (plus the
  // voxels a span touches and a voxel of depth noise on each side); its top is
  // seen (through occupied voxels up to a free one within depth, no occupied one in the two above
  // that) and is such a small piece too. A wall, a table top or a cabinet is larger; a table leg's
  // top is the table's. Voxels occupied above the thing's top too (a shelf's back panel, a wall
  // it stands against) are left out of the pieces, if on one side of them only (a hole in a
  // partition has them on two) and if the thing stands out from them by more than a voxel (depth
  // noise on a panel's face does not).
  static bool thing_sized(const world::OccupancyMap& map, const Eigen::Vector3d& q, double size,
                          double depth);
  // Whether the map lets the camera at origin see the voxel centre q: every map voxel the segment
  // crosses before the last map voxel around q is known free (unknown or occupied ones hide it).
  // hidden_within: the last metres before q may be hidden too (a thing of the object's size is
  // seen when its near side is: the miss update passes object_size for the voxels holding the
  // thing evidence).
  static bool visible(const world::OccupancyMap& map, const Eigen::Vector3d& origin, const Eigen::Vector3d& q,
                      double hidden_within = 0.0);
  // Whether the map still lets the voxel centre q hold the target: q's map voxel is not known free,
  // the map voxels from one above q up to support_depth above it are not all occupied (inside a
  // wall there is no room for the object), and some map voxel from one voxel below q down to
  // support_depth below it is not known free.
  static bool supported(const world::OccupancyMap& map, const Eigen::Vector3d& q, double support_depth);
  std::uint64_t unsupported() const { return unsupported_; }  // voxels whose p went to 0 for lack of support

  // The whole belief (p, the detections, the summary, the counts) to a file and back, for a
  // service that must go on after a restart. load() throws std::runtime_error naming what is
  // wrong (not a belief file, a truncated one, another grid than this belief's), leaving the
  // belief as it was.
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  void summarise();

  TargetBeliefParams params_;
  ProbabilityGrid grid_;
  BeliefSummary summary_;
  std::vector<Eigen::Vector3d> detections_;  // every detected position so far
  std::vector<double> detection_likelihood_;
  std::uint64_t resets_ = 0;
  std::uint64_t unsupported_ = 0;
  // Per voxel: kPruned (found without support once, see the top), kThing (p holds thing_evidence).
  static constexpr std::uint8_t kPruned = 1, kThing = 2;
  std::vector<std::uint8_t> marks_;
  std::vector<std::uint8_t> exposed_;  // per voxel: exposed() on the last update's map (empty: all)
};

}  // namespace vsearch::probability
