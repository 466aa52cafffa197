// The planner's mission across its own restart: the mission's state written to
// <state_dir>/mission.json after every step of the loop (a view sent, a view reached, a view's
// map version and belief taken), and read back by a planner started on the same directory. A
// restored mission goes on where it was: the view in flight is sent again (the gateway finishes
// it or takes it again), a decision under way is taken again on the latest candidate set; the
// views taken, the budget, the refusals and stalls, the search's mode, beliefs and detection
// count, and the decision ids go on from where they were, so no view is repeated or skipped.
// What is not kept: the last decision's option list (a refusal after a restart decides again) and
// the random baseline's generator (it is seeded again).
#include "planner_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_json.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"

#include <cmath>
#include <filesystem>

namespace vsearch::planner {

namespace {

constexpr int kCheckpointFormat = 1;
const char* const kPhases[] = {"idle", "wait_view", "wait_map_info", "wait_belief", "wait_candidates", "deciding", "done"};

nlohmann::json to_json(const core::SensorConfiguration& c) { return {c.x, c.y, c.pan, c.tilt}; }
core::SensorConfiguration config_from(const nlohmann::json& j) {
  const core::SensorConfiguration c{j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>(),
                                    j.at(3).get<double>()};
  for (double v : {c.x, c.y, c.pan, c.tilt})
    if (!std::isfinite(v)) throw std::runtime_error("a view configuration is not finite");
  return c;
}
nlohmann::json to_json(const std::vector<core::SensorConfiguration>& cs) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& c : cs) a.push_back(to_json(c));
  return a;
}
std::vector<core::SensorConfiguration> configs_from(const nlohmann::json& j) {
  std::vector<core::SensorConfiguration> out;
  for (const auto& c : j) out.push_back(config_from(c));
  return out;
}

}  // namespace

std::string PlannerNode::checkpoint_path() const {
  return config_.state_dir.empty() ? std::string() : (std::filesystem::path(config_.state_dir) / "mission.json").string();
}

void PlannerNode::save_checkpoint() const {
  if (config_.state_dir.empty() || mission_.phase == Phase::kIdle) return;
  const Mission& m = mission_;
  nlohmann::json contacts = nlohmann::json::array(), beliefs = nlohmann::json::array(),
                 stalls = nlohmann::json::object();
  for (const auto& c : m.contacts) contacts.push_back({c.x(), c.y()});
  for (const auto& b : m.beliefs) beliefs.push_back(bus::to_json(b));
  for (const auto& [k, v] : m.stall_reasons) stalls[k] = v;
  nlohmann::json j{{"format", kCheckpointFormat},
                   {"strategy", config_.strategy},
                   {"phase", kPhases[static_cast<int>(m.phase)]},
                   {"budget", m.rules.budget},
                   {"views", m.views},
                   {"refused", m.refused},
                   {"refused_in_row", m.refused_in_row},
                   {"stalls", m.stalls},
                   {"nothing_new", m.nothing_new},
                   {"collisions", m.collisions},
                   {"next_view_id", m.next_view_id},
                   {"awaited_view", m.awaited_view},
                   {"min_version", m.min_version},
                   {"map_version", m.map_version},
                   {"decision_ms", m.decision_ms},
                   {"last_unknown", m.last_unknown},
                   {"last_observable_unknown", m.last_observable_unknown},
                   {"last_revealed", m.last_revealed},
                   {"reachable_cells", m.reachable_cells},
                   {"pending", to_json(m.pending)},
                   {"taken", to_json(m.taken)},
                   {"refused_goals", to_json(m.refused_goals)},
                   {"contacts", contacts},
                   {"stall_reasons", stalls},
                   {"end_state", m.end_state},
                   {"end_reason", m.end_reason},
                   {"search", m.rules.search},
                   {"mode", m.mode},
                   {"exhausted", m.exhausted},
                   {"lambda_dp", m.lambda_dp},
                   {"lambda_ni", m.lambda_ni},
                   {"belief", m.belief ? bus::to_json(*m.belief) : nlohmann::json(nullptr)},
                   {"beliefs", beliefs},
                   {"first_detection_view", m.first_detection_view},
                   {"found", m.found},
                   {"allow_repeats", m.allow_repeats},
                   {"next_decision", next_decision_},
                   {"incarnations", incarnations_},
                   {"in_flight", in_flight_ ? nlohmann::json{{"decision_id", in_flight_->decision_id()},
                                                             {"config", to_json(core::SensorConfiguration{in_flight_->config().x(), in_flight_->config().y(),
                                                                                                     in_flight_->config().pan(), in_flight_->config().tilt()})},
                                                             {"rating", in_flight_->rating()},
                                                             {"reason", in_flight_->reason()},
                                                             {"map_version", in_flight_->header().map_version()}}
                                            : nlohmann::json(nullptr)}};
  nlohmann::json path = nlohmann::json::array();
  if (in_flight_)
    for (const auto& p : in_flight_->path()) path.push_back({p.x(), p.y()});
  if (in_flight_) j["in_flight"]["path"] = path;
  try {
    core::write_json_file_atomic(checkpoint_path(), j);
  } catch (const std::exception& e) {
    core::log_error("cannot persist the mission: ", e.what());
  }
}

