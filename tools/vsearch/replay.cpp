// vsearch replay FILE --recompute: the mission's decisions made again from its recorded sensor
// side. Starts fresh map_server, visibility_map, planner, rating workers and recognizer with the
// options the mission gave them (the recording's "vsearch.mission" metadata), sends the planner
// the same start, publishes the recorded robot side (record::sensor_topics) in lockstep: a
// sample recorded after the k-th next view waits until the live planner has published its k-th.
// Then it compares the live next views with the recorded ones and writes DIR/replay.json.
#include "record.hpp"

#include "mission_files.hpp"
#include "services.hpp"

#include "vsearch/bus/participant.hpp"
#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/bus/topics.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/record/replayer.hpp"
#include "vsearch/record/schemas.hpp"

#include <vsearch/msg/planningPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>

namespace vsearch::launcher {

namespace fs = std::filesystem;

namespace {

nlohmann::json view_json(const msg::NextView& v) {
  const auto& c = v.config();
  return {{"decision_id", v.decision_id()}, {"x", c.x()},           {"y", c.y()},
          {"pan", c.pan()},                 {"tilt", c.tilt()},     {"rating", v.rating()},
          {"path_points", v.path().size()}, {"reason", v.reason()}};
}

// "" when the two decisions are the same view, else what differs.
std::string difference(const msg::NextView& a, const msg::NextView& b) {
  const auto& p = a.config();
  const auto& q = b.config();
  std::string d;
  auto near = [](double x, double y) { return std::abs(x - y) <= 1e-6 * std::max(1.0, std::abs(x)); };
  if (!near(p.x(), q.x()) || !near(p.y(), q.y()) || !near(p.pan(), q.pan()) || !near(p.tilt(), q.tilt()))
    d += "configuration; ";
  if (!near(a.rating(), b.rating())) d += "rating; ";
  if (a.reason() != b.reason()) d += "reason; ";
  if (a.path().size() != b.path().size()) d += "path; ";
  return d;
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, ',');)
    if (!part.empty()) out.push_back(part);
  return out;
}

}  // namespace

