// Starting the system's services as processes for a launcher subcommand: where the
// executables are, a private DDS domain per run, and waiting until each reports "running".
#pragma once

#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/process/supervisor.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace vsearch::launcher {

// The directory of the running executable (build/bin): services are its siblings.
std::string bin_dir();
// A domain in [20, 99] no other launcher on this machine holds (a lock file in the temp directory,
// held for the process's life).
int private_domain();

struct ServiceLaunch {
  std::string name;                 // its process and status name (e.g. "rating_worker-w1")
  std::vector<std::string> args;
  std::string executable = "";      // "" = name
};

// [{name, executable, args}] (args with --domain when domain >= 0): what --print-services prints
// and what a recording keeps for vsearch replay --recompute.
nlohmann::json services_json(const std::vector<ServiceLaunch>& services, int domain);

// Starts each service with --domain, waits until all report "running"; throws naming the
// service that did not, with the tail of its log. A service that runs but is not heard on the
// bus (an endpoint match that never comes: Fast DDS 2.9.1 with DDS security) is restarted, up to
// retries times, before that.
void start_services(process::Supervisor& sup, bus::StatusMonitor& monitor, int domain,
                    const std::vector<ServiceLaunch>& services, std::chrono::milliseconds timeout,
                    int retries = 0);

// Waits until each named service reports "running" on the bus (services started elsewhere:
// containers, other hosts); throws naming the first that did not.
void wait_for_services(bus::StatusMonitor& monitor, const std::vector<std::string>& names,
                       std::chrono::milliseconds timeout);

// A service's reader or writer on a topic and how many peers it must have matched.
struct Match {
  const char* service;
  const char* topic;
  int n = 1;
};
// Waits until every match is seen in the services' status; throws naming the first that is not.
// With sup, a service that lacks its match within 15 s (or timeout, if shorter) is restarted
// (a new participant: a new discovery and, secure, a new handshake), up to retries times in all,
// and every match is waited for again.
void wait_for_matches(const bus::StatusMonitor& monitor, const std::vector<Match>& matches,
                      std::chrono::milliseconds timeout, process::Supervisor* sup = nullptr, int retries = 0);
// Waits until the planner counts n rating workers joined (their heartbeats); throws otherwise.
void wait_for_workers(const bus::StatusMonitor& monitor, int n, std::chrono::milliseconds timeout);

// A request to a service and its reply's JSON body ({} when empty); throws std::runtime_error
// naming the service and the operation when no reply comes or it reports an error.
nlohmann::json call_json(bus::Requester& r, const std::string& service, const std::string& op,
                         std::chrono::milliseconds timeout, const std::string& body = "");

}  // namespace vsearch::launcher
