// Integration: the planner and rating workers as processes, with sim_plant, the map server and
// the visibility map.
//   Decision (domain 47): after a look-around the planner rates the candidates of the current
//   map version over two workers and publishes a next view with an A* path; deciding again with
//   1, 2 and 3 workers gives the same ratings (digest) and the same view.
//   Failover (domain 48): a worker SIGKILLed in the middle of a decision is noticed within 1 s,
//   its jobs go to the other worker, no job is lost and the decision comes within 2 s of the kill.
//   Another host (domain 49): a worker in a Linux network namespace joined by a veth pair (made
//   and removed by the test; skipped, saying why, where namespaces cannot be made) takes jobs.
//   Bad input (domain 48): a job for a map version that never comes, NaN configurations, a result
//   from a worker for a job it was not given: refused, counted, logged; nothing crashes.
#include "harness.hpp"

#include <vsearch/msg/planningPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class NextViewWatch {
 public:
  explicit NextViewWatch(bus::Participant& p)
      : in_(p.reader<msg::NextViewPubSubType>(bus::kNextView, [this](const msg::NextView& v) {
          std::lock_guard<std::mutex> lock(m_);
          views_.push_back({v, Clock::now()});
        })) {}
  std::size_t count() const {
    std::lock_guard<std::mutex> lock(m_);
    return views_.size();
  }
  // The next view of that decision.
  std::optional<std::pair<msg::NextView, Clock::time_point>> wait_decision(std::uint64_t decision,
                                                                            std::chrono::milliseconds timeout) const {
    std::optional<std::pair<msg::NextView, Clock::time_point>> out;
    process::Supervisor::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(m_);
          for (const auto& v : views_)
            if (v.first.decision_id() == decision) {
              out = v;
              return true;
            }
          return false;
        },
        timeout);
    return out;
  }
  // The first next view after `after` views, of that map version.
  std::optional<std::pair<msg::NextView, Clock::time_point>> wait(std::size_t after, std::uint64_t version,
                                                                   std::chrono::milliseconds timeout) const {
    std::optional<std::pair<msg::NextView, Clock::time_point>> out;
    process::Supervisor::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(m_);
          for (std::size_t i = after; i < views_.size(); ++i)
            if (views_[i].first.header().map_version() == version) {
              out = views_[i];
              return true;
            }
          return false;
        },
        timeout);
    return out;
  }

 private:
  mutable std::mutex m_;
  std::vector<std::pair<msg::NextView, Clock::time_point>> views_;
  std::unique_ptr<bus::Reader<msg::NextViewPubSubType>> in_;
};

nlohmann::json stats(ServiceHarness& h, const std::string& service) {
  auto r = h.requester.call(service, "stats", "", 20s);
  EXPECT_TRUE(r && r->error_code == 0) << service << " stats: " << (r ? r->message : "no reply");
  return r && r->error_code == 0 ? nlohmann::json::parse(r->body_json) : nlohmann::json::object();
}

void start_mapping(ServiceHarness& h) {
  const std::string scene = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json";
  h.start("map_server", {});
  h.start("sim_plant", {"--scene", scene});
  h.start("visibility_map", {});
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "sim_plant", bus::kSensorCloud.name);
}

void start_worker(ServiceHarness& h, const std::string& id, std::vector<std::string> more = {}) {
  std::vector<std::string> args{"--id", id};
  args.insert(args.end(), more.begin(), more.end());
  h.start("rating_worker-" + id, "rating_worker", args);
}

std::uint64_t planner_counter(ServiceHarness& h, const std::string& name) { return h.monitor.counter("planner", name); }

