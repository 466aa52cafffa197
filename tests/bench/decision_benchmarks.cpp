// BM_Decision/<workers>: a new map version to the next view, across processes. The services run
// as processes on a private DDS domain (map_server, sim_plant in the lab, visibility_map with a
// 3 x 3 x 1 x 1 window so that it leaves about a thousand candidates, planner with K = 1000, and 1
// or 2 rating workers); each iteration turns the robot 30 degrees and captures a view, and times
// from the map server's delta of the new version (as received here) to the planner's next view of
// that version. The robot stays at its start (the planner's choice is not walked to: that is the
// gateway's, issue 5), so each decision rates the candidates of a growing map. Counters split the
// mean: to_candidates_ms (map server and visibility map), to_first_result_ms (the planner's
// examination, the jobs' transport, a worker's replica and view), rating_ms (first to last
// result), to_next_view_ms (the choice). /4 and /8 put more workers than cores on a 2-core machine.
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
#include <cstdio>
#include <cstdlib>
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
    const int domain = workers <= 2 ? 60 + workers : workers == 4 ? 78 : 79;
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
      decision_of_[v.header().map_version()] = v.decision_id();
      reasons_[v.header().map_version()] = v.reason();
      cv_.notify_all();
    });
    candidates_in_ = participant_->reader<msg::CandidateSetPubSubType>(
        bus::kCandidates, [this](const msg::CandidateSet& c) {
          std::lock_guard<std::mutex> lock(m_);
          candidates_at_.emplace(c.header().map_version(), Clock::now());
        });
    results_in_ = participant_->reader<msg::RatingResultPubSubType>(
        bus::kRatingResult, [this](const msg::RatingResult& r) {
          std::lock_guard<std::mutex> lock(m_);
          auto& [first, last] = results_at_[r.decision_id()];
          const auto now = Clock::now();
          if (first == Clock::time_point{}) first = now;
          last = now;
        });
    start("map_server", "map_server", {});
    start("sim_plant", "sim_plant", {"--scene", std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json"});
    start("visibility_map", "visibility_map", {"--config", (dir_ / "visibility_map.json").string()});
    start("planner", "planner", {"--config", (dir_ / "planner.json").string()});
    // VSEARCH_BENCH_EXTERNAL_WORKERS: the workers run elsewhere (other hosts, started by
    // tools/experiments/decision_scaling.sh on this domain); the benchmark waits for them.
    if (!std::getenv("VSEARCH_BENCH_EXTERNAL_WORKERS"))
      for (int w = 0; w < workers; ++w)
        start("rating_worker-" + std::to_string(w), "rating_worker", {"--id", "w" + std::to_string(w)});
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
    if (std::getenv("VSEARCH_BENCH_KEEP_LOGS")) {  // the services' logs, for a profile of the decision
      std::fprintf(stderr, "BM_Decision: logs kept in %s\n", (dir_ / "logs").c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  bool ok() const { return ok_; }
  // Where one decision's time went (ms): the map server's delta to the visibility map's candidates,
  // to the first rating result (the planner's examination, the jobs' transport, the workers'
  // replica and dense view), to the last one (rating), to the next view (choosing).
  struct Split {
    double candidates = 0, first_result = 0, last_result = 0, next_view = 0;
  };
  // One more view: ms from the delta of its map version to the next view of that version.
  std::optional<double> view(Split* split = nullptr) {
    const auto& c = commands_[next_++ % commands_.size()];
    const std::uint64_t version = ++version_;
    if (!robot_->execute(c, 20s)) return std::nullopt;
    std::unique_lock<std::mutex> lock(m_);
    if (!cv_.wait_for(lock, 20s, [&] { return delta_at_.count(version) && view_at_.count(version); })) return std::nullopt;
    last_reason_ = reasons_[version];
    auto ms = [&](Clock::time_point a, Clock::time_point b) {
      return std::chrono::duration<double, std::milli>(b - a).count();
    };
    const auto t0 = delta_at_[version], t3 = view_at_[version];
    if (split && candidates_at_.count(version) && results_at_.count(decision_of_[version])) {
      const auto [r0, r1] = results_at_[decision_of_[version]];
      const auto c = candidates_at_[version];
      *split = {ms(t0, c), ms(c, r0), ms(r0, r1), ms(r1, t3)};
    }
    return ms(t0, t3);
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
  std::unique_ptr<bus::Reader<msg::CandidateSetPubSubType>> candidates_in_;
  std::unique_ptr<bus::Reader<msg::RatingResultPubSubType>> results_in_;
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::uint64_t, Clock::time_point> delta_at_, view_at_, candidates_at_;        // by map version
  std::map<std::uint64_t, std::pair<Clock::time_point, Clock::time_point>> results_at_;  // by decision
  std::map<std::uint64_t, std::uint64_t> decision_of_;                                   // map version's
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
  System::Split sum;
  int n = 0, split_n = 0;
  for (auto _ : state) {
    System::Split split{-1, 0, 0, 0};
    const auto ms = sys.view(&split);
    if (!ms) return state.SkipWithError("no next view for a new map version within 20 s");
    if (split.candidates >= 0) {
      sum.candidates += split.candidates;
      sum.first_result += split.first_result;
      sum.last_result += split.last_result;
      sum.next_view += split.next_view;
      ++split_n;
    }
    state.SetIterationTime(*ms / 1000.0);
    total += *ms;
    worst = std::max(worst, *ms);
    ++n;
  }
  state.counters["workers"] = static_cast<double>(state.range(0));
  state.counters["worst_ms"] = worst;
  state.counters["mean_ms"] = n ? total / n : 0;
  if (split_n) {
    state.counters["to_candidates_ms"] = sum.candidates / split_n;
    state.counters["to_first_result_ms"] = sum.first_result / split_n;
    state.counters["rating_ms"] = sum.last_result / split_n;
    state.counters["to_next_view_ms"] = sum.next_view / split_n;
  }
  state.SetLabel(sys.last_reason());
}

}  // namespace

BENCHMARK(BM_Decision)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->UseManualTime()
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond);
