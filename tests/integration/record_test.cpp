// Recording and replay across processes over real DDS (domains 63-67): `vsearch record` keeps
// what was published byte for byte, in a file an independent MCAP checker accepts
// (tools/record/mcap_check.py); `vsearch replay` publishes it again with its timing and speed
// factor; a corrupt or truncated file is refused with the offset where it broke and nothing is
// published; a recorded exploration mission, its sensor side replayed into fresh services
// (`vsearch replay --recompute`), makes the same sequence of next views.
#include "harness.hpp"

#include "vsearch/record/mcap.hpp"
#include "vsearch/record/raw_type.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <mutex>
#include <set>
#include <thread>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kBin = VSEARCH_BIN_DIR;

msg::DepthCloud cloud(std::uint64_t view, std::size_t points) {
  msg::DepthCloud c;
  c.header().seq(view);
  c.header().frame_id("map");
  c.view_id(view);
  c.max_range(4.5f);
  std::vector<float> xyz(points * 3);
  for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = static_cast<float>(view * 1000 + i) * 0.001f;
  c.xyz(xyz);
  c.free_xyz(std::vector<float>(points % 7, 1.5f));
  return c;
}

int python_check(const fs::path& file) {
  // Debian's python (tools/setup.sh installs python3-zstandard there), not a PATH python without it.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const auto r = process::run_command({python, std::string(VSEARCH_SOURCE_DIR) + "/tools/record/mcap_check.py", file.string()}, 60s);
  return r.timed_out ? -1 : r.status.code;
}

