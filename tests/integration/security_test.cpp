// DDS security between processes (domain 68), with the material tools/security/make_pki.sh
// makes: a participant with a certificate from the deployment's CA and permissions for a topic
// receives everything published on it; one with a foreign CA's certificate, one without security,
// and one whose permissions exclude the topic receive nothing of it (0 samples).
// Whole secure missions are tools/experiments/secure_missions.sh: with Fast DDS 2.9.1 about one
// in five loses an endpoint match between two authenticated services, so it is measured there,
// not asserted here.
#include "harness.hpp"

#include "vsearch/record/mcap.hpp"
#include "vsearch/record/raw_type.hpp"

#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>


#include <atomic>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kBin = VSEARCH_BIN_DIR;
const std::string kPki = std::string(VSEARCH_SOURCE_DIR) + "/tools/security/make_pki.sh";

void run_ok(const std::vector<std::string>& argv) {
  const auto r = process::run_command(argv, 60s);
  ASSERT_FALSE(r.timed_out) << argv[0];
  ASSERT_EQ(r.status.code, 0) << argv[0] << ": " << r.output;
}

struct Listener {
  std::atomic<int> clouds{0}, states{0};
  std::atomic<double> last_x{-1};  // robot/state is keep-last 1: the latest must arrive
  bool cloud_refused = false;
  std::unique_ptr<bus::Participant> p;
  std::unique_ptr<bus::Reader<msg::DepthCloudPubSubType>> cloud_in;
  std::unique_ptr<bus::Reader<msg::RobotStatePubSubType>> state_in;
  Listener(const std::string& name, const std::string& security_dir, const std::string& identity) {
    bus::BusOptions o = bus::BusOptions::from(68, name);
    o.security_dir = security_dir;
    o.identity = identity;
    p = std::make_unique<bus::Participant>(o);
    try {
      cloud_in = p->reader<msg::DepthCloudPubSubType>(bus::kSensorCloud, [this](const msg::DepthCloud&) { ++clouds; });
    } catch (const bus::BusError&) {
      cloud_refused = true;  // access control: its permissions do not allow the topic
    }
    state_in = p->reader<msg::RobotStatePubSubType>(bus::kRobotState, [this](const msg::RobotState& s) {
      ++states;
      last_x = s.body().x();
    });
  }
};

TEST(Security, OnlyPermittedParticipantsOfTheDeploymentReceive) {
  TempDir tmp("security");
  const fs::path pki = tmp.path / "pki", foreign = tmp.path / "foreign";
  run_ok({kPki, pki.string(), "replay", "listener", "restricted"});
  run_ok({kPki, foreign.string(), "listener"});
  // "restricted" may subscribe to robot/state only (signed by the deployment's CA).
  {
    std::ifstream in(pki / "permissions" / "restricted.xml");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string xml = std::regex_replace(ss.str(), std::regex("<subscribe><topics><topic>\\*</topic>"),
                                               "<subscribe><topics><topic>robot/state</topic>");
    ASSERT_NE(xml, ss.str());
    std::ofstream(pki / "permissions" / "restricted.xml") << xml;
    run_ok({"openssl", "smime", "-sign", "-in", (pki / "permissions" / "restricted.xml").string(), "-text", "-out",
            (pki / "permissions" / "restricted.p7s").string(), "-signer", (pki / "ca.cert.pem").string(), "-inkey",
            (pki / "ca.key.pem").string()});
  }
  // What the publisher (vsearch replay, identity "replay") will publish: 10 clouds (stream: every
  // one arrives), 10 robot states (state: keep-last 1, the latest arrives).
  const fs::path file = tmp.path / "talk.mcap";
  {
    record::McapWriter w(file.string(), {});
    const auto cc = w.add_channel(0, bus::kSensorCloud.name, "cdr", {{"dds_type", "vsearch::msg::DepthCloud"}, {"qos_profile", "stream"}});
    const auto sc = w.add_channel(0, bus::kRobotState.name, "cdr", {{"dds_type", "vsearch::msg::RobotState"}, {"qos_profile", "state"}});
    for (std::uint32_t k = 0; k < 10; ++k) {
      msg::DepthCloud c;
      c.view_id(k);
      c.xyz(std::vector<float>(3000, 0.5f));
      msg::RobotState s;
      s.body().x(k);
      const std::uint64_t t = 1700000000000000000ull + k * 50000000ull;
      w.write({cc, k + 1, t, t, record::encode<msg::DepthCloudPubSubType>(c)});
      w.write({sc, k + 1, t + 1, t + 1, record::encode<msg::RobotStatePubSubType>(s)});
    }
    w.close();
  }
  Listener permitted("listener", pki.string(), "listener");
  Listener restricted("restricted", pki.string(), "restricted");
  Listener stranger("stranger", foreign.string(), "listener");  // a certificate of another CA
  Listener plain("plain", "", "");                                 // no security at all
  // The replay waits (8 s at most) for 2 readers per topic: robot/state has them once both the
  // permitted and the restricted listener have authenticated; sensor/cloud never does (only the
  // permitted one may read it), so it waits the whole 8 s.
  const auto r = process::run_command({kBin + "/vsearch", "replay", file.string(), "--domain", "68", "--readers", "2",
                                       "--wait", "8"},
                                      90s,
                                      {{"VSEARCH_SECURITY_DIR", pki.string()}});
  ASSERT_FALSE(r.timed_out) << r.output;
  ASSERT_EQ(r.status.code, 0) << r.output;
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return permitted.clouds == 10 && permitted.last_x == 9; }, 5s));
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return restricted.last_x == 9; }, 5s));
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(permitted.clouds, 10);
  EXPECT_GE(permitted.states, 1);
  EXPECT_EQ(permitted.last_x, 9);
  EXPECT_TRUE(restricted.cloud_refused);
  EXPECT_EQ(restricted.clouds, 0);
  EXPECT_EQ(restricted.last_x, 9);  // authenticated: the topics it may read arrive
  EXPECT_FALSE(stranger.cloud_refused);
  EXPECT_EQ(stranger.clouds, 0);
  EXPECT_EQ(stranger.states, 0);
  EXPECT_EQ(plain.clouds, 0);
  EXPECT_EQ(plain.states, 0);
}

}  // namespace
}  // namespace vsearch::testing
