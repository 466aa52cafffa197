// Supervision of a running mission's services (see supervision.hpp).
#include "supervision.hpp"

#include "vsearch/core/log.hpp"

namespace vsearch::launcher {

Supervision::Supervision(process::Supervisor& sup, std::vector<std::string> names, process::RestartLimits limits,
                         std::set<std::string> never_restart)
    : sup_(sup), names_(std::move(names)), policy_(limits), never_restart_(std::move(never_restart)) {}

double Supervision::since_start() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

std::string Supervision::tick(std::size_t views, const bus::StatusMonitor& monitor) {
  const auto now = std::chrono::steady_clock::now();
  for (const auto& name : names_) {
    if (pending_.count(name) || lost_.count(name) || sup_.running(name)) continue;
    const std::string exit = process::to_string(sup_.status(name));
    if (never_restart_.count(name)) {
      lost_.insert(name);
      core::log_warn(name, " exited during the mission (", exit, "); it is not restarted");
      continue;
    }
    const auto delay = policy_.on_death(name, now);
    if (!delay) {
      return policy_.limits().max_restarts == 0
                 ? name + " exited during the mission (" + exit + "); restarting is off (--max-restarts 0)"
                 : policy_.why(name) + "; last exit: " + exit;
    }
    events_.push_back({name, exit, views, since_start(), -1, -1, {}});
    pending_[name] = {now + *delay, events_.size() - 1};
    core::log_warn(name, " exited during the mission at view ", views, " (", exit, "): restarting in ",
                   delay->count(), " ms");
  }
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (now < it->second.first) {
      ++it;
      continue;
    }
    Event& e = events_[it->second.second];
    e.restarted_at = std::chrono::system_clock::now();
    try {
      sup_.restart(it->first);
      e.restarted_s = since_start();
      core::log_info(it->first, " restarted (pid ", sup_.pid(it->first), ")");
    } catch (const std::exception& ex) {  // counted as a death again on the next tick
      core::log_error("cannot restart ", it->first, ": ", ex.what());
    }
    it = pending_.erase(it);
  }
  // When each restarted service says it runs again (a status stamped after its restart).
  for (auto& e : events_) {
    if (e.restarted_s < 0 || e.running_s >= 0) continue;
    const auto st = monitor.latest(e.service);
    if (!st || st->state() != "running") continue;
    const auto stamp = std::chrono::system_clock::time_point(std::chrono::seconds(st->header().stamp().sec()) +
                                                             std::chrono::nanoseconds(st->header().stamp().nanosec()));
    if (stamp >= e.restarted_at) e.running_s = since_start();
  }
  return "";
}

nlohmann::json Supervision::report() const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& e : events_)
    out.push_back({{"service", e.service},
                   {"exit", e.exit},
                   {"view", e.view},
                   {"died_s", e.died_s},
                   {"restarted_s", e.restarted_s >= 0 ? nlohmann::json(e.restarted_s) : nlohmann::json(nullptr)},
                   {"running_s", e.running_s >= 0 ? nlohmann::json(e.running_s) : nlohmann::json(nullptr)}});
  for (const auto& name : lost_) out.push_back({{"service", name}, {"exit", "lost"}, {"restarted_s", nullptr}});
  return out;
}

}  // namespace vsearch::launcher
