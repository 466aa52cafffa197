// The recorder (see recorder.hpp): the topic tap's raw samples -> MCAP.
#include "vsearch/record/recorder.hpp"

#include "vsearch/core/log.hpp"
#include "vsearch/record/schemas.hpp"
#include "vsearch/record/topic_tap.hpp"

#include <chrono>
#include <map>
#include <mutex>

namespace vsearch::record {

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

}  // namespace

struct Recorder::Impl {
  RecorderOptions options;
  McapWriter mcap;
  std::unique_ptr<TopicTap> tap;

  mutable std::mutex mutex;  // guards mcap, channels, counters, closed
  std::map<std::string, std::uint16_t> schemas;  // type name -> schema id
  struct Channel {
    std::uint16_t id = 0;
    std::uint32_t sequence = 0;
    TopicRecord record;
  };
  std::vector<Channel> channels;  // by the tap's topic index
  std::uint64_t messages = 0;
  bool closed = false;

  Impl(RecorderOptions o) : options(std::move(o)), mcap(options.path, writer_options(options)) {
    for (const auto& m : options.metadata) mcap.add_metadata(m);
  }

  void take(std::size_t index, std::uint64_t publish_ns, std::vector<std::uint8_t>&& bytes) {
    McapMessage m;
    m.publish_time = publish_ns;
    m.data = std::move(bytes);
    std::lock_guard<std::mutex> lock(mutex);
    if (closed || index >= channels.size()) return;
    Channel& c = channels[index];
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

  std::uint16_t schema_for(const std::string& type) {
    if (auto it = schemas.find(type); it != schemas.end()) return it->second;
    // vsearch's types carry the IDL; others are recorded without a schema (id 0).
    const std::uint16_t id = is_idl_type(type) ? mcap.add_schema(type, "omgidl", idl_text()) : 0;
    schemas[type] = id;
    return id;
  }
};

Recorder::Recorder(const bus::BusOptions& bus, RecorderOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  impl_->tap = std::make_unique<TopicTap>(bus, impl_->options.topics,
                                          [impl = impl_.get()](std::size_t i, std::uint64_t t, std::vector<std::uint8_t>&& b) {
                                            impl->take(i, t, std::move(b));
                                          });
}

Recorder::~Recorder() {
  try {
    close();
  } catch (const std::exception& e) {
    core::log_error("recorder: ", e.what());
  }
}

int Recorder::poll() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->closed) return 0;
  }
  return impl_->tap->poll([&](const TappedTopic& t, std::size_t index) {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    Impl::Channel c;
    c.record.topic = t.topic;
    c.record.type = t.type;
    c.record.reliability = t.reliability;
    c.record.durability = t.durability;
    c.record.qos_profile = t.qos_profile;
    std::map<std::string, std::string> meta{{"dds_type", t.type}, {"reliability", t.reliability}, {"durability", t.durability}};
    if (!t.qos_profile.empty()) meta["qos_profile"] = t.qos_profile;
    c.id = impl_->mcap.add_channel(impl_->schema_for(t.type), t.topic, "cdr", meta);
    if (impl_->channels.size() <= index) impl_->channels.resize(index + 1);
    impl_->channels[index] = std::move(c);
  });
}

void Recorder::close() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->closed) return;
  }
  impl_->tap->close();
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
  for (const auto& c : impl_->channels) out.push_back(c.record);
  return out;
}

std::uint64_t Recorder::incompatible_writers() const { return impl_->tap->incompatible_writers(); }

}  // namespace vsearch::record
