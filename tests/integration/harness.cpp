// Multi-process test harness (see harness.hpp).
#include "harness.hpp"

#include <unistd.h>

#include <cmath>
#include <condition_variable>

namespace vsearch::testing {

using namespace std::chrono_literals;

TempDir::TempDir(const std::string& tag) {
  path = std::filesystem::temp_directory_path() / ("vsearch-" + tag + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
}

ServiceHarness::ServiceHarness(int d, const std::filesystem::path& log_dir)
    : domain(d),
      supervisor(log_dir.string()),
      participant(bus::BusOptions::from(d, "test")),
      monitor(participant),
      requester(participant, "test") {}

ServiceHarness::~ServiceHarness() { supervisor.stop_all(); }

void ServiceHarness::start(const std::string& name, std::vector<std::string> args) {
  process::ProcessSpec spec;
  spec.name = name;
  spec.executable = std::string(VSEARCH_BIN_DIR) + "/" + name;
  spec.args = std::move(args);
  spec.args.push_back("--domain");
  spec.args.push_back(std::to_string(domain));
  supervisor.start(spec);
  wait_running(name);
}

void ServiceHarness::wait_running(const std::string& name) {
  const bool up = process::Supervisor::wait_until(
      [&] {
        auto s = monitor.latest(name);
        return (s && s->state() == "running") || !supervisor.running(name);
      },
      20s);
  ASSERT_TRUE(up && supervisor.running(name)) << name << " did not come up; log:\n" << supervisor.read_log(name);
}

std::vector<ViewPose> look_around(ServiceHarness& h, int azimuths, const std::vector<double>& tilts_deg) {
  auto out = h.participant.writer<msg::RobotCommandPubSubType>(bus::kRobotCommand);
  std::mutex m;
  std::condition_variable cv;
  std::map<std::uint64_t, msg::CommandResult> results;
  std::optional<msg::RobotState> state;
  auto in = h.participant.reader<msg::CommandResultPubSubType>(bus::kCommandResult, [&](const msg::CommandResult& r) {
    std::lock_guard<std::mutex> lock(m);
    results[r.command_id()] = r;
    cv.notify_all();
  });
  auto state_in = h.participant.reader<msg::RobotStatePubSubType>(bus::kRobotState, [&](const msg::RobotState& s) {
    std::lock_guard<std::mutex> lock(m);
    state = s;
  });
  EXPECT_TRUE(out->wait_for_matched(1, 10s));
  EXPECT_TRUE(in->wait_for_matched(1, 10s));
  EXPECT_TRUE(process::Supervisor::wait_until([&] { std::lock_guard<std::mutex> l(m); return state.has_value(); }, 10s));
  std::vector<ViewPose> views;
  if (!state) return views;
  const msg::Pose2D start = state->body();
  std::uint64_t id = 1000;
  for (int a = 0; a < azimuths; ++a) {
    for (double t : tilts_deg) {
      msg::RobotCommand c;
      c.command_id(++id);
      msg::Pose2D p = start;
      p.yaw(start.yaw() + 2 * M_PI * a / azimuths);
      c.body_path({p});
      c.head_tilt(t * M_PI / 180);
      c.capture_on_arrival(true);
      out->write(c);
      std::unique_lock<std::mutex> lock(m);
      EXPECT_TRUE(cv.wait_for(lock, 10s, [&] { return results.count(id) > 0; }));
      if (results.count(id) && results[id].reached()) views.push_back({p.x(), p.y(), p.yaw(), t * M_PI / 180});
    }
  }
  return views;
}

}  // namespace vsearch::testing