TEST(Planner, DecidesOverWorkersAndRatesTheSameWithOneTwoThree) {
  TempDir tmp("planner-decision");
  ServiceHarness h(47, tmp.path / "logs");
  NextViewWatch views(h.participant);
  start_mapping(h);
  h.start("planner", {});
  start_worker(h, "w1");
  start_worker(h, "w2");
  for (const char* t : {bus::kCandidates.name, bus::kMapGrid2D.name, bus::kRobotState.name, bus::kRatingHeartbeat.name})
    wait_matched(h, "planner", t);
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return planner_counter(h, "workers.joined") == 2; }, 10s));

  ASSERT_EQ(look_around(h, 6, {-15, 10}).size(), 12u);
  const std::uint64_t version = stats(h, "map_server").value("version", std::uint64_t{0});
  const auto nv = views.wait(0, version, 60s);
  ASSERT_TRUE(nv.has_value()) << "no next view for map version " << version << "; planner log:\n"
                              << h.supervisor.read_log("planner");
  const msg::NextView& v = nv->first;
  // The planner's stats say the decision once it is written down, a moment after its next view.
  nlohmann::json last;
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] {
        last = stats(h, "planner")["last_decision"];
        return last.value("map_version", std::uint64_t{0}) == version;
      },
      10s))
      << last.dump();
  std::cout << "decision: " << last.dump() << "\nreason: " << v.reason() << std::endl;
  EXPECT_EQ(last.value("map_version", 0), version);
  EXPECT_GT(last.value("examined", 0), 0);
  EXPECT_EQ(last.value("rated", 0), last.value("examined", 0)) << "every examined candidate rated";
  ASSERT_FALSE(v.path().empty());
  EXPECT_NEAR(v.path().back().x(), v.config().x(), 0.051);
  EXPECT_NEAR(v.path().back().y(), v.config().y(), 0.051);
  EXPECT_TRUE(std::isfinite(v.rating()));
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] {
        return h.monitor.counter("rating_worker-w1", "jobs") + h.monitor.counter("rating_worker-w2", "jobs") >=
               last.value("jobs", std::uint64_t{0});
      },
      5s));

  // The same decision with 1, 2 and 3 workers: the same ratings, the same view.
  const std::string digest = last.value("ratings_digest", "");
  auto redecide = [&] {
    const std::size_t before = views.count();
    auto r = h.requester.call("planner", "redecide", "", 10s);
    EXPECT_TRUE(r && r->error_code == 0);
    const int previous = stats(h, "planner")["last_decision"].value("decision", 0);
    const auto again = views.wait(before, version, 60s);
    EXPECT_TRUE(again.has_value());
    nlohmann::json st;
    EXPECT_TRUE(process::Supervisor::wait_until(
        [&] {
          st = stats(h, "planner")["last_decision"];
          return st.value("decision", 0) > previous;
        },
        10s))
        << st.dump();
    return std::make_pair(st, again ? again->first : msg::NextView{});
  };
  const std::uint64_t vanished = planner_counter(h, "workers.vanished");
  h.supervisor.stop("rating_worker-w2");
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return planner_counter(h, "workers.vanished") == vanished + 1; }, 5s));
  for (int workers : {1, 2, 3}) {
    if (workers == 2) start_worker(h, "w2");
    if (workers == 3) start_worker(h, "w3");
    if (workers > 1) {
      // w1 and w2 joined at the start; w2 returns, then w3 joins.
      ASSERT_TRUE(process::Supervisor::wait_until(
          [&] {
            return planner_counter(h, "workers.joined") + planner_counter(h, "workers.returned") >=
                   static_cast<std::uint64_t>(workers + 1) + vanished;
          },
          10s));
    }
    const auto [st, again] = redecide();
    EXPECT_EQ(st.value("ratings_digest", ""), digest) << workers << " workers";
    EXPECT_EQ(st.value("rated", 0), last.value("rated", 0)) << workers << " workers";
    EXPECT_DOUBLE_EQ(again.config().x(), v.config().x()) << workers << " workers";
    EXPECT_DOUBLE_EQ(again.config().y(), v.config().y()) << workers << " workers";
    EXPECT_DOUBLE_EQ(again.config().pan(), v.config().pan()) << workers << " workers";
    std::cout << workers << " workers: " << st.dump() << std::endl;
  }
}

