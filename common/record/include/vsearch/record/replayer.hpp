// The replayer: publishes a recording's samples again, each on its topic with its recorded DDS
// type and QoS, with the recorded timing scaled by a speed factor. A gate can hold each sample
// back (lockstep with live services: vsearch replay --recompute); the recorded timing then
// resumes from where the gate let go. Only checked files come here (read_mcap), so nothing of a
// corrupt record is ever published.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/record/mcap.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vsearch::record {

struct ReplayOptions {
  double speed = 1.0;                // 2: twice as fast; 0: as fast as the writers go
  std::vector<std::string> topics;   // replay only these (a name ending in '/' is a prefix); empty: all
  // Before each message (index into McapFile::messages): returns when it may be published, false
  // to stop the replay.
  std::function<bool(std::size_t index)> gate;
};

struct ReplayStats {
  std::uint64_t published = 0, failed = 0;  // failed: the writer refused (or timed out)
  std::map<std::string, std::uint64_t> per_topic;
  double seconds = 0;                       // wall time of the replay
  double recorded_seconds = 0;              // the replayed messages' recorded time span
  bool stopped = false;
};

class Replayer {
 public:
  // Creates its own participant and one writer per selected channel (type: the channel's
  // "dds_type" metadata, else its schema's name; QoS: its "qos_profile" when the profiles have
  // it, else its "reliability" and "durability"). Throws naming a channel it cannot replay.
  Replayer(const bus::BusOptions& bus, const McapFile& file, ReplayOptions options);
  ~Replayer();
  Replayer(const Replayer&) = delete;
  Replayer& operator=(const Replayer&) = delete;

  // The topics it will publish.
  std::vector<std::string> topics() const;
  // Waits until every writer has matched at least `readers` readers, or timeout; returns the
  // topics that have fewer.
  std::vector<std::string> wait_for_readers(std::chrono::milliseconds timeout, int readers = 1) const;
  // Publishes; returns when done or stop() is called (from another thread).
  ReplayStats run();
  void stop() { stop_ = true; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> stop_{false};
};

}  // namespace vsearch::record
