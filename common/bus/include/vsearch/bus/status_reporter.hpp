// Publishes a service's ServiceStatus (state, processed count, counters of rejected input by
// reason, last error) on the status topic: on every change the node reports, and at most
// every period otherwise. Launchers and tests read it to know a service is up and what it
// refused.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/core/counters.hpp"

#include <vsearch/msg/commonPubSubTypes.h>

namespace vsearch::bus {

class StatusReporter {
 public:
  StatusReporter(Participant& p, std::string service, const core::Counters& counters);
  void publish(const std::string& state, const std::string& last_error = "");

 private:
  std::string service_;
  const core::Counters& counters_;
  std::uint64_t seq_ = 0;
  std::string last_error_;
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

 private:
  mutable std::mutex mutex_;
  std::map<std::string, msg::ServiceStatus> latest_;
  std::unique_ptr<Reader<msg::ServiceStatusPubSubType>> in_;
};

}  // namespace vsearch::bus