bool PlannerNode::restore_checkpoint() {
  if (config_.state_dir.empty()) return false;
  std::filesystem::create_directories(config_.state_dir);
  const std::string file = checkpoint_path();
  if (!std::filesystem::exists(file)) return false;
  try {
    const auto j = core::read_json_file(file);
    if (j.at("format").get<int>() != kCheckpointFormat)
      throw std::runtime_error("format " + j.at("format").dump() + ", this planner reads " + std::to_string(kCheckpointFormat));
    if (j.at("strategy").get<std::string>() != config_.strategy)
      throw std::runtime_error("it is of strategy '" + j.at("strategy").get<std::string>() + "'");
    Mission m;
    const std::string phase = j.at("phase").get<std::string>();
    int p = -1;
    for (int k = 0; k < 7; ++k)
      if (phase == kPhases[k]) p = k;
    if (p < 0) throw std::runtime_error("unknown phase '" + phase + "'");
    m.phase = static_cast<Phase>(p);
    if (m.phase == Phase::kIdle || m.phase == Phase::kDone) return false;  // nothing to go on with
    m.rules = mission_rules(j.at("budget").get<std::uint32_t>(), j.at("search").get<bool>());
    m.set_strategy(*strategy_);
    m.views = j.at("views").get<std::uint32_t>();
    if (m.rules.budget < 1 || m.views > m.rules.budget)
      throw std::runtime_error("views " + std::to_string(m.views) + " of a budget of " + std::to_string(m.rules.budget));
    m.refused = j.at("refused").get<std::uint32_t>();
    m.refused_in_row = j.value("refused_in_row", 0u);
    m.stalls = j.at("stalls").get<std::uint32_t>();
    m.nothing_new = j.at("nothing_new").get<std::uint32_t>();
    m.collisions = j.at("collisions").get<std::uint32_t>();
    m.next_view_id = j.at("next_view_id").get<std::uint64_t>();
    m.awaited_view = j.at("awaited_view").get<std::uint64_t>();
    m.min_version = j.at("min_version").get<std::uint64_t>();
    m.map_version = j.at("map_version").get<std::uint64_t>();
    m.decision_ms = j.at("decision_ms").get<double>();
    m.last_unknown = j.at("last_unknown").get<double>();
    m.last_observable_unknown = j.at("last_observable_unknown").get<double>();
    m.last_revealed = j.at("last_revealed").get<std::uint64_t>();
    m.reachable_cells = j.at("reachable_cells").get<std::uint64_t>();
    m.pending = config_from(j.at("pending"));
    m.taken = configs_from(j.at("taken"));
    m.refused_goals = configs_from(j.at("refused_goals"));
    for (const auto& c : j.at("contacts")) m.contacts.emplace_back(c.at(0).get<double>(), c.at(1).get<double>());
    for (const auto& [k, v] : j.at("stall_reasons").items()) m.stall_reasons[k] = v.get<std::uint64_t>();
    m.end_state = j.at("end_state").get<std::string>();
    m.end_reason = j.at("end_reason").get<std::string>();
    m.mode = j.at("mode").get<std::string>();
    m.exhausted = j.at("exhausted").get<bool>();
    m.lambda_dp = j.at("lambda_dp").get<double>();
    m.lambda_ni = j.at("lambda_ni").get<double>();
    if (!j.at("belief").is_null()) m.belief = bus::belief_from_json(j.at("belief"));
    for (const auto& b : j.at("beliefs")) m.beliefs.push_back(bus::belief_from_json(b));
    m.first_detection_view = j.at("first_detection_view").get<std::int64_t>();
    m.found = j.at("found").get<bool>();
    m.allow_repeats = j.at("allow_repeats").get<bool>();
    std::optional<msg::NextView> in_flight;
    if (const auto& f = j.at("in_flight"); !f.is_null()) {
      msg::NextView nv;
      nv.decision_id(f.at("decision_id").get<std::uint64_t>());
      nv.config(bus::to_msg(config_from(f.at("config"))));
      nv.rating(f.at("rating").get<double>());
      nv.reason(f.at("reason").get<std::string>());
      nv.header().map_version(f.at("map_version").get<std::uint64_t>());
      nv.header().frame_id("world");
      std::vector<msg::Pose2D> poses;
      for (const auto& q : f.at("path")) {
        msg::Pose2D pose;
        pose.x(q.at(0).get<double>());
        pose.y(q.at(1).get<double>());
        poses.push_back(pose);
      }
      nv.path(std::move(poses));
      in_flight = nv;
    }
    const bool waits_for_view = m.phase == Phase::kWaitView || m.phase == Phase::kWaitMapInfo || m.phase == Phase::kWaitBelief;
    if (waits_for_view && !in_flight) throw std::runtime_error("phase " + phase + " without the view in flight");
    // A decision under way is taken again on the latest candidate set of the view's version.
    if (m.phase == Phase::kDeciding) m.phase = Phase::kWaitCandidates;
    m.phase_since = Clock::now();
    mission_ = std::move(m);
    in_flight_ = in_flight;
    next_decision_ = std::max(next_decision_, j.at("next_decision").get<std::uint64_t>());
    // The services' incarnations as the last planner knew them: one that restarted meanwhile (the
    // same crash, say) is seen as restarted, and what it held of the view may be lost.
    if (j.contains("incarnations")) incarnations_ = j.at("incarnations").get<std::map<std::string, std::uint64_t>>();
    in_flight_sent_ = Clock::now();
    if (waits_for_view) resend_at_ = Clock::now();  // recovered once the gateway hears the planner again
    counters_.add("restored");
    core::log_info("restored the mission from ", file, ": view ", mission_.views, " of ", mission_.rules.budget, ", phase ",
                   phase, waits_for_view ? ", the view in flight (decision " + std::to_string(in_flight_->decision_id()) +
                                               ") is sent again"
                                         : std::string());
    return true;
  } catch (const std::exception& e) {
    counters_.add("rejected.corrupt_state");
    core::log_error("cannot restore the mission from ", file, ": ", e.what(), "; waiting for a new start");
    return false;  // mission_ is assigned only once everything was read: it is still idle
  }
}

}  // namespace vsearch::planner
