// The search's target probability pictures, from the mission's topics (the launcher subscribes)
// or from a recording of them (vsearch replay --pictures): map/target_probability's p, its max
// over height, as a heat map over the top view, once at the end of the mission and once at the
// first detection (the first map/target_belief whose view detected, matched by view_id).
#pragma once

#include "vsearch/report/pictures.hpp"
#include "vsearch/world_model/projection.hpp"

#include <vsearch/msg/world_map.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <vector>

namespace vsearch::launcher {

// Keeps the latest target probability and the first one whose view detected. The two topics
// come on their own readers, in either order: the last few probabilities are kept until the
// detecting view's belief says which. Thread-safe.
class TargetProbabilityKeeper {
 public:
  void on_probability(const msg::TargetProbability& p);
  void on_belief(const msg::TargetBelief& b);

  std::optional<msg::TargetProbability> latest() const;
  std::optional<msg::TargetProbability> first_detection() const;
  std::optional<msg::TargetBelief> first_detection_belief() const;

 private:
  mutable std::mutex mutex_;
  std::deque<msg::TargetProbability> recent_;  // the last few, for a belief that comes after its probability
  std::optional<msg::TargetProbability> latest_, first_;
  std::optional<msg::TargetBelief> first_belief_;
};

struct TargetPictureInputs {
  world::Grid2D top;                                 // the top view's map (may be empty)
  std::optional<Eigen::Vector2d> truth;              // the target's true position
  std::optional<Eigen::Vector2d> found;              // where the mission found it (the end picture)
  std::optional<report::ViewRecord> detecting_view;  // the view that first detected it
  double hfov = 33.0 * M_PI / 180;
};

// Writes dir/target_probability.png (the latest probability) and
// dir/target_probability_first_detection.png (the first detection's), each when there is one,
// and returns metrics.json's "files" entries for them ("pictures/<name>", null when not
// written). A picture that cannot be drawn is logged and null: the report goes on.
nlohmann::json write_target_pictures(const std::filesystem::path& dir, const TargetProbabilityKeeper& keeper,
                                     const TargetPictureInputs& in);

}  // namespace vsearch::launcher
