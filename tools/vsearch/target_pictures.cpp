// The search's target probability pictures (see target_pictures.hpp).
#include "target_pictures.hpp"

#include "vsearch/core/log.hpp"
#include "vsearch/report/heat_map.hpp"

#include <algorithm>
#include <cstdio>

namespace vsearch::launcher {

namespace {
constexpr std::size_t kRecent = 4;
}  // namespace

void TargetProbabilityKeeper::on_probability(const msg::TargetProbability& p) {
  std::lock_guard<std::mutex> lock(mutex_);
  latest_ = p;
  if (first_belief_ && !first_ && p.view_id() == first_belief_->view_id()) first_ = p;
  recent_.push_back(p);
  while (recent_.size() > kRecent) recent_.pop_front();
}

void TargetProbabilityKeeper::on_belief(const msg::TargetBelief& b) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!b.detected() || first_belief_) return;
  first_belief_ = b;
  for (const auto& p : recent_)
    if (p.view_id() == b.view_id()) first_ = p;
}

std::optional<msg::TargetProbability> TargetProbabilityKeeper::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

std::optional<msg::TargetProbability> TargetProbabilityKeeper::first_detection() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_;
}

std::optional<msg::TargetBelief> TargetProbabilityKeeper::first_detection_belief() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_belief_;
}

nlohmann::json write_target_pictures(const std::filesystem::path& dir, const TargetProbabilityKeeper& keeper,
                                     const TargetPictureInputs& in) {
  nlohmann::json files = {{"target_probability", nullptr}, {"target_probability_first_detection", nullptr}};
  const auto draw = [&](const msg::TargetProbability& p, const std::string& name,
                        report::HeatMapStyle style) {
    try {
      const report::HeatGrid heat =
          report::column_max(p.origin_x(), p.origin_y(), p.resolution(), static_cast<int>(p.nx()),
                             static_cast<int>(p.ny()), static_cast<int>(p.nz()), p.p());
      style.value_label = "target probability p,\nmax over height";
      style.target = in.truth;
      style.hfov = in.hfov;
      report::write_heat_map((dir / (name + ".png")).string(), in.top, heat, style);
      files[name] = "pictures/" + name + ".png";
    } catch (const std::exception& e) {
      core::log_warn("report: ", name, ".png: ", e.what());
    }
  };
  char title[200];
  if (const auto p = keeper.latest()) {
    report::HeatMapStyle style;
    std::snprintf(title, sizeof title, "target probability at the end (version %llu, after view id %llu)",
                  static_cast<unsigned long long>(p->version()),
                  static_cast<unsigned long long>(p->view_id()));
    style.title = title;
    style.found = in.found;
    style.found_label = "found at";
    draw(*p, "target_probability", style);
  }
  const auto b = keeper.first_detection_belief();
  if (const auto p = keeper.first_detection(); p && b) {
    report::HeatMapStyle style;
    std::snprintf(title, sizeof title,
                  "target probability at the first detection (view id %llu, likelihood %.2f, %u inliers)",
                  static_cast<unsigned long long>(b->view_id()), b->likelihood(), b->inliers());
    style.title = title;
    if (b->has_position()) style.found = Eigen::Vector2d(b->best_x(), b->best_y());
    style.found_label = "detected at";
    if (in.detecting_view) {
      style.views = {*in.detecting_view};
      // Its frustum reaches what it detected: the line of sight.
      if (style.found)
        style.frustum_length = std::max(
            1.0, (*style.found - Eigen::Vector2d(in.detecting_view->x, in.detecting_view->y)).norm() + 0.3);
    }
    draw(*p, "target_probability_first_detection", style);
  } else if (b) {
    core::log_warn("report: the first detection's target probability (view id ", b->view_id(),
                   ") never came: no ", "target_probability_first_detection.png");
  }
  return files;
}

}  // namespace vsearch::launcher
