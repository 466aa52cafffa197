// vsearch record: records a running system's DDS traffic to MCAP (record::Recorder).
// vsearch replay FILE: checks a recording and publishes it again with its timing (record::Replayer),
// all of it or only the sensor side; with --recompute it starts fresh services, feeds them the
// recorded sensor side in lockstep with their decisions and compares their next views with the
// recorded ones (replay.cpp); with --pictures DIR it draws the mission's pictures from the
// recording alone (replay_pictures.cpp).
#include "record.hpp"

#include "services.hpp"

#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/cli.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/signals.hpp"
#include "vsearch/record/recorder.hpp"
#include "vsearch/record/replayer.hpp"
#include "vsearch/record/schemas.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

namespace vsearch::launcher {

using namespace std::chrono_literals;

std::vector<std::string> split_topics(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string t;
  while (std::getline(ss, t, ','))
    if (!t.empty()) out.push_back(t);
  return out;
}

bool parse_subcommand(core::Cli& cli, int argc, char** argv) {
  core::add_secure_option(cli);
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return false;
  }
  core::apply_secure_option(cli);
  return true;
}

int record_main(int argc, char** argv) {
  core::Cli cli("vsearch record",
                "Records every topic of a running vsearch system (found by DDS discovery) to an MCAP file: one\n"
                "channel per topic with its DDS type and QoS, the samples' CDR bytes as they came, vsearch's IDL\n"
                "as omgidl schemas (MCAP readers and Foxglove open it). Stops on SIGINT / SIGTERM or after\n"
                "--duration, then writes the file's summary.");
  cli.option("out", "out/record/recording.mcap", "the MCAP file to write")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID, else 0)")
      .option("topics", "", "record only these topics (comma separated; a name ending in '/' is a prefix)")
      .option("duration", "0", "seconds to record (0: until SIGINT / SIGTERM)")
      .option("name", "recorder", "the name it reports its status under")
      .option("compression", "zstd", "the chunks' compression: zstd or none")
      .option("metadata", "", "NAME=FILE: a JSON file stored as the file's metadata record NAME (key \"json\")");
  if (!parse_subcommand(cli, argc, argv)) return 0;
  core::install_stop_handler();
  record::RecorderOptions opt;
  opt.path = cli.get("out");
  opt.topics = split_topics(cli.get("topics"));
  if (cli.get("compression") != "zstd" && cli.get("compression") != "none")
    throw core::CliError("--compression must be zstd or none");
  opt.compression = cli.get("compression") == "none" ? "" : "zstd";
  if (cli.has("metadata")) {
    const std::string m = cli.get("metadata");
    const auto eq = m.find('=');
    if (eq == std::string::npos || eq == 0) throw core::CliError("--metadata needs NAME=FILE");
    std::ifstream in(m.substr(eq + 1));
    if (!in) throw core::CliError("--metadata: cannot read '" + m.substr(eq + 1) + "'");
    std::stringstream text;
    text << in.rdbuf();
    opt.metadata.push_back({m.substr(0, eq), {{"json", text.str()}}});
  }
  const double duration = cli.get_double("duration");
  if (duration < 0) throw core::CliError("--duration must be >= 0");
  if (const auto dir = std::filesystem::path(opt.path).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
  const std::string name = cli.get("name");

  record::Recorder recorder(bus::BusOptions::from(cli.get_int("domain"), name + "-raw"), opt);
  bus::Participant participant(bus::BusOptions::from(cli.get_int("domain"), name));
  core::Counters counters;
  bus::StatusReporter status(participant, name, counters);
  const auto t0 = std::chrono::steady_clock::now();
  status.publish("running");
  core::log_info("recording DDS domain ", participant.options().domain_id, " to ", opt.path);
  std::uint64_t reported = 0, incompatible = 0;
  while (!core::stop_requested()) {
    if (const int created = recorder.poll(); created > 0) counters.add("topics", static_cast<std::uint64_t>(created));
    const std::uint64_t n = recorder.messages();
    counters.add("messages", n - reported);
    reported = n;
    // A writer the topic's reader cannot match (another type, or a weaker QoS than the first
    // writer's): named in the log, counted here, the rest recorded as before.
    const std::uint64_t bad = recorder.incompatible_writers();
    counters.add("rejected.incompatible_writer", bad - incompatible);
    incompatible = bad;
    status.tick("running");
    if (duration > 0 && std::chrono::steady_clock::now() - t0 >= std::chrono::duration<double>(duration)) break;
    std::this_thread::sleep_for(20ms);
  }
  status.publish("stopping");
  recorder.close();
  const auto topics = recorder.topics();
  std::cout << "recorded " << recorder.messages() << " messages on " << topics.size() << " topics to " << opt.path << "\n";
  for (const auto& t : topics)
    std::cout << "  " << t.topic << " (" << t.type << "): " << t.messages << " messages, " << t.bytes << " bytes\n";
  return 0;
}

namespace {

nlohmann::json file_info(const record::McapFile& f) {
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& c : f.channels) {
    auto it = f.statistics.channel_message_counts.find(c.id);
    channels.push_back({{"id", c.id}, {"topic", c.topic}, {"schema", f.schema(c.schema_id) ? f.schema(c.schema_id)->name : ""},
                        {"metadata", c.metadata},
                        {"messages", it == f.statistics.channel_message_counts.end() ? 0 : it->second}});
  }
  nlohmann::json meta = nlohmann::json::object();
  for (const auto& m : f.metadata) meta[m.name] = m.entries;
  nlohmann::json recovered = nullptr;
  if (f.recovered) recovered = {{"bytes", f.recovered_bytes}, {"stopped_at", f.recovery_note}};
  return {{"library", f.library},
          {"recovered", recovered},
          {"messages", f.statistics.message_count},
          {"chunks", f.chunk_count},
          {"schemas", f.schemas.size()},
          {"seconds", static_cast<double>(f.statistics.message_end_time - f.statistics.message_start_time) * 1e-9},
          {"channels", channels},
          {"metadata", meta}};
}

}  // namespace

