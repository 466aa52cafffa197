// TopicTap (see topic_tap.hpp): discovery -> raw readers -> a callback.
#include "vsearch/record/topic_tap.hpp"

#include "vsearch/core/log.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/record/schemas.hpp"

#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include <deque>
#include <map>
#include <mutex>

namespace vsearch::record {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {
struct Discovered {
  std::string topic, type;
  bool reliable = true, transient_local = false;
};
}  // namespace

struct TopicTap::Impl : public fdds::DomainParticipantListener {
  std::vector<std::string> selected;
  OnSample on_sample;
  std::unique_ptr<bus::Participant> participant;

  mutable std::mutex mutex;  // guards pending, channels' records, incompatible, closed
  std::deque<Discovered> pending;
  struct Channel : public fdds::DataReaderListener {
    Impl* owner = nullptr;
    std::size_t index = 0;
    TappedTopic topic;
    fdds::DataReader* reader = nullptr;
    void on_data_available(fdds::DataReader* r) override { owner->take(*this, r); }
  };
  std::map<std::string, std::unique_ptr<Channel>> channels;  // by topic
  std::uint64_t incompatible = 0;
  bool closed = false;

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    Discovered d;
    d.topic = info.info.topicName().to_string();
    d.type = info.info.typeName().to_string();
    d.reliable = info.info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    d.transient_local = info.info.m_qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS;
    if (!topic_selected(selected, d.topic)) return;
    std::lock_guard<std::mutex> lock(mutex);
    pending.push_back(std::move(d));
  }

  void take(Channel& c, fdds::DataReader* r) {
    RawSample sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const auto& ts = info.source_timestamp;
      on_sample(c.index, static_cast<std::uint64_t>(ts.seconds()) * 1000000000ull + ts.nanosec(), std::move(sample.bytes));
    }
  }
};

TopicTap::TopicTap(const bus::BusOptions& bus, std::vector<std::string> topics, OnSample on_sample)
    : impl_(std::make_unique<Impl>()) {
  impl_->selected = std::move(topics);
  impl_->on_sample = std::move(on_sample);
  bus::BusOptions o = bus;
  o.listener = impl_.get();
  impl_->participant = std::make_unique<bus::Participant>(o);
}

TopicTap::~TopicTap() { close(); }

int TopicTap::poll(const OnTopic& on_topic) {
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
      const auto& r = it->second->topic;
      // A reader matches writers at least as strong as itself (DDS durability and reliability).
      if ((r.durability == "transient_local" && !d.transient_local) || (r.reliability == "reliable" && !d.reliable) ||
          r.type != d.type) {
        ++impl_->incompatible;
        core::log_warn("a writer on '", d.topic, "' (", d.type, ") cannot match the tap's reader (", r.type, ", ",
                       r.reliability, ", ", r.durability, ")");
      }
      continue;
    }
    auto c = std::make_unique<Impl::Channel>();
    c->owner = impl_.get();
    c->index = impl_->channels.size();
    c->topic.topic = d.topic;
    c->topic.type = d.type;
    c->topic.reliability = d.reliable ? "reliable" : "best_effort";
    c->topic.durability = d.transient_local ? "transient_local" : "volatile";
    c->topic.qos_profile = known_qos_profile(d.topic).value_or("");
    Impl::Channel* raw = c.get();
    impl_->channels[d.topic] = std::move(c);
    lock.unlock();
    on_topic(raw->topic, raw->index);

    fdds::Topic* topic = impl_->participant->topic(d.topic, new RawType(d.type));
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    qos.reliability().kind = d.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = d.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    qos.endpoint().history_memory_policy = rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    raw->reader = impl_->participant->subscriber()->create_datareader(topic, qos, raw);
    if (!raw->reader) {
      core::log_error("cannot subscribe to '", d.topic, "' (", d.type, ")");
      continue;
    }
    ++created;
    core::log_info("subscribed to '", d.topic, "' (", d.type, ", ", raw->topic.reliability, ", ", raw->topic.durability, ")");
  }
  return created;
}

void TopicTap::close() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->closed) return;
    impl_->closed = true;
  }
  for (auto& [name, c] : impl_->channels)
    if (c->reader) {
      c->reader->set_listener(nullptr);
      impl_->participant->subscriber()->delete_datareader(c->reader);
      c->reader = nullptr;
    }
}

std::vector<TappedTopic> TopicTap::topics() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<TappedTopic> out;
  for (const auto& [name, c] : impl_->channels) out.push_back(c->topic);
  return out;
}

std::uint64_t TopicTap::incompatible_writers() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->incompatible;
}

}  // namespace vsearch::record
