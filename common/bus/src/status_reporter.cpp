// StatusReporter / StatusMonitor (see status_reporter.hpp).
#include "vsearch/bus/status_reporter.hpp"

#include "vsearch/bus/convert.hpp"

namespace vsearch::bus {

StatusReporter::StatusReporter(Participant& p, std::string service, const core::Counters& counters)
    : service_(std::move(service)),
      counters_(counters),
      bus_counters_(p.counters()),
      incarnation_(static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                                  std::chrono::system_clock::now().time_since_epoch())
                                                  .count())) {
  out_ = p.writer<msg::ServiceStatusPubSubType>(kServiceStatus);
}

void StatusReporter::publish(const std::string& state, const std::string& last_error) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!last_error.empty()) last_error_ = last_error;
  msg::ServiceStatus s;
  s.header().seq(++seq_);
  s.header().stamp(now_stamp());
  s.service(service_);
  s.state(state);
  std::vector<msg::Counter> cs;
  auto all = counters_.snapshot();
  for (const auto& [name, value] : bus_counters_.snapshot()) all[name] += value;
  for (const auto& [name, value] : all) {
    msg::Counter c;
    c.name(name);
    c.value(value);
    cs.push_back(c);
    if (name == "processed") s.processed(value);
  }
  {
    msg::Counter c;
    c.name("incarnation");
    c.value(incarnation_);
    cs.push_back(c);
  }
  for (auto& t : tracked_) {
    t.last = t.matched();
    msg::Counter c;
    c.name(t.name);
    c.value(static_cast<std::uint64_t>(t.last));
    cs.push_back(c);
  }
  last_publish_ = std::chrono::steady_clock::now();
  s.counters(cs);
  s.last_error(last_error_);
  out_->write(s);
}

void StatusReporter::tick(const std::string& state) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    bool due = std::chrono::steady_clock::now() - last_publish_ >= std::chrono::seconds(1);
    for (const auto& t : tracked_) due = due || t.matched() != t.last;
    if (!due) return;
  }
  publish(state);
}

StatusMonitor::StatusMonitor(Participant& p) {
  in_ = p.reader<msg::ServiceStatusPubSubType>(kServiceStatus, [this](const msg::ServiceStatus& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = latest_.find(s.service());
    // Newest by time stamp, so that a restarted service (whose sequence numbers start again,
    // and whose first samples a late-matching reader never sees) replaces the dead one.
    auto key = [](const msg::ServiceStatus& x) {
      return std::make_pair(x.header().stamp().sec(), x.header().stamp().nanosec());
    };
    if (it == latest_.end() || key(it->second) <= key(s))
      latest_[s.service()] = s;
  });
}

std::optional<msg::ServiceStatus> StatusMonitor::latest(const std::string& service) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = latest_.find(service);
  if (it == latest_.end()) return std::nullopt;
  return it->second;
}

bool StatusMonitor::wait_for_state(const std::string& service, const std::string& state,
                                   std::chrono::milliseconds timeout) const {
  return detail::wait_for(
      [&] {
        auto s = latest(service);
        return s && s->state() == state;
      },
      timeout);
}

std::uint64_t StatusMonitor::counter(const std::string& service, const std::string& name) const {
  auto s = latest(service);
  if (!s) return 0;
  for (const auto& c : s->counters())
    if (c.name() == name) return c.value();
  return 0;
}

}  // namespace vsearch::bus

namespace vsearch::bus {

bool StatusMonitor::wait_for_matched(const std::string& service, const std::string& topic, int n,
                                     std::chrono::milliseconds timeout) const {
  return detail::wait_for([&] { return counter(service, "matched." + topic) >= static_cast<std::uint64_t>(n); },
                          timeout);
}

}  // namespace vsearch::bus
