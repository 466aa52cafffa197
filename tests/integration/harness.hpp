// Shared pieces of the multi-process tests: services started by the process supervisor on a
// private DDS domain, a test-side participant, and driving sim_plant through a look-around.
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/robot_client.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/process/supervisor.hpp"

#include <vsearch/msg/robotPubSubTypes.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace vsearch::testing {

// A fresh directory under the system temp dir, removed at destruction.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag);
  ~TempDir();
};

class ServiceHarness {
 public:
  ServiceHarness(int domain, const std::filesystem::path& log_dir);
  ~ServiceHarness();
  // Starts build/bin/<name> with args + --domain and waits until it reports "running".
  void start(const std::string& name, std::vector<std::string> args);
  // The same for a process labelled (logs, status name) otherwise than its executable.
  void start(const std::string& label, const std::string& executable, std::vector<std::string> args);
  void wait_running(const std::string& name);

  int domain;
  process::Supervisor supervisor;
  bus::Participant participant;
  bus::StatusMonitor monitor;
  bus::Requester requester;
  std::unique_ptr<bus::RobotClient> robot;  // one command writer for the harness's life
  std::uint64_t commands_sent = 0;  // command ids stay unique across look-arounds
};

struct ViewPose {
  double x, y, pan, tilt;
};

// Waits until the service's reader of topic matched a writer (volatile readers miss earlier
// samples).
void wait_matched(ServiceHarness& h, const std::string& service, const char* topic);

// Turns the robot on the spot through azimuths x tilts, one view each, each sent once the map
// server integrated the previous one, and returns the sensor configurations of the views.
std::vector<ViewPose> look_around(ServiceHarness& h, int azimuths, const std::vector<double>& tilts_deg);

}  // namespace vsearch::testing