int recompute(const record::McapFile& file, const core::Cli& cli) {
  core::install_stop_handler();
  nlohmann::json mission;
  for (const auto& m : file.metadata)
    if (m.name == "vsearch.mission" && m.entries.count("json")) mission = nlohmann::json::parse(m.entries.at("json"));
  if (!mission.is_object() || !mission.contains("services") || !mission.contains("start"))
    throw std::runtime_error("the recording has no vsearch.mission metadata (record a mission with vsearch explore / search)");
  const fs::path out = fs::absolute(cli.get("out"));
  fs::create_directories(out / "logs");
  fs::remove_all(out / "state");
  fs::create_directories(out / "state");
  const std::chrono::milliseconds timeout(static_cast<long>(cli.get_double("timeout") * 1000));
  const int domain = cli.get_int("domain") >= 0 ? cli.get_int("domain") : private_domain();

  // The services that decide, as the mission ran them (their state goes to fresh directories),
  // each file they read taken from this machine if it holds the same bytes, else from the
  // recording (a mission in containers names /opt/vsearch/...).
  nlohmann::json deciding = nlohmann::json::array();
  for (const auto& s : mission["services"]) {
    const std::string exe = s.value("executable", s.value("name", std::string()));
    if (exe != "sim_plant" && exe != "hrp2_gateway" && exe != "vsearch") deciding.push_back(s);
  }
  std::vector<std::string> notes;
  deciding = resolve_files(deciding, mission.value("files", nlohmann::json::object()), out / "state" / "files",
                           split_commas(cli.get("file")), &notes);
  for (const auto& n : notes) core::log_info("file ", n);
  std::vector<ServiceLaunch> services;
  int workers = 0;
  for (const auto& s : deciding) {
    ServiceLaunch l{s.at("name").get<std::string>(), s.at("args").get<std::vector<std::string>>(),
                    s.value("executable", std::string())};
    const std::string exe = l.executable.empty() ? l.name : l.executable;
    for (std::size_t i = 0; i + 1 < l.args.size(); ++i)
      if (l.args[i] == "--state-dir") l.args[i + 1] = (out / "state" / (exe == "map_server" ? "map" : l.name)).string();
      else if (l.args[i] == "--export-dir") l.args[i + 1] = out.string();
    if (exe == "rating_worker") ++workers;
    services.push_back(l);
  }

  // The recorded decisions, and how many came before each message.
  std::vector<msg::NextView> recorded;
  std::vector<std::size_t> before(file.messages.size(), 0);
  std::uint16_t next_view_channel = 0;
  for (const auto& c : file.channels)
    if (c.topic == bus::kNextView.name) next_view_channel = c.id;
  std::vector<std::uint64_t> decided_at;  // each recorded next view's publish time
  for (const auto& m : file.messages)
    if (next_view_channel && m.channel_id == next_view_channel) {
      recorded.push_back(record::decode<msg::NextViewPubSubType>(m.data));
      decided_at.push_back(m.publish_time);
    }
  // Before a message: the next views published before it was (its source time, not when the
  // recorder logged it: a robot state the gateway sent after next view k may reach the recorder
  // before next view k did, and must still wait for the live planner's k-th).
  std::sort(decided_at.begin(), decided_at.end());
  for (std::size_t i = 0; i < file.messages.size(); ++i)
    before[i] = static_cast<std::size_t>(std::lower_bound(decided_at.begin(), decided_at.end(), file.messages[i].publish_time) -
                                         decided_at.begin());
  if (recorded.empty()) throw std::runtime_error("the recording has no planner/next_view: nothing to compare");

  // The services stop when sup goes, after the launcher's DDS entities (declared after it): a
  // participant that watches the others leave can trip Fast DDS 2.9's liveliness assertion
  // (PDP::check_remote_participant_liveliness) and abort the launcher after its report.
  process::Supervisor sup((out / "logs").string());
  bus::Participant participant(bus::BusOptions::from(domain, "vsearch-replay"));
  bus::StatusMonitor monitor(participant);
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<msg::NextView> live;
  auto next_in = participant.reader<msg::NextViewPubSubType>(bus::kNextView, [&](const msg::NextView& v) {
    std::lock_guard<std::mutex> lock(mutex);
    live.push_back(v);
    changed.notify_all();
  });
  core::log_info("recomputing ", recorded.size(), " decisions on DDS domain ", domain, ", logs in ", (out / "logs").string());
  start_services(sup, monitor, domain, services, timeout);
  wait_for_workers(monitor, workers, timeout);

  record::ReplayOptions opt;
  opt.speed = cli.get_double("speed");
  opt.topics = record::sensor_topics();
  bool late = false;
  opt.gate = [&](std::size_t i) {
    std::unique_lock<std::mutex> lock(mutex);
    if (!changed.wait_for(lock, timeout * 2, [&] { return live.size() >= before[i] || core::stop_requested(); })) {
      core::log_warn("the live planner made ", live.size(), " decisions in ", 2 * timeout.count() / 1000,
                     " s; the recording had ", before[i], " by now: going on");
      late = true;
    }
    return !core::stop_requested();
  };
  record::Replayer replayer(bus::BusOptions::from(domain, "replay"), file, opt);
  wait_for_matches(monitor, {{"planner", bus::kViewReached.name}, {"map_server", bus::kSensorCloud.name}}, timeout);
  if (!next_in->wait_for_matched(1, timeout)) throw std::runtime_error("the planner's planner/next_view did not match");
  replayer.wait_for_readers(std::chrono::seconds(3));

  bus::Requester requester(participant, "vsearch-replay");
  call_json(requester, "planner", "start", timeout, mission["start"].dump());
  const auto st = replayer.run();
  {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait_for(lock, timeout, [&] { return live.size() >= recorded.size() || core::stop_requested(); });
  }
  std::lock_guard<std::mutex> lock(mutex);
  nlohmann::json differed = nlohmann::json::array(), rec = nlohmann::json::array(), liv = nlohmann::json::array();
  std::size_t same = 0;
  for (std::size_t k = 0; k < std::max(recorded.size(), live.size()); ++k) {
    if (k < recorded.size()) rec.push_back(view_json(recorded[k]));
    if (k < live.size()) liv.push_back(view_json(live[k]));
    if (k >= recorded.size() || k >= live.size()) {
      differed.push_back({{"index", k}, {"why", k >= live.size() ? "the live planner made no such decision"
                                                                 : "the recorded mission made no such decision"}});
      continue;
    }
    const std::string d = difference(recorded[k], live[k]);
    if (d.empty()) {
      ++same;
    } else {
      differed.push_back({{"index", k}, {"why", d}, {"recorded", view_json(recorded[k])}, {"live", view_json(live[k])}});
    }
  }
  const nlohmann::json report = {{"recording", cli.positional()[0]},
                                 {"recorded_next_views", recorded.size()},
                                 {"live_next_views", live.size()},
                                 {"same", same},
                                 {"differed", differed},
                                 {"replayed_messages", st.published},
                                 {"refused_messages", st.failed},
                                 {"gate_timed_out", late},
                                 {"replay_s", st.seconds},
                                 {"recorded_s", st.recorded_seconds},
                                 {"speed", opt.speed},
                                 {"domain", domain},
                                 {"recorded", rec},
                                 {"live", liv}};
  std::ofstream(out / "replay.json") << report.dump(2) << "\n";
  std::cout << same << " of " << recorded.size() << " recorded next views made again the same ("
            << live.size() << " live decisions); replayed " << st.published << " sensor-side messages in " << st.seconds
            << " s -> " << (out / "replay.json").string() << std::endl;
  for (const auto& d : differed) std::cout << "  differed at " << d["index"] << ": " << d["why"].get<std::string>() << "\n";
  return differed.empty() ? 0 : 3;
}

}  // namespace vsearch::launcher