TEST(Planner, SigkilledWorkerIsNoticedAndItsJobsGoToAnother) {
  TempDir tmp("planner-failover");
  ServiceHarness h(48, tmp.path / "logs");
  NextViewWatch views(h.participant);
  start_mapping(h);
  // Small jobs, each taking a worker 100 ms: a decision lasts long enough to kill a worker in it.
  // At most 30 candidates (15 jobs), whatever the look-around's map gives: the bound below is on
  // the failover, not on how many candidates the reachable area holds.
  const auto cfg = tmp.path / "planner.json";
  std::ofstream(cfg) << nlohmann::json{
      {"batch_size", 2},
      {"max_candidates", 30},
      {"job_deadline_ms", 1500},
      {"decision_deadline_ms",
       10000}}.dump();
  h.start("planner", {"--config", cfg.string()});
  const auto slow = tmp.path / "worker.json";
  std::ofstream(slow) << nlohmann::json{{"job_delay_ms", 100}}.dump();
  start_worker(h, "a", {"--config", slow.string()});
  start_worker(h, "b", {"--config", slow.string()});
  for (const char* t : {bus::kCandidates.name, bus::kMapGrid2D.name, bus::kRobotState.name, bus::kRatingHeartbeat.name})
    wait_matched(h, "planner", t);
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return planner_counter(h, "workers.joined") == 2; }, 10s));
  ASSERT_EQ(look_around(h, 4, {-15}).size(), 4u);
  std::uint64_t version = stats(h, "map_server").value("version", std::uint64_t{0});
  ASSERT_TRUE(views.wait(0, version, 60s).has_value()) << h.supervisor.read_log("planner");

  // A new decision (15 jobs of 2 candidates, 100 ms each, over two workers: about 0.8 s);
  // 300 ms into it, a is in the middle of the batch: kill it.
  const std::uint64_t decision = stats(h, "planner")["last_decision"].value("decision", std::uint64_t{0}) + 1;
  auto r = h.requester.call("planner", "redecide", "", 10s);
  ASSERT_TRUE(r && r->error_code == 0);
  // A result for a job of this decision from a worker that was not given it: refused.
  auto forged = h.participant.writer<msg::RatingResultPubSubType>(bus::kRatingResult);
  ASSERT_TRUE(forged->wait_for_matched(1, 10s));
  msg::RatingResult x;
  x.decision_id(decision);
  x.job_id(1);
  x.worker_id("intruder");
  forged->write(x);
  std::this_thread::sleep_for(300ms);
  ASSERT_FALSE(views.wait_decision(decision, 0ms).has_value()) << "the decision was over before the kill";
  const auto killed_at = Clock::now();
  const std::uint64_t vanished = planner_counter(h, "workers.vanished");
  h.supervisor.kill("rating_worker-a");
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return planner_counter(h, "workers.vanished") == vanished + 1; }, 5s));
  const auto noticed_at = Clock::now();
  const auto nv = views.wait_decision(decision, 10s);
  ASSERT_TRUE(nv.has_value()) << h.supervisor.read_log("planner");
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return planner_counter(h, "rejected.result_not_given") >= 1; }, 5s));
  const nlohmann::json last = stats(h, "planner")["last_decision"];
  const double noticed_ms = std::chrono::duration<double, std::milli>(noticed_at - killed_at).count();
  const double decided_ms = std::chrono::duration<double, std::milli>(nv->second - killed_at).count();
  std::cout << "kill -> noticed " << noticed_ms << " ms (status poll included), kill -> decision " << decided_ms
            << " ms; " << last.dump() << std::endl;
  EXPECT_LE(noticed_ms, 1000.0);
  EXPECT_LE(decided_ms, 2000.0);
  EXPECT_EQ(last.value("rated", 0), last.value("examined", -1)) << "a job was lost";
  EXPECT_GE(last.value("reissued", 0), 1);
  EXPECT_TRUE(h.supervisor.running("planner"));
}

TEST(Planner, BadJobsAndResultsAreRefusedAndCounted) {
  TempDir tmp("planner-bad");
  ServiceHarness h(48, tmp.path / "logs");
  h.start("map_server", {});
  start_worker(h, "w");
  h.start("planner", {});
  auto jobs = std::make_unique<bus::Writer<msg::RatingJobPubSubType>>(h.participant, std::string(bus::kRatingJobPrefix) + "w",
                                                                      bus::kRatingJobQos);
  std::vector<msg::RatingResult> results;
  std::mutex m;
  auto results_in = h.participant.reader<msg::RatingResultPubSubType>(bus::kRatingResult, [&](const msg::RatingResult& x) {
    std::lock_guard<std::mutex> lock(m);
    results.push_back(x);
  });
  ASSERT_TRUE(jobs->wait_for_matched(1, 10s));
  ASSERT_TRUE(results_in->wait_for_matched(1, 10s));  // the worker's writer
  auto job = [](std::uint64_t id, std::uint64_t version, double x) {
    msg::RatingJob j;
    j.header().map_version(version);
    j.job_id(id);
    j.decision_id(1);
    j.worker_id("w");
    msg::SensorConfiguration c;
    c.x(x);
    c.y(0.5);
    c.pan(0.0);
    c.tilt(0.0);
    j.candidates({c, c});
    j.candidate_index({0, 1});
    return j;
  };
  // A version that never comes (the map is at 0): refused after job_wait_s (2 s).
  jobs->write(job(1, 9999, 1.0));
  // NaN configurations (the map server's empty map, version 0, is there): rated with error 1.
  jobs->write(job(2, 0, std::numeric_limits<double>::quiet_NaN()));
  ASSERT_TRUE(process::Supervisor::wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(m);
        return results.size() >= 2;
      },
      10s))
      << h.supervisor.read_log("rating_worker-w");
  {
    std::lock_guard<std::mutex> lock(m);
    for (const auto& x : results) {
      if (x.job_id() == 1) {
        EXPECT_EQ(x.error_code(), 1);
        EXPECT_NE(x.error_message().find("9999"), std::string::npos) << x.error_message();
      }
      if (x.job_id() == 2) {
        EXPECT_EQ(x.error_code(), 0);
        ASSERT_EQ(x.ratings().size(), 2u);
        EXPECT_EQ(x.ratings()[0].error(), 1);
      }
    }
  }
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] { return h.monitor.counter("rating_worker-w", "rejected.unknown_version") == 1; }, 5s));
  EXPECT_EQ(h.monitor.counter("rating_worker-w", "rejected.bad_configuration"), 2u);
  // A result from a worker for a job it was not given.
  auto forged = h.participant.writer<msg::RatingResultPubSubType>(bus::kRatingResult);
  ASSERT_TRUE(forged->wait_for_matched(1, 10s));
  msg::RatingResult x;
  x.job_id(77);
  x.decision_id(1);
  x.worker_id("intruder");
  forged->write(x);
  // The planner has no decision yet: an old result; it counts either way and keeps running.
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] { return planner_counter(h, "ignored.old_result") + planner_counter(h, "rejected.result_not_given") >= 1; },
      5s));
  EXPECT_TRUE(h.supervisor.running("planner"));
  EXPECT_TRUE(h.supervisor.running("rating_worker-w"));
}