TEST(Record, SamplesRecordedEqualSamplesPublished) {
  TempDir tmp("record");
  ServiceHarness h(63, tmp.path / "logs");
  const fs::path file = tmp.path / "rec.mcap";
  h.start("recorder", "vsearch", {"record", "--out", file.string(), "--name", "recorder"});

  auto clouds = h.participant.writer<msg::DepthCloudPubSubType>(bus::kSensorCloud);
  auto views = h.participant.writer<msg::NextViewPubSubType>(bus::kNextView);
  auto state = h.participant.writer<msg::RobotStatePubSubType>(bus::kRobotState);
  msg::RobotState rs;
  rs.body().x(1.25);
  rs.head_tilt(-0.3);
  rs.collisions(2);
  ASSERT_TRUE(state->write(rs));  // transient-local: the recorder gets it when it joins
  ASSERT_TRUE(clouds->wait_for_matched(1, 10s));
  ASSERT_TRUE(views->wait_for_matched(1, 10s));
  std::vector<msg::DepthCloud> sent_clouds;
  std::vector<msg::NextView> sent_views;
  for (std::uint64_t k = 0; k < 12; ++k) {
    sent_clouds.push_back(cloud(k, k == 5 ? 300000 : 50 * k));  // one 3.6 MB cloud
    ASSERT_TRUE(clouds->write(sent_clouds.back()));
    msg::NextView v;
    v.decision_id(k);
    v.config().x(0.5 * static_cast<double>(k));
    v.reason(k % 2 ? "wide" : "deep");
    v.path(std::vector<msg::Pose2D>(k));
    sent_views.push_back(v);
    ASSERT_TRUE(views->write(v));
  }
  ASSERT_TRUE(clouds->wait_for_acknowledgments(10s));
  ASSERT_TRUE(views->wait_for_acknowledgments(10s));
  ASSERT_TRUE(h.monitor.wait_for_state("recorder", "running", 5s));
  // Bad input: another program writes robot states on sensor/cloud. The recorder's reader there
  // has the clouds' type: the stranger is named in its log and counted, nothing else changes.
  {
    bus::Participant other(bus::BusOptions::from(63, "other"));
    bus::Writer<msg::RobotStatePubSubType> wrong(other, bus::kSensorCloud.name, bus::kSensorCloud.qos);
    EXPECT_TRUE(process::Supervisor::wait_until(
        [&] { return h.monitor.counter("recorder", "rejected.incompatible_writer") >= 1; }, 10s))
        << h.supervisor.read_log("recorder");
    wrong.write(rs);
  }
  std::this_thread::sleep_for(300ms);  // the recorder's status counters catch up
  const auto st = h.supervisor.stop("recorder", 10s);
  ASSERT_EQ(st.kind, process::ExitKind::kExited) << h.supervisor.read_log("recorder");
  ASSERT_EQ(st.code, 0) << h.supervisor.read_log("recorder");

  const record::McapFile f = record::read_mcap(file.string());
  std::map<std::string, std::vector<const record::McapMessage*>> by_topic;
  for (const auto& m : f.messages) by_topic[f.channel(m.channel_id)->topic].push_back(&m);
  ASSERT_EQ(by_topic[bus::kSensorCloud.name].size(), sent_clouds.size());
  ASSERT_EQ(by_topic[bus::kNextView.name].size(), sent_views.size());
  ASSERT_EQ(by_topic[bus::kRobotState.name].size(), 1u);
  // The bytes as they came: the writer's serialization, padded by RTPS to a multiple of 4 (what
  // every subscriber receives). Alignment gaps inside may hold stale bytes of the writer's reused
  // buffers (seen on vsearch/status), so the check is: the same length up to that padding, and
  // the recorded bytes decode to the sample sent, whose serialization is the one published.
  auto same = [](const std::vector<std::uint8_t>& recorded, const std::vector<std::uint8_t>& published,
                 const std::vector<std::uint8_t>& reencoded) {
    if (recorded.size() < published.size() || recorded.size() - published.size() > 3 || recorded.size() % 4 != 0)
      return ::testing::AssertionFailure() << "sizes " << recorded.size() << " / " << published.size();
    if (reencoded != published) return ::testing::AssertionFailure() << "decodes to another sample";
    return ::testing::AssertionSuccess();
  };
  for (std::size_t k = 0; k < sent_clouds.size(); ++k) {
    const auto& c = by_topic[bus::kSensorCloud.name][k]->data;
    const auto& v = by_topic[bus::kNextView.name][k]->data;
    const auto cd = record::decode<msg::DepthCloudPubSubType>(c);
    const auto vd = record::decode<msg::NextViewPubSubType>(v);
    EXPECT_EQ(cd, sent_clouds[k]) << k;
    EXPECT_EQ(vd, sent_views[k]) << k;
    EXPECT_TRUE(same(c, record::encode<msg::DepthCloudPubSubType>(sent_clouds[k]), record::encode<msg::DepthCloudPubSubType>(cd)))
        << k;
    EXPECT_TRUE(same(v, record::encode<msg::NextViewPubSubType>(sent_views[k]), record::encode<msg::NextViewPubSubType>(vd))) << k;
  }
  const auto& sb = by_topic[bus::kRobotState.name][0]->data;
  EXPECT_EQ(record::decode<msg::RobotStatePubSubType>(sb), rs);
  EXPECT_TRUE(same(sb, record::encode<msg::RobotStatePubSubType>(rs),
                   record::encode<msg::RobotStatePubSubType>(record::decode<msg::RobotStatePubSubType>(sb))));
  EXPECT_EQ(record::decode<msg::DepthCloudPubSubType>(by_topic[bus::kSensorCloud.name][5]->data).xyz().size(), 900000u);
  // Channels carry their type, QoS and the IDL as omgidl.
  for (const auto& c : f.channels) {
    if (c.topic != bus::kSensorCloud.name) continue;
    EXPECT_EQ(c.message_encoding, "cdr");
    EXPECT_EQ(c.metadata.at("dds_type"), "vsearch::msg::DepthCloud");
    EXPECT_EQ(c.metadata.at("qos_profile"), "stream");
    EXPECT_EQ(c.metadata.at("reliability"), "reliable");
    EXPECT_EQ(c.metadata.at("durability"), "volatile");
    const record::McapSchema* s = f.schema(c.schema_id);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->name, "vsearch::msg::DepthCloud");
    EXPECT_EQ(s->encoding, "omgidl");
    EXPECT_NE(s->data.find("struct DepthCloud"), std::string::npos);
    EXPECT_NE(s->data.find("struct Header"), std::string::npos);  // what it refers to comes along
  }
  EXPECT_EQ(python_check(file), 0);
}

