// Multi-process test harness (see harness.hpp).
#include "harness.hpp"

#include <unistd.h>

#include <cmath>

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
  start(name, name, std::move(args));
}

void ServiceHarness::start(const std::string& name, const std::string& executable, std::vector<std::string> args) {
  process::ProcessSpec spec;
  spec.name = name;
  spec.executable = std::string(VSEARCH_BIN_DIR) + "/" + executable;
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

void wait_matched(ServiceHarness& h, const std::string& service, const char* topic) {
  EXPECT_TRUE(h.monitor.wait_for_matched(service, topic, 1, 10s)) << service << " never matched " << topic;
}

std::vector<ViewPose> look_around(ServiceHarness& h, int azimuths, const std::vector<double>& tilts_deg) {
  if (!h.robot) h.robot = std::make_unique<bus::RobotClient>(h.participant);
  bus::RobotClient& robot = *h.robot;
  std::vector<ViewPose> views;
  EXPECT_TRUE(robot.wait_ready(10s));
  wait_matched(h, "sim_plant", bus::kRobotCommand.name);
  if (!robot.state()) return views;
  const std::uint64_t processed_before = h.monitor.counter("map_server", "processed");
  std::vector<double> tilts;
  for (double t : tilts_deg) tilts.push_back(t * M_PI / 180);
  for (const auto& c : bus::look_around_commands(robot.state()->body(), azimuths, tilts, 1000 + h.commands_sent)) {
    ++h.commands_sent;
    const auto r = robot.execute(c, 10s);
    EXPECT_TRUE(r.has_value()) << "no result for command " << c.command_id();
    const auto& p = c.body_path().back();
    if (!r || !r->reached()) continue;
    views.push_back({p.x(), p.y(), p.yaw(), c.head_tilt()});
    // One view at a time: the next once the map server integrated this one.
    EXPECT_TRUE(process::Supervisor::wait_until(
        [&] { return h.monitor.counter("map_server", "processed") >= processed_before + views.size(); }, 20s));
  }
  return views;
}

}  // namespace vsearch::testing