// A second "host": a Linux network namespace joined to this one by a veth pair (10.77.<n>.1/30 here,
// .2 there), made and removed by the test. A worker there joins by DDS discovery and takes jobs.
class NetnsHost {
 public:
  NetnsHost() : name_("vsearch" + std::to_string(::getpid() % 100000)), veth_("vs" + std::to_string(::getpid() % 100000)) {
    const std::string net = "10.77." + std::to_string(::getpid() % 250) + ".";
    ok_ = run({"ip", "netns", "add", name_}) && run({"ip", "link", "add", veth_ + "a", "type", "veth", "peer", "name", veth_ + "b"}) &&
          run({"ip", "link", "set", veth_ + "b", "netns", name_}) && run({"ip", "addr", "add", net + "1/30", "dev", veth_ + "a"}) &&
          run({"ip", "link", "set", veth_ + "a", "up"}) &&
          run({"ip", "netns", "exec", name_, "ip", "addr", "add", net + "2/30", "dev", veth_ + "b"}) &&
          run({"ip", "netns", "exec", name_, "ip", "link", "set", veth_ + "b", "up"}) &&
          run({"ip", "netns", "exec", name_, "ip", "link", "set", "lo", "up"}) &&
          run({"ip", "netns", "exec", name_, "ip", "route", "add", "default", "dev", veth_ + "b"});
  }
  ~NetnsHost() {
    run({"ip", "link", "del", veth_ + "a"});
    run({"ip", "netns", "del", name_});
  }
  bool ok() const { return ok_; }
  const std::string& name() const { return name_; }
  std::string why() const { return why_; }

 private:
  bool run(const std::vector<std::string>& argv) {
    process::RunResult r;
    try {
      r = process::run_command(argv, 10s);
    } catch (const std::exception& e) {  // no `ip` at all
      if (why_.empty()) why_ = e.what();
      return false;
    }
    if (r.timed_out || r.status.kind != process::ExitKind::kExited || r.status.code != 0) {
      if (why_.empty()) why_ = argv[0] + " " + argv[1] + " " + argv[2] + ": " + r.output;
      return false;
    }
    return true;
  }
  std::string name_, veth_, why_;
  bool ok_ = false;
};

TEST(Planner, AWorkerOnAnotherHostJoinsAndTakesJobs) {
  NetnsHost host;
  if (!host.ok()) GTEST_SKIP() << "cannot create a network namespace here (needs root): " << host.why();
  TempDir tmp("planner-netns");
  ServiceHarness h(49, tmp.path / "logs");
  NextViewWatch views(h.participant);
  start_mapping(h);
  h.start("planner", {});
  // The only worker lives in the other namespace (its status reaches us across the veth too).
  process::ProcessSpec spec;
  spec.name = "rating_worker-far";
  spec.executable = "ip";
  spec.args = {"netns", "exec", host.name(), std::string(VSEARCH_BIN_DIR) + "/rating_worker", "--id", "far",
               "--domain", "49"};
  h.supervisor.start(spec);
  h.wait_running("rating_worker-far");
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return planner_counter(h, "workers.joined") == 1; }, 20s))
      << h.supervisor.read_log("planner");
  ASSERT_EQ(look_around(h, 4, {-15}).size(), 4u);
  const std::uint64_t version = stats(h, "map_server").value("version", std::uint64_t{0});
  const auto nv = views.wait(0, version, 60s);
  ASSERT_TRUE(nv.has_value()) << h.supervisor.read_log("planner") << h.supervisor.read_log("rating_worker-far");
  const nlohmann::json last = stats(h, "planner")["last_decision"];
  EXPECT_GT(last.value("rated", 0), 0);
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("rating_worker-far", "jobs") >= 1; }, 5s))
      << "the far worker's status (across the veth) never counted a job";
  std::cout << "worker in namespace " << host.name() << ": " << last.dump() << std::endl;
  h.supervisor.stop_all();
}

}  // namespace
}  // namespace vsearch::testing
