// Component tests of the DDS plumbing on a private domain (41): typed endpoints, multi-MB
// samples arriving whole, late joiners getting the latest state, request/reply, bad options,
// malformed samples from a stranger refused and counted; the belief's JSON form (no DDS).
#include "vsearch/bus/convert_json.hpp"
#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"

#include "vsearch/record/raw_type.hpp"

#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <thread>

namespace vsearch::bus {
namespace {

constexpr int kDomain = 41;
using namespace std::chrono_literals;

// The planner's checkpoint keeps beliefs as JSON: the places go and come back whole; a file of
// an earlier version (no places) still reads; a non-finite place is refused by name.
TEST(ConvertJson, BeliefPlacesRoundTrip) {
  msg::TargetBelief b;
  b.version(3);
  b.best_x(1.0);
  msg::MassPlace q;
  q.x(2.5);
  q.y(3.25);
  q.z(0.07);
  q.mass(0.4);
  q.concentration(16.0);
  b.places({q, q});
  const nlohmann::json j = to_json(b);
  ASSERT_EQ(j.at("places").size(), 2u);
  EXPECT_EQ(j.at("places"), places_to_json(b));
  const msg::TargetBelief back = belief_from_json(j);
  ASSERT_EQ(back.places().size(), 2u);
  EXPECT_EQ(back.places()[1].y(), 3.25);
  EXPECT_EQ(back.places()[1].concentration(), 16.0);
  nlohmann::json old = j;
  old.erase("places");
  EXPECT_TRUE(belief_from_json(old).places().empty());
  nlohmann::json bad = j;
  bad["places"][0][3] = std::nan("");
  try {
    belief_from_json(bad);
    ADD_FAILURE() << "a non-finite place was read";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("places"), std::string::npos) << e.what();
  }
}

TEST(Bus, StreamSamplesArriveInOrder) {
  Participant a(BusOptions::from(kDomain, "a"));
  Participant b(BusOptions::from(kDomain, "b"));
  std::mutex m;
  std::vector<std::uint64_t> got;
  auto reader = b.reader<msg::ServiceRequestPubSubType>(
      TopicSpec{"test/stream", "stream"}, [&](const msg::ServiceRequest& r) {
        std::lock_guard<std::mutex> lock(m);
        got.push_back(r.correlation_id());
      });
  auto writer = a.writer<msg::ServiceRequestPubSubType>(TopicSpec{"test/stream", "stream"});
  ASSERT_TRUE(writer->wait_for_matched(1, 5s));
  ASSERT_TRUE(reader->wait_for_matched(1, 5s));
  for (std::uint64_t i = 0; i < 200; ++i) {
    msg::ServiceRequest r;
    r.correlation_id(i);
    ASSERT_TRUE(writer->write(r));
  }
  ASSERT_TRUE(detail::wait_for([&] { std::lock_guard<std::mutex> l(m); return got.size() == 200; }, 5s));
  for (std::uint64_t i = 0; i < 200; ++i) EXPECT_EQ(got[i], i);
}

TEST(Bus, LargeSnapshotArrivesWholeForLateJoiner) {
  Participant a(BusOptions::from(kDomain, "server"));
  auto writer = a.writer<msg::MapSnapshotPubSubType>(kMapSnapshot);
  msg::MapSnapshot snap;
  snap.header().map_version(7);
  std::vector<std::uint8_t> bytes(6 * 1024 * 1024);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 131 + 7);
  snap.octree_bt(bytes);
  ASSERT_TRUE(writer->write(snap));

  // A participant that joins after the write still gets the latest snapshot, whole.
  Participant b(BusOptions::from(kDomain, "late"));
  std::atomic<bool> ok{false};
  std::atomic<std::size_t> size{0};
  auto reader = b.reader<msg::MapSnapshotPubSubType>(kMapSnapshot, [&](const msg::MapSnapshot& s) {
    size = s.octree_bt().size();
    ok = s.header().map_version() == 7 && s.octree_bt() == bytes;
  });
  ASSERT_TRUE(detail::wait_for([&] { return ok.load(); }, 10s)) << "received " << size << " bytes";
}

TEST(Bus, RequestReplyMatchesCorrelationIds) {
  Participant a(BusOptions::from(kDomain, "client"));
  Participant b(BusOptions::from(kDomain, "service"));
  Replier replier(b, "echo", [](const std::string& op, const std::string& body) {
    if (op == "fail") throw std::runtime_error("asked to fail");
    return Reply{0, op, body + body};
  });
  Replier other(b, "other", [](const std::string&, const std::string&) { return Reply{5, "other", ""}; });
  Requester req(a, "client-1");
  for (int i = 0; i < 5; ++i) {
    auto r = req.call("echo", "twice", std::to_string(i), 5s);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->error_code, 0);
    EXPECT_EQ(r->body_json, std::to_string(i) + std::to_string(i));
  }
  auto f = req.call("echo", "fail", "", 5s);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->error_code, -1);
  EXPECT_EQ(f->message, "asked to fail");
  EXPECT_FALSE(req.call("nobody", "x", "", 300ms).has_value());
}

TEST(Bus, RequestToAServiceThatStartsLateIsAnsweredOnce) {
  Participant a(BusOptions::from(kDomain, "early_client"));
  Requester req(a, "client-2");
  std::atomic<int> calls{0};
  std::optional<Reply> reply;
  std::thread caller([&] { reply = req.call("late", "op", "", 10s); });
  std::this_thread::sleep_for(300ms);  // the call is waiting (and resending) before the service exists
  Participant b(BusOptions::from(kDomain, "late_service"));
  Replier replier(b, "late", [&](const std::string&, const std::string&) {
    ++calls;
    return Reply{0, "ok", ""};
  });
  caller.join();
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->message, "ok");
  EXPECT_EQ(calls.load(), 1);  // resent requests are answered from the cache, not run again
}

