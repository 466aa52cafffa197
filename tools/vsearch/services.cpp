// Service start-up for the launcher (see services.hpp).
#include "services.hpp"

#include "vsearch/core/log.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <random>

namespace vsearch::launcher {

std::string bin_dir() {
  return std::filesystem::read_symlink("/proc/self/exe").parent_path().string();
}

int private_domain() {
  std::random_device rd;
  std::mt19937 gen(rd() ^ static_cast<unsigned>(getpid()));
  // A domain is this launcher's while it holds the domain's lock file (released when the process
  // ends, however it ends): two launchers on one machine never share one (their services would
  // answer each other's requests).
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 200; ++attempt) {
    const int d = std::uniform_int_distribution<int>(20, 99)(gen);
    const std::string lock = (dir / ("vsearch-domain-" + std::to_string(d) + ".lock")).string();
    const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open: the lock lasts the process
    ::close(fd);
  }
  core::log_warn("every private DDS domain in 20..99 is locked by another launcher: sharing one");
  return std::uniform_int_distribution<int>(20, 99)(gen);
}

nlohmann::json services_json(const std::vector<ServiceLaunch>& services, int domain) {
  nlohmann::json list = nlohmann::json::array();
  for (auto s : services) {
    if (domain >= 0) s.args.insert(s.args.end(), {"--domain", std::to_string(domain)});
    list.push_back({{"name", s.name}, {"executable", s.executable.empty() ? s.name : s.executable}, {"args", s.args}});
  }
  return list;
}

namespace {
bool running_on_bus(const bus::StatusMonitor& monitor, const std::string& name) {
  const auto st = monitor.latest(name);
  return st && st->state() == "running";
}
}  // namespace

void start_services(process::Supervisor& sup, bus::StatusMonitor& monitor, int domain,
                    const std::vector<ServiceLaunch>& services, std::chrono::milliseconds timeout, int retries) {
  for (const auto& s : services) {
    process::ProcessSpec spec;
    spec.name = s.name;
    spec.executable = bin_dir() + "/" + (s.executable.empty() ? s.name : s.executable);
    spec.args = s.args;
    spec.args.push_back("--domain");
    spec.args.push_back(std::to_string(domain));
    sup.start(spec);
  }
  for (const auto& s : services) {
    bool up = process::Supervisor::wait_until(
        [&] { return running_on_bus(monitor, s.name) || !sup.running(s.name); }, timeout);
    for (int attempt = 1; attempt <= retries && sup.running(s.name) && !running_on_bus(monitor, s.name); ++attempt) {
      core::log_warn(s.name, " runs but is not heard on the bus after ", timeout.count() / 1000,
                     " s: restarting it (", attempt, " of ", retries, ")");
      sup.stop(s.name, std::chrono::seconds(1));
      sup.restart(s.name);
      up = process::Supervisor::wait_until(
          [&] { return running_on_bus(monitor, s.name) || !sup.running(s.name); }, timeout);
    }
    if (!up || !running_on_bus(monitor, s.name)) {
      std::string log = sup.read_log(s.name);
      if (log.size() > 2000) log = log.substr(log.size() - 2000);
      throw std::runtime_error(s.name + " did not come up (" + (sup.running(s.name) ? "no status" : "exited") +
                               "); its log ends:\n" + log);
    }
    core::log_info(s.name, " is running");
  }
}

void wait_for_services(bus::StatusMonitor& monitor, const std::vector<std::string>& names,
                       std::chrono::milliseconds timeout) {
  for (const auto& name : names) {
    if (!process::Supervisor::wait_until([&] { return running_on_bus(monitor, name); }, timeout))
      throw std::runtime_error(name + " did not report running on the bus within " +
                               std::to_string(timeout.count() / 1000) + " s");
    core::log_info(name, " is running");
  }
}

void wait_for_matches(const bus::StatusMonitor& monitor, const std::vector<Match>& matches,
                      std::chrono::milliseconds timeout, process::Supervisor* sup, int retries) {
  for (int attempt = 0;; ++attempt) {
    const bool last = !sup || attempt >= retries;
    const auto wait = last ? timeout : std::min(timeout, std::chrono::milliseconds(15000));
    const Match* missing = nullptr;
    for (const auto& m : matches)
      if (!monitor.wait_for_matched(m.service, m.topic, m.n, wait)) {
        missing = &m;
        break;
      }
    if (!missing) return;
    if (last) throw std::runtime_error(std::string(missing->service) + " did not match " + missing->topic);
    core::log_warn(missing->service, " did not match ", missing->topic, " in ", wait.count() / 1000,
                   " s: restarting it (", attempt + 1, " of ", retries, ")");
    sup->stop(missing->service, std::chrono::seconds(1));
    sup->restart(missing->service);
    if (!process::Supervisor::wait_until([&] { return running_on_bus(monitor, missing->service); }, timeout))
      throw std::runtime_error(std::string(missing->service) + " did not come up again after a restart");
  }
}

void wait_for_workers(const bus::StatusMonitor& monitor, int n, std::chrono::milliseconds timeout) {
  if (n > 0 && !process::Supervisor::wait_until(
                   [&] { return monitor.counter("planner", "workers.joined") >= static_cast<std::uint64_t>(n); }, timeout))
    throw std::runtime_error("the planner did not see the rating workers' heartbeats");
}

nlohmann::json call_json(bus::Requester& r, const std::string& service, const std::string& op,
                         std::chrono::milliseconds timeout, const std::string& body) {
  const auto rep = r.call(service, op, body, timeout);
  if (!rep || rep->error_code != 0)
    throw std::runtime_error(service + " did not answer '" + op + "': " + (rep ? rep->message : std::string("no reply")));
  return rep->body_json.empty() ? nlohmann::json::object() : nlohmann::json::parse(rep->body_json);
}

}  // namespace vsearch::launcher
