// The launcher's supervision of a running mission: a service found dead is started again with
// the same arguments after the restart policy's backoff (common/process/restart_policy.hpp), and
// rejoins the mission in progress (each service's own recovery: the map server from its state
// directory, the others from the bus's transient-local state and the planner's re-sends). Past
// the policy's limit the mission ends with the reason. The report lists every restart.
#pragma once

#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/process/restart_policy.hpp"
#include "vsearch/process/supervisor.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace vsearch::launcher {

class Supervision {
 public:
  // names: the supervised processes; never_restart: those whose death is only logged (the
  // recorder: a new one would start a new file).
  Supervision(process::Supervisor& sup, std::vector<std::string> names, process::RestartLimits limits,
              std::set<std::string> never_restart = {});
  // Called from the mission loop with the number of views so far: reaps, schedules and performs
  // restarts. Returns the reason to end the mission when a service used up its restarts (or
  // restarting is off), else "".
  std::string tick(std::size_t views, const bus::StatusMonitor& monitor);
  // [{service, exit, view, died_s, restarted_s, running_s}] (seconds since the supervision
  // began; running_s: when its first status as "running" came, null until then).
  nlohmann::json report() const;
  int restarts() const { return static_cast<int>(events_.size()); }

 private:
  struct Event {
    std::string service, exit;
    std::size_t view = 0;
    double died_s = 0, restarted_s = -1, running_s = -1;
    std::chrono::system_clock::time_point restarted_at;
  };
  double since_start() const;
  process::Supervisor& sup_;
  std::vector<std::string> names_;
  process::RestartPolicy policy_;
  std::set<std::string> never_restart_, lost_;
  std::map<std::string, std::pair<std::chrono::steady_clock::time_point, std::size_t>> pending_;  // due, event
  std::vector<Event> events_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace vsearch::launcher
