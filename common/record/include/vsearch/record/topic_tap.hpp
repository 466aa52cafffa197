// TopicTap: subscribes to every topic a running vsearch system publishes, found by DDS
// discovery (not from a list, so rating/job/<id> and other programs' topics come too), with raw
// readers (raw_type.hpp): each sample's CDR bytes as they came. Its two users: the recorder
// (MCAP, recorder.hpp) and the live view (Foxglove WebSocket, common/live).
//
//   record::TopicTap tap(bus, {}, [&](std::size_t topic, std::uint64_t t_ns, std::vector<std::uint8_t>&& b) {...});
//   while (!stop) { tap.poll([&](const record::TappedTopic& t, std::size_t index) {...}); sleep(20 ms); }
//   tap.close();
#pragma once

#include "vsearch/bus/participant.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vsearch::record {

struct TappedTopic {
  std::string topic, type;
  std::string reliability, durability;  // of the reader made for it: "reliable"/"best_effort", "transient_local"/"volatile"
  std::string qos_profile;              // bus/topics.hpp's profile, "" for a topic vsearch does not know
};

class TopicTap {
 public:
  // Called from DDS's threads: the topic's index (order of subscription), the sample's source
  // time (ns since the epoch) and its bytes.
  using OnSample = std::function<void(std::size_t topic, std::uint64_t publish_ns, std::vector<std::uint8_t>&& bytes)>;
  using OnTopic = std::function<void(const TappedTopic& topic, std::size_t index)>;

  // Creates its own participant (raw types only); throws if it cannot. topics: only these (a name
  // ending in '/' is a prefix); empty: all.
  TopicTap(const bus::BusOptions& bus, std::vector<std::string> topics, OnSample on_sample);
  ~TopicTap();
  TopicTap(const TopicTap&) = delete;
  TopicTap& operator=(const TopicTap&) = delete;

  // From one thread: subscribes to the topics discovered since the last call. on_topic comes
  // before the topic's reader exists, so no sample comes for a topic not announced. Returns how
  // many readers it made.
  int poll(const OnTopic& on_topic);
  // Deletes the readers: no sample comes once it returns. Idempotent.
  void close();

  std::vector<TappedTopic> topics() const;
  // Writers whose QoS the reader made for their topic cannot match (durability, reliability, type).
  std::uint64_t incompatible_writers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsearch::record