// A file written here (McapWriter) with clouds 100 ms apart.
fs::path write_clouds(const fs::path& file, int n, std::vector<msg::DepthCloud>& sent) {
  record::McapWriter w(file.string(), {});
  const auto s = w.add_schema("vsearch::msg::DepthCloud", "omgidl", "module vsearch { module msg { struct DepthCloud; }; };");
  const auto c = w.add_channel(s, bus::kSensorCloud.name, "cdr",
                               {{"dds_type", "vsearch::msg::DepthCloud"}, {"qos_profile", "stream"}});
  for (int k = 0; k < n; ++k) {
    sent.push_back(cloud(static_cast<std::uint64_t>(k), 1000));
    const std::uint64_t t = 1700000000000000000ull + static_cast<std::uint64_t>(k) * 100000000ull;
    w.write({c, static_cast<std::uint32_t>(k + 1), t, t, record::encode<msg::DepthCloudPubSubType>(sent.back())});
  }
  w.close();
  return file;
}

struct CloudSink {
  std::mutex mutex;
  std::vector<msg::DepthCloud> got;
  std::vector<std::chrono::steady_clock::time_point> at;
  std::unique_ptr<bus::Reader<msg::DepthCloudPubSubType>> reader;
  explicit CloudSink(bus::Participant& p) {
    reader = p.reader<msg::DepthCloudPubSubType>(bus::kSensorCloud, [this](const msg::DepthCloud& c) {
      std::lock_guard<std::mutex> lock(mutex);
      got.push_back(c);
      at.push_back(std::chrono::steady_clock::now());
    });
  }
};

TEST(Replay, RepublishesWithItsTimingAndSpeed) {
  TempDir tmp("replay");
  std::vector<msg::DepthCloud> sent;
  const fs::path file = write_clouds(tmp.path / "clouds.mcap", 10, sent);
  for (const double speed : {1.0, 3.0}) {
    bus::Participant p(bus::BusOptions::from(64, "test"));
    CloudSink sink(p);
    const auto r = process::run_command({kBin + "/vsearch", "replay", file.string(), "--domain", "64", "--speed",
                                         std::to_string(speed)},
                                        60s);
    ASSERT_FALSE(r.timed_out);
    ASSERT_EQ(r.status.code, 0) << r.output;
    auto got = [&] {
      std::lock_guard<std::mutex> lock(sink.mutex);
      return sink.got.size();
    };
    ASSERT_TRUE(process::Supervisor::wait_until([&] { return got() == 10; }, 5s)) << "got " << got() << "\n" << r.output;
    std::lock_guard<std::mutex> lock(sink.mutex);
    for (std::size_t k = 0; k < sent.size(); ++k) EXPECT_EQ(sink.got[k], sent[k]) << k;
    const double span = std::chrono::duration<double>(sink.at.back() - sink.at.front()).count();
    // Recorded 0.9 s from first to last: never earlier than the timing says, not much later.
    EXPECT_GE(span, 0.9 / speed - 0.02) << "speed " << speed;
    EXPECT_LE(span, 0.9 / speed + 0.4) << "speed " << speed;
  }
}

