// The mission's state machine (see mission.hpp).
#include "vsearch/planning/mission.hpp"

#include "vsearch/core/log.hpp"

#include <algorithm>
#include <cmath>

namespace vsearch::planning {

std::string describe(const core::SensorConfiguration& c) {
  auto deg = [](double r) { return std::lround(r * 180.0 / M_PI); };
  return "(" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", pan " + std::to_string(deg(c.pan)) +
         ", tilt " + std::to_string(deg(c.tilt)) + ")";
}

void Mission::begin(const MissionRules& r, Strategy& strategy) {
  *this = Mission{};
  rules = r;
  rules.repeat.tilt = r.search;
  strategy_ = &strategy;
  lambda_dp = strategy.wide_lambda_dp(r.lambda_dp_wide);
  lambda_ni = r.lambda_ni;
}

Weights Mission::weights(const Weights& exploring) const {
  Weights w = exploring;
  if (!rules.search) return w;
  w.lambda_dp = lambda_dp;
  w.lambda_ni = lambda_ni;
  w.wide = mode != "deep";
  return w;
}

std::optional<End> Mission::decided(std::vector<Option> list) {
  options = std::move(list);
  next_option = 0;
  bool rated = false;
  std::uint32_t best = 0;
  for (const auto& o : options) {
    rated = rated || o.rated;
    // Searching, the unknown in reach is what a view not taken yet (nor refused) can reveal: with
    // the only rich options repeats, every other one was skipped as low in information and the
    // robot looked around where it stood, view after view, however much p a view held.
    if (!rules.search || fresh(o.view)) best = std::max(best, o.i_max);
  }
  if (!rated || best >= rules.min_expected_voxels) return std::nullopt;
  if (rules.search) {  // nothing unknown is left in reach: the search goes on over what is known, by DP
    if (!exhausted)
      core::log_info("mission: the unknown space in reach is exhausted (best Imax ", best,
                     "); the search goes on by DP");
    exhausted = true;
    return std::nullopt;
  }
  return End{"done",
             "the unknown space reachable from the robot is exhausted: the best candidate would see " +
                 std::to_string(best) + " unknown voxels (< " +
                 std::to_string(std::llround(rules.min_expected_voxels)) + ")"};
}

bool Mission::same_as_any(const core::SensorConfiguration& v,
                          const std::vector<core::SensorConfiguration>& seen) const {
  return seen_before(v, seen, rules.repeat);
}

bool Mission::fresh(const core::SensorConfiguration& v) const {
  return !same_as_any(v, taken) && !same_as_any(v, refused_goals);
}

void Mission::stall(const std::string& kind, const core::SensorConfiguration& c, core::Counters& counters) {
  ++stalls;
  ++stall_reasons[kind];
  counters.add("mission.stall." + kind);
  core::log_warn("mission: candidate ", describe(c), " skipped: ", kind);
}

std::optional<Goal> Mission::next_goal(Ways& ways, const std::optional<Eigen::Vector3d>& detection,
                                       core::Counters& counters) {
  const Fresh is_fresh = [this](const core::SensorConfiguration& v) { return fresh(v); };
  // The oracle knows where the target is: it walks to the nearest view of it from the ring.
  if (rules.search && strategy_->known_target() && next_option == 0 && mode != "deep")
    if (auto see = ways.view_of(*strategy_->known_target(), is_fresh))
      return Goal{GoalKind::kOracle, std::move(*see), 0.0, "oracle: a view of the true position"};
  // Deep search: look at the detection again from another place first (the same image again
  // would say the same).
  if (rules.search && mode == "deep" && detection && next_option == 0)
    if (auto confirm = ways.view_of(*detection, is_fresh)) {
      counters.add("mission.confirm_view");
      return Goal{GoalKind::kConfirm, std::move(*confirm), 0.0, "confirm the detection"};
    }
  auto near = [this](const core::SensorConfiguration& a, const core::SensorConfiguration& b) {
    return std::hypot(a.x - b.x, a.y - b.y) < rules.repeat.distance;
  };
  const std::size_t n = taken.size();
  std::optional<Option> unpathed;  // the best option whose way crosses unseen floor
  while (next_option < options.size()) {
    const Option o = options[next_option++];
    const auto& c = o.view;
    // NI's Imin / Imax term rates a view with a handful of unknown voxels, all in sight, as high
    // as one that reveals a room: a view must be able to reveal min_expected_voxels to be worth it,
    // unless it is worth more for the chance of detecting the target than for what it reveals
    // (small room seed 3: the view of a thing on the floor with p 0.46, seen already, skipped for
    // 11 views while the robot looked at the ceiling).
    const bool detects = o.detection > 0 && 2 * o.detection >= o.gain;
    if (o.rated && o.i_max < rules.min_expected_voxels &&
        !(rules.search && (mode != "wide" || exhausted || detects))) {
      counters.add("mission.low_information");
      continue;
    }
    if (same_as_any(c, refused_goals)) continue;  // refused once already (counted then)
    if (!allow_repeats && same_as_any(c, taken)) {
      stall("repeated_goal", c, counters);
      continue;
    }
    // A -> B -> A -> B: going back to where it was two views ago, having come from there.
    if (!allow_repeats && n >= 3 && near(c, taken[n - 2]) && near(taken[n - 1], taken[n - 3]) &&
        !near(taken[n - 1], taken[n - 2])) {
      stall("oscillation", c, counters);
      continue;
    }
    auto path = ways.path_to(c);
    if (!path) {
      if (!unpathed) unpathed = o;
      counters.add("mission.no_path");
      continue;
    }
    // A much better goal beyond unseen floor: look at the way there first.
    if (unpathed && strategy_->worth_looking_first(unpathed->rf, o.rf, rules.look_first_gain))
      if (auto look = look_first(ways, *unpathed, counters)) return look;
    return Goal{GoalKind::kOption,
                {c, std::move(*path)},
                o.rf,
                "option " + std::to_string(next_option) + " of " + std::to_string(options.size()) +
                    (o.rated ? " by RF" : " by visibility")};
  }
  if (unpathed)
    if (auto look = look_first(ways, *unpathed, counters)) return look;
  // Nothing to walk to: look around from where it stands (the robot is hemmed in by floor it has
  // not seen; a view of it opens the way) before giving up.
  if (auto around = ways.look_around(is_fresh)) {
    counters.add("mission.look_around");
    return Goal{GoalKind::kLookAround, {*around, {}}, 0.0, "look around: no candidate with a path"};
  }
  // Searching, a view from where it looked before is still a view (p changed since): with every
  // option skipped as a repeat, the list goes again with repeats allowed, rather than giving up.
  if (rules.search && !allow_repeats) {
    allow_repeats = true;
    next_option = 0;
    auto again = next_goal(ways, detection, counters);
    allow_repeats = false;
    return again;
  }
  return std::nullopt;
}

// The way to the option crosses floor nobody has seen: walk to where the seen floor ends and look
// at the way on first (the view counts as one: it also looks for the target).
std::optional<Goal> Mission::look_first(Ways& ways, const Option& o, core::Counters& counters) {
  const auto look =
      ways.look_first(o.view, [this](const core::SensorConfiguration& v) { return !same_as_any(v, taken); });
  if (!look) return std::nullopt;
  if (same_as_any(look->view, taken)) {
    ++stalls;
    ++stall_reasons["look_first_repeat"];
    counters.add("mission.stall.look_first_repeat");
    return std::nullopt;
  }
  counters.add("mission.look_first");
  return Goal{GoalKind::kLookFirst, *look, o.rf, "look first on the way to " + describe(o.view)};
}

void Mission::reached(const core::SensorConfiguration& c) {
  ++views;
  refused_in_row = 0;
  taken.push_back(c);
}

std::optional<End> Mission::refused_goal(const core::SensorConfiguration& goal, const std::string& why) {
  ++refused;
  ++refused_in_row;
  refused_goals.push_back(goal);
  if (refused_in_row < static_cast<std::uint32_t>(rules.max_refusals)) return std::nullopt;
  return End{"failed", std::to_string(refused_in_row) +
                           " next views in a row refused by the gateway, the last: " + why};
}

void Mission::integrated(std::uint64_t revealed, bool counted, core::Counters& counters) {
  if (!counted) return;
  if (revealed >= rules.min_revealed) {
    nothing_new = 0;
    return;
  }
  ++nothing_new;
  ++stalls;
  ++stall_reasons["nothing_new"];
  counters.add("mission.stall.nothing_new");
  core::log_warn("mission: view ", views, " revealed ", revealed, " voxels (< ",
                 std::llround(rules.min_revealed), "): nothing new");
}

std::optional<End> Mission::after_view(const std::optional<BeliefSummary>& belief) {
  if (rules.search && belief) {
    const auto& b = *belief;
    if (b.has_position && b.confidence >= rules.found_confidence) {
      found = true;
      return End{"done", "found: confidence " + std::to_string(b.confidence) + " at (" +
                             std::to_string(b.best.x()) + ", " + std::to_string(b.best.y()) + ", " +
                             std::to_string(b.best.z()) + ")"};
    }
    const std::string next = b.has_position ? "deep" : (exhausted ? "sweep" : "wide");
    if (next != mode) core::log_info("mission: ", mode, " -> ", next, " search at view ", views);
    mode = next;
    lambda_dp = mode == "wide" ? strategy_->wide_lambda_dp(rules.lambda_dp_wide) : rules.lambda_dp_deep;
    lambda_ni = mode == "wide" ? rules.lambda_ni : rules.lambda_ni_deep;
  }
  if (views >= rules.budget)
    return End{"done", std::string(rules.search ? "not found: " : "") + "view budget spent (" +
                           std::to_string(rules.budget) + " views)"};
  if (!rules.search && nothing_new >= static_cast<std::uint32_t>(rules.max_nothing_new))
    return End{"done", std::to_string(nothing_new) + " views in a row revealed nothing new"};
  return std::nullopt;
}

End Mission::stuck(const std::string& reason) const {
  if (views * 2 < rules.budget)
    return {"failed", "stuck after " + std::to_string(views) + " of " + std::to_string(rules.budget) +
                          " views (less than half the budget): " + reason};
  return {"done", reason};
}

End Mission::end(const std::string& state, const std::string& reason) const {
  // A mission that took no view did nothing: whatever ended it, it failed.
  if (state == "done" && views == 0) return {"failed", "no view taken: " + reason};
  return {state, reason};
}

}  // namespace vsearch::planning
