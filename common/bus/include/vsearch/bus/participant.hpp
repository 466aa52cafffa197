// DDS plumbing over Fast DDS 2.9: a participant built from the XML profiles in deploy/qos,
// typed writers and readers on the topics of topics.hpp, and "wait until matched".
//
//   bus::Participant p(bus::BusOptions::from_args(domain, "map_server"));
//   auto cloud_in = p.reader<msg::DepthCloudPubSubType>(bus::kSensorCloud,
//       [&](const msg::DepthCloud& c) { ... });
//   auto delta_out = p.writer<msg::MapDeltaPubSubType>(bus::kMapDelta);
//   delta_out->write(delta);
//
// Endpoints must be destroyed before their participant (declare the participant first).
#pragma once

#include "vsearch/bus/topics.hpp"
#include "vsearch/core/counters.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <chrono>
#include <optional>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace vsearch::bus {

namespace fdds = eprosima::fastdds::dds;

class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BusOptions {
  int domain_id = 0;
  std::string profiles_file;  // XML QoS profiles
  std::string participant_profile = "vsearch_participant";
  std::string name;           // participant name (the service)
  // DDS Security (tools/security/make_pki.sh's directory; "" = off): authentication (PKI-DH)
  // with DIR/<identity>.cert.pem, access control with DIR/governance.p7s and
  // DIR/permissions/<identity>.p7s, AES-GCM-GMAC. identity "" = the name up to its first '-'
  // (rating_worker-w1 -> rating_worker). From $VSEARCH_SECURITY_DIR, $VSEARCH_SECURITY_IDENTITY.
  std::string security_dir;
  std::string identity;
  // A lossy network (tests, experiments): > 0 replaces the transports with Fast DDS's test
  // UDPv4 transport dropping this percentage of DATA and DATA_FRAG messages. From
  // $VSEARCH_DROP_PERCENT (0..90; the launcher's --drop-percent sets it for every service).
  int drop_percent = 0;
  // Optional: told of discovered endpoints (the recorder); must outlive the participant.
  fdds::DomainParticipantListener* listener = nullptr;

  // domain: >= 0 as given on the command line, < 0: $VSEARCH_DOMAIN_ID, else 0.
  // Profiles: $VSEARCH_QOS_PROFILES (files separated by ':', loaded in order), else
  // deploy/qos/vsearch_profiles.xml of the source tree; the participant's profile:
  // $VSEARCH_PARTICIPANT_PROFILE, else "vsearch_participant".
  static BusOptions from(int domain, const std::string& name);
};

// Domain ids 0..232 are valid; above ~100 ports overlap the ephemeral range (DDS_NOTES).
void validate_domain(int domain_id);

class Participant;

// A generated type support whose deserialize never throws: fastcdr throws (BadParamException:
// a bool byte of 2, an enum out of range; NotEnoughMemory: a length past the payload) and the
// generated code catches only NotEnoughMemory, so one malformed sample from any participant
// escaped take_next_sample and ended the process. A sample that does not deserialize is
// refused (Fast DDS then drops it), counted as "rejected.malformed_sample" in the
// participant's counters (published by StatusReporter) and logged (the first few per type).
template <typename PubSubT>
class CheckedType : public PubSubT {
 public:
  explicit CheckedType(core::Counters* counters) : counters_(counters) {}
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    const char* what = "does not deserialize";
    try {
      if (PubSubT::deserialize(payload, data)) return true;
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
      what = "unknown exception";
    }
    refused(what);
    return false;
  }

 private:
  void refused(const char* what);
  core::Counters* counters_;
  std::atomic<std::uint64_t> refused_{0};
};

template <typename PubSubT>
class Writer {
 public:
  using Msg = typename PubSubT::type;
  Writer(Participant& p, const TopicSpec& topic);
  Writer(Participant& p, const std::string& topic, const std::string& qos);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool write(const Msg& m) { return writer_->write(const_cast<Msg*>(&m)); }
  int matched() const {
    fdds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const;
  // Blocks until every matched reliable reader acknowledged what was written, or timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;
  fdds::DataWriter* raw() const { return writer_; }

 private:
  Participant& participant_;
  fdds::DataWriter* writer_ = nullptr;
};

template <typename PubSubT>
class Reader : private fdds::DataReaderListener {
 public:
  using Msg = typename PubSubT::type;
  // on_sample runs on Fast DDS's receive thread; it must not throw (exceptions are caught,
  // logged and counted as "callback_errors").
  using Callback = std::function<void(const Msg&)>;
  Reader(Participant& p, const TopicSpec& topic, Callback on_sample);
  Reader(Participant& p, const std::string& topic, const std::string& qos, Callback on_sample);
  ~Reader() override;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const {
    fdds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return s.current_count;
  }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const;
  std::uint64_t callback_errors() const { return callback_errors_; }