TEST(Bus, StatusMonitorSeesCounters) {
  Participant a(BusOptions::from(kDomain, "svc"));
  core::Counters counters;
  counters.add("processed", 3);
  counters.add("rejected.nan_point", 2);
  StatusReporter reporter(a, "svc", counters);
  reporter.publish("running");
  Participant b(BusOptions::from(kDomain, "mon"));
  StatusMonitor monitor(b);
  ASSERT_TRUE(monitor.wait_for_state("svc", "running", 5s));
  EXPECT_EQ(monitor.counter("svc", "rejected.nan_point"), 2u);
  EXPECT_EQ(monitor.latest("svc")->processed(), 3u);
}

TEST(Bus, StatusReportsWhenATrackedReaderMatches) {
  Participant a(BusOptions::from(kDomain, "svc2"));
  core::Counters counters;
  StatusReporter reporter(a, "svc2", counters);
  auto reader = a.reader<msg::ServiceRequestPubSubType>(TopicSpec{"test/tracked", "stream"},
                                                        [](const msg::ServiceRequest&) {});
  reporter.track(*reader, "test/tracked");
  reporter.publish("running");
  Participant b(BusOptions::from(kDomain, "mon2"));
  StatusMonitor monitor(b);
  ASSERT_TRUE(monitor.wait_for_state("svc2", "running", 5s));
  EXPECT_EQ(monitor.counter("svc2", "matched.test/tracked"), 0u);
  auto writer = b.writer<msg::ServiceRequestPubSubType>(TopicSpec{"test/tracked", "stream"});
  // tick() publishes when the match count changes.
  ASSERT_TRUE(detail::wait_for(
      [&] {
        reporter.tick("running");
        return monitor.counter("svc2", "matched.test/tracked") == 1;
      },
      5s));
  EXPECT_TRUE(monitor.wait_for_matched("svc2", "test/tracked", 1, 1s));
}

// What a participant that is not ours may put on a topic: bytes that pass the CDR header but not
// the type (a bool byte of 2 makes fastcdr throw BadParamException, which the generated code
// does not catch), and a truncated payload. The reader refuses both, counts them, publishes the
// count, and still takes the good sample behind them.
TEST(Bus, MalformedSamplesAreRefusedCountedAndTheReaderGoesOn) {
  Participant a(BusOptions::from(kDomain, "stranger"));
  Participant b(BusOptions::from(kDomain, "svc3"));
  std::atomic<int> good{0}, other{0};
  auto reader = b.reader<msg::RobotStatePubSubType>(TopicSpec{"test/state", "stream"},
                                                    [&](const msg::RobotState& s) {
                                                      (s.collisions() == 7 ? good : other)++;
                                                    });
  fdds::Topic* topic = a.topic("test/state", new record::RawType(msg::RobotStatePubSubType().getName()));
  fdds::DataWriter* raw = a.publisher()->create_datawriter_with_profile(topic, "stream");
  ASSERT_NE(raw, nullptr);
  ASSERT_TRUE(reader->wait_for_matched(1, 5s));
  // Both ends: a volatile writer drops what it writes before it has matched the reader.
  ASSERT_TRUE(detail::wait_for(
      [&] {
        fdds::PublicationMatchedStatus st;
        raw->get_publication_matched_status(st);
        return st.current_count >= 1;
      },
      5s));
  msg::RobotState s;
  s.collisions(7);
  const auto still = record::encode<msg::RobotStatePubSubType>(s);
  s.moving(true);
  const auto moving = record::encode<msg::RobotStatePubSubType>(s);
  ASSERT_EQ(still.size(), moving.size());
  std::size_t at = 0;
  while (at < still.size() && still[at] == moving[at]) ++at;
  ASSERT_LT(at, still.size());
  record::RawSample bad_bool{still};
  bad_bool.bytes[at] = 2;
  record::RawSample truncated{std::vector<std::uint8_t>(still.begin(), still.begin() + 20)};
  record::RawSample ok{still};
  ASSERT_TRUE(raw->write(&bad_bool));
  ASSERT_TRUE(raw->write(&truncated));
  ASSERT_TRUE(raw->write(&ok));
  ASSERT_TRUE(detail::wait_for([&] { return good.load() == 1; }, 5s));
  EXPECT_EQ(other.load(), 0);
  EXPECT_EQ(b.counters().get("rejected.malformed_sample"), 2u);
  core::Counters mine;
  StatusReporter reporter(b, "svc3", mine);
  reporter.publish("running");
  StatusMonitor monitor(a);
  ASSERT_TRUE(monitor.wait_for_state("svc3", "running", 5s));
  EXPECT_EQ(monitor.counter("svc3", "rejected.malformed_sample"), 2u);
}

TEST(Bus, BadOptionsAreNamed) {
  EXPECT_THROW(validate_domain(233), BusError);
  EXPECT_THROW(validate_domain(-1), BusError);
  BusOptions o = BusOptions::from(kDomain, "x");
  o.profiles_file = "/nonexistent/profiles.xml";
  try {
    Participant p(o);
    FAIL() << "expected BusError";
  } catch (const BusError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/profiles.xml"), std::string::npos);
  }
  setenv("VSEARCH_DOMAIN_ID", "abc", 1);
  EXPECT_THROW(BusOptions::from(-1, "x"), BusError);
  setenv("VSEARCH_DOMAIN_ID", "17", 1);
  EXPECT_EQ(BusOptions::from(-1, "x").domain_id, 17);
  unsetenv("VSEARCH_DOMAIN_ID");
}

}  // namespace
}  // namespace vsearch::bus