int replay_main(int argc, char** argv) {
  core::Cli cli("vsearch replay",
                "vsearch replay FILE: checks an MCAP recording (vsearch record, or a mission's DIR/mission.mcap)\n"
                "against the MCAP specification and publishes it again with its original timing on a DDS\n"
                "domain. A broken file is refused with the offset where it broke, before anything is published.\n"
                "With --sensor-only only the robot's side (robot/state, robot/command_result, sensor/cloud,\n"
                "sensor/image, gateway/view_reached) is published, for live services to recompute the rest.\n"
                "With --recompute it starts fresh services itself (map_server, visibility_map, planner, rating\n"
                "workers, recognizer, as the mission ran them), feeds them the sensor side in lockstep with\n"
                "their decisions, and compares their next views with the recorded ones (DIR/replay.json).\n"
                "With --pictures DIR it draws the mission's pictures again from the recording alone (no\n"
                "service, nothing published): top_view.png, progress.png and, for a search,\n"
                "target_probability.png and target_probability_first_detection.png.");
  cli.option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID, else 0; with --recompute: a private one)")
      .option("speed", "1", "speed factor on the recorded timing (2: twice as fast; 0: as fast as possible)")
      .option("topics", "", "replay only these topics (comma separated; a name ending in '/' is a prefix)")
      .flag("sensor-only", "replay only the sensor side (what sim_plant and hrp2_gateway publish)")
      .option("wait", "3", "seconds to wait for each topic's readers before publishing")
      .option("readers", "1", "readers each topic waits for (up to --wait)")
      .flag("info", "check the file, print what it holds (JSON) and exit")
      .flag("recompute", "start fresh services, feed them the sensor side, compare their next views")
      .option("pictures", "", "draw the mission's pictures from the recording into this directory and exit")
      .option("out", "out/replay", "with --recompute: directory for replay.json and the services' logs")
      .option("timeout", "60", "with --recompute: seconds allowed for start-up and for each decision")
      .option("file", "",
              "with --recompute: RECORDED=LOCAL[,...]: run the services with LOCAL where the mission read RECORDED\n"
              "(by default a file is taken from this machine if it holds the recorded bytes, else from the\n"
              "recording's own copy)");
  if (!parse_subcommand(cli, argc, argv)) return 0;
  if (cli.positional().size() != 1) throw core::CliError("vsearch replay: give one MCAP file (see --help)");
  const std::string path = cli.positional()[0];
  const double speed = cli.get_double("speed");
  if (speed < 0) throw core::CliError("--speed must be >= 0");
  record::McapFile file;
  try {
    file = record::read_mcap(path);
  } catch (const record::McapError& e) {
    // A recording whose recorder was killed has no summary: what it holds up to its last
    // complete chunk is read without it (as `mcap recover` does), and said so.
    try {
      file = record::read_mcap(path, true);
    } catch (const record::McapError&) {
    }
    if (file.messages.empty()) {
      core::log_error("refusing '", path, "': ", e.what(), "; nothing was published");
      return 1;
    }
    core::log_warn("'", path, "' is not whole (", e.what(), "): its recorder did not finish it; replaying the ",
                   file.messages.size(), " messages of its first ", file.recovered_bytes, " bytes",
                   file.recovery_note.empty() ? std::string() : " (reading stopped at: " + file.recovery_note + ")");
  }
  if (cli.has("info")) {
    std::cout << file_info(file).dump(2) << std::endl;
    return 0;
  }
  if (cli.has("pictures")) return replay_pictures(file, cli);
  if (cli.has("recompute")) return recompute(file, cli);
  core::install_stop_handler();

  record::ReplayOptions opt;
  opt.speed = speed;
  opt.topics = cli.has("sensor-only") ? record::sensor_topics() : split_topics(cli.get("topics"));
  record::Replayer replayer(bus::BusOptions::from(cli.get_int("domain"), "replay"), file, opt);
  const int readers = cli.get_int("readers");
  if (readers < 0) throw core::CliError("--readers must be >= 0");
  const auto missing =
      replayer.wait_for_readers(std::chrono::milliseconds(static_cast<long>(cli.get_double("wait") * 1000)), readers);
  for (const auto& t : missing)
    core::log_warn("fewer than ", readers, " readers on '", t, "': its samples go only to those there");
  std::thread watch([&] {
    while (!core::stop_requested()) std::this_thread::sleep_for(20ms);
    replayer.stop();
  });
  const auto st = replayer.run();
  core::request_stop();
  watch.join();
  std::cout << "replayed " << st.published << " messages (" << st.failed << " refused) of " << path << " in " << st.seconds
            << " s (recorded: " << st.recorded_seconds << " s, speed " << speed << ")" << (st.stopped ? ", stopped" : "") << "\n";
  for (const auto& [t, n] : st.per_topic) std::cout << "  " << t << ": " << n << "\n";
  return st.failed == 0 ? 0 : 1;
}

}  // namespace vsearch::launcher