TEST(Replay, RefusesACorruptOrTruncatedFileWithTheOffsetAndPublishesNothing) {
  TempDir tmp("replay_bad");
  std::vector<msg::DepthCloud> sent;
  const fs::path good = write_clouds(tmp.path / "good.mcap", 6, sent);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // A byte of the 4th cloud's points flipped (inside the chunk: its CRC no longer matches), and
  // the file cut in the middle of the chunk.
  std::string flipped = bytes;
  const std::string needle = std::string(reinterpret_cast<const char*>(&sent[3].xyz()[10]), 4);
  const auto at = flipped.find(needle);
  ASSERT_NE(at, std::string::npos);
  flipped[at] = static_cast<char>(flipped[at] ^ 0x40);
  std::ofstream(tmp.path / "flipped.mcap", std::ios::binary) << flipped;
  std::ofstream(tmp.path / "truncated.mcap", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  for (const char* name : {"flipped.mcap", "truncated.mcap"}) {
    const fs::path file = tmp.path / name;
    std::uint64_t offset = 0;
    try {
      record::read_mcap(file.string());
      FAIL() << name << " was accepted";
    } catch (const record::McapError& e) {
      offset = e.offset();
    }
    bus::Participant p(bus::BusOptions::from(65, "test"));
    CloudSink sink(p);
    const auto r = process::run_command({kBin + "/vsearch", "replay", file.string(), "--domain", "65"}, 60s);
    ASSERT_FALSE(r.timed_out);
    EXPECT_EQ(r.status.code, 1) << r.output;
    EXPECT_NE(r.output.find("offset " + std::to_string(offset)), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("nothing was published"), std::string::npos) << r.output;
    std::this_thread::sleep_for(1s);
    std::lock_guard<std::mutex> lock(sink.mutex);
    EXPECT_TRUE(sink.got.empty()) << name;
    EXPECT_NE(python_check(file), 0) << name;
  }
}

TEST(Replay, AMissionsSensorSideMakesTheSameNextViewsAgain) {
  TempDir tmp("replay_mission");
  const fs::path out = tmp.path / "explore";
  // The robot description from a folder that is gone when the recording is replayed (as a
  // container's /opt/vsearch is, on the host): the recording carries it.
  const fs::path robot = tmp.path / "elsewhere" / "hrp2.json";
  fs::create_directories(robot.parent_path());
  fs::copy_file(fs::path(VSEARCH_SOURCE_DIR) / "deploy" / "robots" / "hrp2.json", robot);
  const auto run = process::run_command({kBin + "/vsearch", "explore", "--views", "5", "--workers", "2", "--no-observable",
                                         "--robot", robot.string(), "--out", out.string(), "--domain", "66"},
                                        180s);
  ASSERT_FALSE(run.timed_out) << run.output;
  ASSERT_EQ(run.status.code, 0) << run.output;
  const fs::path file = out / "mission.mcap";
  ASSERT_TRUE(fs::exists(file)) << run.output;
  fs::remove_all(robot.parent_path());
  fs::remove_all(out / "state");  // the services' configs the launcher wrote
  EXPECT_EQ(python_check(file), 0);
  const record::McapFile f = record::read_mcap(file.string());
  std::map<std::string, int> count;
  for (const auto& m : f.messages) ++count[f.channel(m.channel_id)->topic];
  const auto metrics = nlohmann::json::parse(std::ifstream(out / "metrics.json"));
  EXPECT_EQ(metrics.at("recording"), file.string());
  for (const char* t : {"sensor/cloud", "robot/state", "gateway/view_reached", "map/delta", "vismap/candidates",
                        "rating/result", "mission/progress", "vsearch/status"})
    EXPECT_GT(count[t], 0) << t;
  // One channel per worker's job topic, found by discovery (which worker got jobs varies).
  std::set<std::string> topics;
  for (const auto& c : f.channels) topics.insert(c.topic);
  EXPECT_TRUE(topics.count("rating/job/w1") && topics.count("rating/job/w2"));
  EXPECT_GT(count["rating/job/w1"] + count["rating/job/w2"], 0);
  EXPECT_GE(count["planner/next_view"], 1);

  const fs::path rep = tmp.path / "replay";
  const auto replay = process::run_command({kBin + "/vsearch", "replay", file.string(), "--recompute", "--out", rep.string(),
                                            "--domain", "67"},
                                           180s);
  ASSERT_FALSE(replay.timed_out) << replay.output;
  const auto report = nlohmann::json::parse(std::ifstream(rep / "replay.json"));
  EXPECT_EQ(replay.status.code, 0) << replay.output << report.dump(2);
  EXPECT_EQ(report.at("recorded_next_views").get<int>(), count["planner/next_view"]);
  EXPECT_EQ(report.at("same").get<int>(), count["planner/next_view"]) << report.at("differed").dump(2);
  EXPECT_EQ(report.at("live_next_views").get<int>(), count["planner/next_view"]);
  EXPECT_EQ(report.at("refused_messages").get<int>(), 0);
  EXPECT_NE(replay.output.find(robot.string() + ": the recording's copy (not on this machine)"), std::string::npos)
      << replay.output;

  // A file given in its place that is not there either: said, by name, before anything starts.
  const auto missing = process::run_command({kBin + "/vsearch", "replay", file.string(), "--recompute", "--out",
                                             (tmp.path / "replay2").string(), "--domain", "67", "--file",
                                             robot.string() + "=/nonexistent/robot.json"},
                                            60s);
  EXPECT_EQ(missing.status.code, 1) << missing.output;
  EXPECT_NE(missing.output.find(robot.string() + " (given as /nonexistent/robot.json: no such file)"), std::string::npos)
      << missing.output;
}

}  // namespace
}  // namespace vsearch::testing
