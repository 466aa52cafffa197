// When a dead service is started again, as systemd's Restart=on-failure with RestartSec and
// StartLimitBurst / StartLimitIntervalSec do it: after a backoff that doubles with each restart
// inside the window (initial, 2x, 4x, ... up to max_delay), and at most max_restarts times in any
// window; past that the policy gives up and the caller ends what it supervises with the reason.
// Pure logic on given times (no clock, no processes): the launcher drives it, tests step it.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vsearch::process {

struct RestartLimits {
  std::chrono::milliseconds initial_delay{250};
  std::chrono::milliseconds max_delay{4000};
  int max_restarts = 5;                 // in any window
  std::chrono::milliseconds window{60000};
};

class RestartPolicy {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RestartPolicy(RestartLimits limits = {});

  // `name` was found dead at `now`: how long to wait before starting it again, or nullopt when
  // it has used up its restarts in the window (then why() says so).
  std::optional<std::chrono::milliseconds> on_death(const std::string& name, Clock::time_point now);
  // Restarts of `name` inside the window ending at now.
  int recent(const std::string& name, Clock::time_point now) const;
  std::string why(const std::string& name) const;
  const RestartLimits& limits() const { return limits_; }

 private:
  RestartLimits limits_;
  std::map<std::string, std::vector<Clock::time_point>> deaths_;
};

}  // namespace vsearch::process
