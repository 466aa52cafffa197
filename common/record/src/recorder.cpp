// The recorder (see recorder.hpp): discovery -> raw readers -> MCAP.
#include "vsearch/record/recorder.hpp"

#include "vsearch/core/log.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/record/schemas.hpp"

#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include <chrono>
#include <deque>

namespace vsearch::record {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

McapWriter::Options writer_options(const RecorderOptions& o) {
  McapWriter::Options w;
  w.library = "vsearch recorder";
  w.chunk_size = o.chunk_size;
  w.compression = o.compression;
  w.compression_level = o.compression_level;
  return w;
}

struct Discovered {
  std::string topic, type;
  bool reliable = true, transient_local = false;
};

}  // namespace

struct Recorder::Impl : public fdds::DomainParticipantListener {
  RecorderOptions options;
  McapWriter mcap;
  std::unique_ptr<bus::Participant> participant;

  mutable std::mutex mutex;  // guards mcap, channels, pending, counters
  std::deque<Discovered> pending;
  std::map<std::string, std::uint16_t> schemas;  // type name -> schema id

  struct Channel : public fdds::DataReaderListener {
    Impl* owner = nullptr;
    std::uint16_t id = 0;
    std::uint32_t sequence = 0;
    TopicRecord record;
    fdds::DataReader* reader = nullptr;
    void on_data_available(fdds::DataReader* r) override { owner->take(*this, r); }
  };
  std::map<std::string, std::unique_ptr<Channel>> channels;  // by topic
  std::uint64_t messages = 0, incompatible = 0;
  bool closed = false;

  Impl(RecorderOptions o) : options(std::move(o)), mcap(options.path, writer_options(options)) {
    for (const auto& m : options.metadata) mcap.add_metadata(m);
  }

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    Discovered d;
    d.topic = info.info.topicName().to_string();
    d.type = info.info.typeName().to_string();
    d.reliable = info.info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    d.transient_local = info.info.m_qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS;
    if (!topic_selected(options.topics, d.topic)) return;
    std::lock_guard<std::mutex> lock(mutex);
    pending.push_back(std::move(d));
  }

  void take(Channel& c, fdds::DataReader* r) {
    RawSample sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      McapMessage m;
      const auto& ts = info.source_timestamp;
      m.publish_time = static_cast<std::uint64_t>(ts.seconds()) * 1000000000ull + ts.nanosec();
      m.data = std::move(sample.bytes);
      std::lock_guard<std::mutex> lock(mutex);
      if (closed) return;
      m.log_time = now_ns();  // under the lock: file order is log-time order
      m.channel_id = c.id;
      m.sequence = ++c.sequence;
      c.record.messages++;
      c.record.bytes += m.data.size();
      ++messages;
      try {
        mcap.write(m);
      } catch (const std::exception& e) {
        core::log_error("recorder: cannot write a sample of '", c.record.topic, "': ", e.what());
      }
    }
  }

  std::uint16_t schema_for(const std::string& type) {
    if (auto it = schemas.find(type); it != schemas.end()) return it->second;
    // vsearch's types carry the IDL; others are recorded without a schema (id 0).
    const std::uint16_t id = is_idl_type(type) ? mcap.add_schema(type, "omgidl", idl_text()) : 0;
    schemas[type] = id;
    return id;
  }
};

Recorder::Recorder(const bus::BusOptions& bus, RecorderOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  bus::BusOptions o = bus;
  o.listener = impl_.get();
  impl_->participant = std::make_unique<bus::Participant>(o);
}

Recorder::~Recorder() {
  try {
    close();
  } catch (const std::exception& e) {
    core::log_error("recorder: ", e.what());
  }
}

int Recorder::poll() {
  std::deque<Discovered> found;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->closed) return 0;
    found.swap(impl_->pending);
  }
  int created = 0;
  for (const auto& d : found) {
    std::unique_lock<std::mutex> lock(impl_->mutex);
    if (auto it = impl_->channels.find(d.topic); it != impl_->channels.end()) {
      const auto& r = it->second->record;
      // A reader matches writers at least as strong as itself (DDS durability and reliability).
      if ((r.durability == "transient_local" && !d.transient_local) || (r.reliability == "reliable" && !d.reliable) ||
          r.type != d.type) {
        ++impl_->incompatible;
        core::log_warn("recorder: a writer on '", d.topic, "' (", d.type, ") cannot match the recorder's reader (", r.type,
                       ", ", r.reliability, ", ", r.durability, ")");
      }
      continue;
    }
    auto c = std::make_unique<Impl::Channel>();
    c->owner = impl_.get();
    c->record.topic = d.topic;
    c->record.type = d.type;
    c->record.reliability = d.reliable ? "reliable" : "best_effort";
    c->record.durability = d.transient_local ? "transient_local" : "volatile";
    c->record.qos_profile = known_qos_profile(d.topic).value_or("");
    std::map<std::string, std::string> meta{{"dds_type", d.type},
                                            {"reliability", c->record.reliability},
                                            {"durability", c->record.durability}};
    if (!c->record.qos_profile.empty()) meta["qos_profile"] = c->record.qos_profile;
    c->id = impl_->mcap.add_channel(impl_->schema_for(d.type), d.topic, "cdr", meta);
    Impl::Channel* raw = c.get();
    impl_->channels[d.topic] = std::move(c);
    lock.unlock();

    fdds::Topic* topic = impl_->participant->topic(d.topic, new RawType(d.type));
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    qos.reliability().kind = d.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = d.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    qos.endpoint().history_memory_policy = rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    raw->reader = impl_->participant->subscriber()->create_datareader(topic, qos, raw);
    if (!raw->reader) {
      core::log_error("recorder: cannot subscribe to '", d.topic, "' (", d.type, ")");
      continue;
    }
    ++created;
    core::log_info("recording '", d.topic, "' (", d.type, ", ", raw->record.reliability, ", ", raw->record.durability, ")");
  }
  return created;
}

void Recorder::close() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->closed) return;
  }
  for (auto& [name, c] : impl_->channels)
    if (c->reader) {
      c->reader->set_listener(nullptr);
      impl_->participant->subscriber()->delete_datareader(c->reader);
      c->reader = nullptr;
    }
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->closed = true;
  impl_->mcap.close();
}

std::uint64_t Recorder::messages() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->messages;
}

std::vector<TopicRecord> Recorder::topics() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<TopicRecord> out;
  for (const auto& [name, c] : impl_->channels) out.push_back(c->record);
  return out;
}

std::uint64_t Recorder::incompatible_writers() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->incompatible;
}

}  // namespace vsearch::record
