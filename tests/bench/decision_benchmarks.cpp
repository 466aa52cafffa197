// BM_Decision/<workers>: a new map version to the next view, across processes. The services run
// as processes on a private DDS domain (map_server, sim_plant in the lab, visibility_map with a
// 3 x 3 x 1 x 1 window so that it leaves about a thousand candidates, planner with K = 1000, and 1
// or 2 rating workers); each iteration turns the robot 30 degrees and captures a view, and times
// from the map server's delta of the new version (as received here) to the planner's next view of
// that version. The robot stays at its start (the planner's choice is not walked to: that is the
// gateway's, issue 5), so each decision rates the candidates of a growing map.
#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/robot_client.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/process/supervisor.hpp"

#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

namespace {

using namespace vsearch;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class System {
 public:
  explicit System(int workers) : dir_(std::filesystem::temp_directory_path() / ("vsearch-bm-decision-" + std::to_string(getpid()))),
                                 supervisor_((dir_ / "logs").string()) {
    std::filesystem::create_directories(dir_);
    const int domain = 60 + workers;
    std::ofstream(dir_ / "visibility_map.json") << nlohmann::json{{"window_xy", 3}, {"window_orientation", 1}}.dump();
    std::ofstream(dir_ / "planner.json") << nlohmann::json{{"max_candidates", 1000}, {"batch_size", 50}}.dump();
    auto start = [&](const std::string& name, const std::string& exe, std::vector<std::string> args) {
      process::ProcessSpec s;
      s.name = name;
      s.executable = std::string(VSEARCH_BIN_DIR) + "/" + exe;
      s.args = std::move(args);
      s.args.insert(s.args.end(), {"--domain", std::to_string(domain)});
      supervisor_.start(s);
    };
    participant_ = std::make_unique<bus::Participant>(bus::BusOptions::from(domain, "bench"));
    monitor_ = std::make_unique<bus::StatusMonitor>(*participant_);
    delta_in_ = participant_->reader<msg::MapDeltaPubSubType>(bus::kMapDelta, [this](const msg::MapDelta& d) {
      std::lock_guard<std::mutex> lock(m_);
      delta_at_.emplace(d.header().map_version(), Clock::now());
      cv_.notify_all();
    });
    view_in_ = participant_->reader<msg::NextViewPubSubType>(bus::kNextView, [this](const msg::NextView& v) {
      std::lock_guard<std::mutex> lock(m_);
      view_at_.emplace(v.header().map_version(), Clock::now());
      reasons_[v.header().map_version()] = v.reason();
      cv_.notify_all();
    });
    start("map_server", "map_server", {});
    start("sim_plant", "sim_plant", {"--scene", std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json"});
    start("visibility_map", "visibility_map", {"--config", (dir_ / "visibility_map.json").string()});
    start("planner", "planner", {"--config", (dir_ / "planner.json").string()});
    for (int w = 0; w < workers; ++w) start("rating_worker-" + std::to_string(w), "rating_worker", {"--id", "w" + std::to_string(w)});
    robot_ = std::make_unique<bus::RobotClient>(*participant_);
    ok_ = robot_->wait_ready(30s) && monitor_->wait_for_matched("sim_plant", bus::kRobotCommand.name, 1, 30s) &&
          monitor_->wait_for_matched("map_server", bus::kSensorCloud.name, 1, 30s) &&
          monitor_->wait_for_matched("planner", bus::kCandidates.name, 1, 30s) &&
          process::Supervisor::wait_until([&] { return monitor_->counter("planner", "workers.joined") >= static_cast<std::uint64_t>(workers); }, 30s);
    if (ok_) commands_ = bus::look_around_commands(robot_->state()->body(), 12, {-0.17}, 1);
    // Two views first: the floor in front is known, the robot has somewhere to go.
    for (int i = 0; ok_ && i < 2; ++i) ok_ = view().has_value();
  }
  ~System() {
    supervisor_.stop_all();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  bool ok() const { return ok_; }
  // One more view: ms from the delta of its map version to the next view of that version.
  std::optional<double> view() {
    const auto& c = commands_[next_++ % commands_.size()];
    const std::uint64_t version = ++version_;
    if (!robot_->execute(c, 20s)) return std::nullopt;
    std::unique_lock<std::mutex> lock(m_);
    if (!cv_.wait_for(lock, 20s, [&] { return delta_at_.count(version) && view_at_.count(version); })) return std::nullopt;
    last_reason_ = reasons_[version];
    return std::chrono::duration<double, std::milli>(view_at_[version] - delta_at_[version]).count();
  }
  std::string last_reason() const { return last_reason_; }

 private:
  std::filesystem::path dir_;
  process::Supervisor supervisor_;
  std::unique_ptr<bus::Participant> participant_;
  std::unique_ptr<bus::StatusMonitor> monitor_;
  std::unique_ptr<bus::RobotClient> robot_;
  std::unique_ptr<bus::Reader<msg::MapDeltaPubSubType>> delta_in_;
  std::unique_ptr<bus::Reader<msg::NextViewPubSubType>> view_in_;
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::uint64_t, Clock::time_point> delta_at_, view_at_;
  std::map<std::uint64_t, std::string> reasons_;
  std::vector<msg::RobotCommand> commands_;
  std::size_t next_ = 0;
  std::uint64_t version_ = 0;
  std::string last_reason_;
  bool ok_ = false;
};

void BM_Decision(benchmark::State& state) {
  System sys(static_cast<int>(state.range(0)));
  if (!sys.ok()) return state.SkipWithError("the services did not come up (logs in the temp dir)");
  double total = 0, worst = 0;
  int n = 0;
  for (auto _ : state) {
    const auto ms = sys.view();
    if (!ms) return state.SkipWithError("no next view for a new map version within 20 s");
    state.SetIterationTime(*ms / 1000.0);
    total += *ms;
    worst = std::max(worst, *ms);
    ++n;
  }
  state.counters["workers"] = static_cast<double>(state.range(0));
  state.counters["worst_ms"] = worst;
  state.counters["mean_ms"] = n ? total / n : 0;
  state.SetLabel(sys.last_reason());
}

}  // namespace

BENCHMARK(BM_Decision)->Arg(1)->Arg(2)->UseManualTime()->Iterations(10)->Unit(benchmark::kMillisecond);