 private:
  void on_data_available(fdds::DataReader* reader) override;
  Participant& participant_;
  Callback on_sample_;
  fdds::DataReader* reader_ = nullptr;
  std::atomic<std::uint64_t> callback_errors_{0};
};

class Participant {
 public:
  explicit Participant(const BusOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <typename PubSubT>
  std::unique_ptr<Writer<PubSubT>> writer(const TopicSpec& topic) {
    return std::make_unique<Writer<PubSubT>>(*this, topic);
  }
  template <typename PubSubT>
  std::unique_ptr<Reader<PubSubT>> reader(const TopicSpec& topic,
                                          typename Reader<PubSubT>::Callback cb) {
    return std::make_unique<Reader<PubSubT>>(*this, topic, std::move(cb));
  }

  const BusOptions& options() const { return options_; }
  fdds::DomainParticipant* raw() const { return participant_; }
  // What the bus itself refused: "rejected.malformed_sample" (samples that did not
  // deserialize), "rejected.callback_error" (a sample callback threw). StatusReporter publishes
  // them with the service's own counters.
  core::Counters& counters() { return counters_; }
  const core::Counters& counters() const { return counters_; }

  // Internal, for Writer / Reader: the topic of that name, registering its type once.
  fdds::Topic* topic(const std::string& name, fdds::TopicDataType* type_if_new);
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }

 private:
  BusOptions options_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, fdds::Topic*> topics_;
  core::Counters counters_;
};

namespace detail {
bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout);
void log_callback_error(const std::string& topic, const char* what);
// Logs the first 5 refusals of a type, then every 1000th.
void log_malformed(const std::string& type, const char* what, std::uint64_t nth);
}  // namespace detail

template <typename PubSubT>
void CheckedType<PubSubT>::refused(const char* what) {
  counters_->add("rejected.malformed_sample");
  detail::log_malformed(this->getName(), what, ++refused_);
}

// ---- templates ----

template <typename PubSubT>
Writer<PubSubT>::Writer(Participant& p, const TopicSpec& topic) : Writer(p, topic.name, topic.qos) {}

template <typename PubSubT>
Writer<PubSubT>::Writer(Participant& p, const std::string& topic, const std::string& qos)
    : participant_(p) {
  fdds::Topic* t = p.topic(topic, new CheckedType<PubSubT>(&p.counters()));
  writer_ = p.publisher()->create_datawriter_with_profile(t, qos);
  if (!writer_) throw BusError("cannot create a writer on '" + topic + "' with QoS profile '" + qos + "'");
}

template <typename PubSubT>
Writer<PubSubT>::~Writer() {
  if (writer_) participant_.publisher()->delete_datawriter(writer_);
}

template <typename PubSubT>
bool Writer<PubSubT>::wait_for_matched(int n, std::chrono::milliseconds timeout) const {
  return detail::wait_for([&] { return matched() >= n; }, timeout);
}

template <typename PubSubT>
bool Writer<PubSubT>::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  const auto ms = timeout.count();
  return writer_->wait_for_acknowledgments(
             eprosima::fastrtps::Duration_t(static_cast<int32_t>(ms / 1000),
                                            static_cast<uint32_t>((ms % 1000) * 1000000))) ==
         ReturnCode_t::RETCODE_OK;
}

template <typename PubSubT>
Reader<PubSubT>::Reader(Participant& p, const TopicSpec& topic, Callback on_sample)
    : Reader(p, topic.name, topic.qos, std::move(on_sample)) {}

template <typename PubSubT>
Reader<PubSubT>::Reader(Participant& p, const std::string& topic, const std::string& qos,
                        Callback on_sample)
    : participant_(p), on_sample_(std::move(on_sample)) {
  fdds::Topic* t = p.topic(topic, new CheckedType<PubSubT>(&p.counters()));
  reader_ = p.subscriber()->create_datareader_with_profile(t, qos, this);
  if (!reader_) throw BusError("cannot create a reader on '" + topic + "' with QoS profile '" + qos + "'");
}

template <typename PubSubT>
Reader<PubSubT>::~Reader() {
  if (reader_) {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
}

template <typename PubSubT>
bool Reader<PubSubT>::wait_for_matched(int n, std::chrono::milliseconds timeout) const {
  return detail::wait_for([&] { return matched() >= n; }, timeout);
}

template <typename PubSubT>
void Reader<PubSubT>::on_data_available(fdds::DataReader* reader) {
  // Nothing may leave this function: it runs on Fast DDS's receive thread, and an exception
  // there ends the process. CheckedType refuses malformed samples inside take_next_sample; the
  // outer catch is for anything else the take throws (counted, and the loop ends).
  Msg sample;
  fdds::SampleInfo info;
  const char* topic = reader->get_topicdescription()->get_name().c_str();
  try {
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      try {
        on_sample_(sample);
      } catch (const std::exception& e) {
        ++callback_errors_;
        participant_.counters().add("rejected.callback_error");
        detail::log_callback_error(topic, e.what());
      } catch (...) {
        ++callback_errors_;
        participant_.counters().add("rejected.callback_error");
        detail::log_callback_error(topic, "unknown exception");
      }
    }
  } catch (const std::exception& e) {
    participant_.counters().add("rejected.malformed_sample");
    detail::log_malformed(topic, e.what(), 1);
  } catch (...) {
    participant_.counters().add("rejected.malformed_sample");
    detail::log_malformed(topic, "unknown exception", 1);
  }
}

}  // namespace vsearch::bus
