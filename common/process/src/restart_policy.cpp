// RestartPolicy: backoff and a restart limit per window (see restart_policy.hpp).
#include "vsearch/process/restart_policy.hpp"

#include <algorithm>
#include <stdexcept>

namespace vsearch::process {

RestartPolicy::RestartPolicy(RestartLimits limits) : limits_(limits) {
  if (limits_.initial_delay.count() < 0 || limits_.max_delay < limits_.initial_delay || limits_.max_restarts < 0 ||
      limits_.window.count() <= 0)
    throw std::invalid_argument("RestartPolicy: delays must be 0 <= initial <= max, max_restarts >= 0, window > 0");
}

int RestartPolicy::recent(const std::string& name, Clock::time_point now) const {
  auto it = deaths_.find(name);
  if (it == deaths_.end()) return 0;
  return static_cast<int>(std::count_if(it->second.begin(), it->second.end(),
                                        [&](Clock::time_point t) { return now - t < limits_.window; }));
}

std::optional<std::chrono::milliseconds> RestartPolicy::on_death(const std::string& name, Clock::time_point now) {
  auto& d = deaths_[name];
  d.erase(std::remove_if(d.begin(), d.end(), [&](Clock::time_point t) { return now - t >= limits_.window; }), d.end());
  if (static_cast<int>(d.size()) >= limits_.max_restarts) return std::nullopt;
  auto delay = limits_.initial_delay;
  for (std::size_t k = 0; k < d.size() && delay < limits_.max_delay; ++k) delay *= 2;
  d.push_back(now);
  return std::min(delay, limits_.max_delay);
}

std::string RestartPolicy::why(const std::string& name) const {
  return name + " died " + std::to_string(limits_.max_restarts + 1) + " times within " +
         std::to_string(limits_.window.count() / 1000) + " s (restarted " + std::to_string(limits_.max_restarts) +
         " times, the limit)";
}

}  // namespace vsearch::process
