// The replayer (see replayer.hpp): MCAP messages -> raw writers, with the recorded timing.
#include "vsearch/record/replayer.hpp"

#include "vsearch/core/log.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/record/schemas.hpp"

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include <thread>

namespace vsearch::record {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {
std::string meta(const McapChannel& c, const std::string& key) {
  auto it = c.metadata.find(key);
  return it == c.metadata.end() ? std::string() : it->second;
}
}  // namespace

struct Replayer::Impl {
  const McapFile& file;
  ReplayOptions options;
  std::unique_ptr<bus::Participant> participant;
  struct Out {
    std::string topic;
    fdds::DataWriter* writer = nullptr;
  };
  std::map<std::uint16_t, Out> writers;  // by channel id
  Impl(const McapFile& f, ReplayOptions o) : file(f), options(std::move(o)) {}
};

Replayer::Replayer(const bus::BusOptions& bus, const McapFile& file, ReplayOptions options)
    : impl_(std::make_unique<Impl>(file, std::move(options))) {
  impl_->participant = std::make_unique<bus::Participant>(bus);
  auto& p = *impl_->participant;
  for (const auto& c : file.channels) {
    if (!topic_selected(impl_->options.topics, c.topic)) continue;
    if (c.message_encoding != "cdr")
      throw std::runtime_error("channel '" + c.topic + "' has message encoding '" + c.message_encoding + "', not cdr");
    std::string type = meta(c, "dds_type");
    if (type.empty())
      if (const McapSchema* s = file.schema(c.schema_id)) type = s->name;
    if (type.empty()) throw std::runtime_error("channel '" + c.topic + "' names no DDS type (no dds_type, no schema)");
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    const std::string profile = meta(c, "qos_profile");
    if (profile.empty() || p.publisher()->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      qos = fdds::DATAWRITER_QOS_DEFAULT;
      qos.reliability().kind =
          meta(c, "reliability") == "best_effort" ? fdds::BEST_EFFORT_RELIABILITY_QOS : fdds::RELIABLE_RELIABILITY_QOS;
      qos.durability().kind =
          meta(c, "durability") == "transient_local" ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
      qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    }
    qos.endpoint().history_memory_policy = rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    fdds::Topic* topic = p.topic(c.topic, new RawType(type));
    fdds::DataWriter* w = p.publisher()->create_datawriter(topic, qos);
    if (!w) throw std::runtime_error("cannot create a writer on '" + c.topic + "' (" + type + ")");
    impl_->writers[c.id] = {c.topic, w};
  }
}

Replayer::~Replayer() = default;  // the participant deletes its writers

std::vector<std::string> Replayer::topics() const {
  std::vector<std::string> out;
  for (const auto& [id, w] : impl_->writers) out.push_back(w.topic);
  return out;
}

std::vector<std::string> Replayer::wait_for_readers(std::chrono::milliseconds timeout, int readers) const {
  const auto end = std::chrono::steady_clock::now() + timeout;
  std::vector<std::string> missing;
  do {
    missing.clear();
    for (const auto& [id, w] : impl_->writers) {
      fdds::PublicationMatchedStatus s;
      w.writer->get_publication_matched_status(s);
      if (s.current_count < readers) missing.push_back(w.topic);
    }
    if (missing.empty()) {
      // The writer saw the readers; a volatile reader that has not yet seen the writer misses
      // what comes first (DDS_NOTES): give discovery's other half a moment.
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (std::chrono::steady_clock::now() < end);
  return missing;
}

ReplayStats Replayer::run() {
  ReplayStats st;
  const auto& msgs = impl_->file.messages;
  const auto t_start = std::chrono::steady_clock::now();
  auto wall0 = t_start;
  std::uint64_t log0 = 0, first = 0, last = 0;
  bool started = false;
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    const auto& m = msgs[i];
    auto it = impl_->writers.find(m.channel_id);
    if (it == impl_->writers.end()) continue;
    if (stop_) {
      st.stopped = true;
      break;
    }
    if (impl_->options.gate) {
      const auto g0 = std::chrono::steady_clock::now();
      if (!impl_->options.gate(i)) {
        st.stopped = true;
        break;
      }
      wall0 += std::chrono::steady_clock::now() - g0;  // the recorded timing resumes after the gate
    }
    if (!started) {
      started = true;
      log0 = first = m.log_time;
      wall0 = std::chrono::steady_clock::now();
    }
    if (impl_->options.speed > 0 && m.log_time > log0) {
      const double dt = static_cast<double>(m.log_time - log0) * 1e-9 / impl_->options.speed;
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(dt)));
    }
    last = std::max(last, m.log_time);
    RawSample s;
    s.bytes = m.data;
    if (it->second.writer->write(&s)) {
      ++st.published;
      ++st.per_topic[it->second.topic];
    } else {
      ++st.failed;
      core::log_warn("replay: the writer on '", it->second.topic, "' refused message ", i);
    }
  }
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  st.recorded_seconds = started ? static_cast<double>(last - first) * 1e-9 : 0.0;
  return st;
}

}  // namespace vsearch::record
