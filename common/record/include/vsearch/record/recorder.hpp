// The recorder: subscribes to every topic a running vsearch system publishes (a TopicTap:
// found by DDS discovery, so rating/job/<id> and topics of other programs come too) and
// writes MCAP: one channel per topic with its DDS type and QoS in the channel's metadata, the
// samples' CDR bytes as they came, and the IDL as "omgidl" schemas, so that MCAP readers and
// Foxglove open the file.
//
//   record::Recorder rec(bus::BusOptions::from(domain, "recorder"), {.path = "run.mcap"});
//   while (!stop) { rec.poll(); sleep(20 ms); }
//   rec.close();
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/record/mcap.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace vsearch::record {

struct RecorderOptions {
  std::string path;                  // the MCAP file (truncated)
  std::vector<std::string> topics;   // record only these (a name ending in '/' is a prefix); empty: all
  std::vector<McapMetadata> metadata;
  std::size_t chunk_size = 1 << 20;
  std::string compression = "zstd";  // the chunks' ("" or "zstd"; McapWriter::Options)
  // zstd level 1: the recorder shares the cores with the services; BM_McapWrite measures level 1
  // about 1.45x faster than level 3 for 1 % more bytes.
  int compression_level = 1;
};

struct TopicRecord {
  std::string topic, type, qos_profile, reliability, durability;
  std::uint64_t messages = 0, bytes = 0;
};

class Recorder {
 public:
  // Creates its own participant (raw types only) and opens the file; throws on either.
  Recorder(const bus::BusOptions& bus, RecorderOptions options);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // From the main thread: subscribes to the topics discovered since the last call. Returns how
  // many readers it created.
  int poll();
  // Deletes the readers and closes the file (summary, footer). Idempotent; throws McapError on
  // an I/O error.
  void close();

  std::uint64_t messages() const;
  std::vector<TopicRecord> topics() const;
  // Writers whose QoS the reader made for their topic cannot match (durability, reliability).
  std::uint64_t incompatible_writers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsearch::record
