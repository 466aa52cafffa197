// Publishes a service's ServiceStatus (state, processed count, counters of rejected input by
// reason, the participant's own among them (rejected.malformed_sample), last error, and
// "matched.<topic>": how many writers each tracked reader matched, and "incarnation": when the
// service started, in µs since the epoch, so that a restart is seen) on the status topic: on every change the node reports, when a tracked match count changes, and
// every second otherwise. Launchers and tests read it to know a service is up, that its
// readers see their publishers (a volatile reader misses what was written before it
// matched), and what it refused.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/core/counters.hpp"

#include <vsearch/msg/commonPubSubTypes.h>

#include <vector>

namespace vsearch::bus {

class StatusReporter {
 public:
  StatusReporter(Participant& p, std::string service, const core::Counters& counters);
  void publish(const std::string& state, const std::string& last_error = "");
  // Reports "matched.<topic>" = matched() of that reader or writer. Both ends count: a sample
  // reaches a volatile reader only once the writer has matched it, and the other way round.
  template <typename ReaderT>
  void track(const ReaderT& reader, const std::string& topic) {
    std::lock_guard<std::mutex> lock(mutex_);
    tracked_.push_back({"matched." + topic, [&reader] { return reader.matched(); }, -1});
  }
  // Called from a run loop: publishes when a tracked count changed or a second has passed.
  void tick(const std::string& state);

 private:
  std::string service_;
  const core::Counters& counters_;
  const core::Counters& bus_counters_;  // the participant's (malformed samples)
  std::uint64_t seq_ = 0;
  std::uint64_t incarnation_;  // when this reporter was made (µs since the epoch): a restart changes it
  std::string last_error_;
  struct Tracked {
    std::string name;
    std::function<int()> matched;
    int last;
  };
  std::vector<Tracked> tracked_;
  std::chrono::steady_clock::time_point last_publish_{};
  std::mutex mutex_;
  std::unique_ptr<Writer<msg::ServiceStatusPubSubType>> out_;
};

// A reader that keeps the latest status of every service.
class StatusMonitor {
 public:
  explicit StatusMonitor(Participant& p);
  std::optional<msg::ServiceStatus> latest(const std::string& service) const;
  bool wait_for_state(const std::string& service, const std::string& state,
                      std::chrono::milliseconds timeout) const;
  std::uint64_t counter(const std::string& service, const std::string& name) const;
  // Waits until the service's tracked endpoint on topic has matched at least n peers.
  bool wait_for_matched(const std::string& service, const std::string& topic, int n,
                        std::chrono::milliseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, msg::ServiceStatus> latest_;
  std::unique_ptr<Reader<msg::ServiceStatusPubSubType>> in_;
};

}  // namespace vsearch::bus
