// Process supervisor: starts every service as its own process (own process group, stdout+stderr
// appended to <log_dir>/<name>.log, stdin from /dev/null, SIGKILL when the supervising process
// dies), watches, stops, kills and restarts them. POSIX/Linux only; thread-safe.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace vsearch::process {

struct ProcessSpec {
  std::string name;                        // unique within a supervisor, names the log file
  std::string executable;                  // path (no '/': searched in PATH); not found / not
                                           // executable -> start() throws std::runtime_error naming it
  std::vector<std::string> args;           // argv[1..]; argv[0] is the executable
  std::map<std::string, std::string> env;  // added to / overriding the parent's environment
  std::string working_dir;                 // empty: inherit
};

enum class ExitKind { kRunning, kExited, kSignaled };

struct ExitStatus {
  ExitKind kind = ExitKind::kRunning;
  int code = 0;    // exit code when kExited (-1: reaped by someone else, status unknown)
  int signal = 0;  // signal number when kSignaled
};

// "running", "exited 0", "signaled 9 (Killed)".
std::string to_string(const ExitStatus& status);

class Supervisor {
 public:
  // Creates log_dir (and its parents).
  explicit Supervisor(std::string log_dir);
  ~Supervisor();  // stop_all()
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Throws std::runtime_error if a process with that name is running, if the executable is
  // missing / not executable (message names its path), or if the exec fails; std::invalid_argument
  // for an empty name or one containing '/'. A name that ran before is started with the new spec.
  pid_t start(const ProcessSpec& spec);
  // Starts again with the latest spec (after it exited or was killed). Throws std::runtime_error
  // while it is still running. The new run's output is appended to the same log.
  pid_t restart(const std::string& name);

  // The name-taking calls below throw std::out_of_range for a name never started, except
  // log_path/read_log, which only compute/read the file.
  bool running(const std::string& name);        // reaps without blocking
  ExitStatus status(const std::string& name);   // reaps without blocking
  pid_t pid(const std::string& name) const;     // pid of the latest run (also its pgid)

  // Sends SIGTERM to the process group, waits up to grace for the process, then SIGKILL to the
  // group; anything left in the group afterwards is SIGKILLed too. Returns the exit status.
  // A process that is not running is left alone and its recorded status returned.
  ExitStatus stop(const std::string& name, std::chrono::milliseconds grace = std::chrono::seconds(3));
  // Sends sig to the process group right away and reaps without blocking; for SIGKILL waits for
  // the death. Returns the exit status (kRunning if it survived).
  ExitStatus kill(const std::string& name, int sig = SIGKILL);
  // stop() on every process, in reverse order of their latest start.
  void stop_all(std::chrono::milliseconds grace = std::chrono::seconds(3));
  // Waits until the process exits or timeout; returns the status (kRunning on timeout).
  ExitStatus wait(const std::string& name, std::chrono::milliseconds timeout);

  // Waits until the process's log contains needle (searching only what it wrote since its latest
  // start), or the process exits, or timeout: true only if found.
  bool wait_for_log(const std::string& name, const std::string& needle, std::chrono::milliseconds timeout);
  // Polls pred every 10 ms until true or timeout (pred is checked once more at the deadline).
  static bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout);

  const std::string& log_dir() const { return log_dir_; }
  std::string log_path(const std::string& name) const;  // <log_dir>/<name>.log
  std::string read_log(const std::string& name) const;  // whole log, "" if none yet
  std::string read_run_log(const std::string& name) const;  // only what the latest run wrote
  ProcessSpec spec(const std::string& name) const;
  std::vector<std::string> names() const;  // in order of first start

 private:
  struct Entry;
  Entry& entry_locked(const std::string& name) const;
  void reap_locked(Entry& e);
  pid_t start_locked(Entry& e);

  std::string log_dir_;
  mutable std::mutex mu_;
  std::map<std::string, std::unique_ptr<Entry>> entries_;
  std::vector<std::string> order_;
  std::uint64_t start_seq_ = 0;
};

// Runs a command to completion with a timeout (kills it, and its process group, when it runs
// over): for tools and tests. argv[0] without '/' is searched in PATH; stdout+stderr are collected
// into output; stdin is /dev/null. Throws std::runtime_error if it cannot be started.
struct RunResult {
  ExitStatus status;
  bool timed_out = false;
  std::string output;
};
RunResult run_command(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                      const std::map<std::string, std::string>& env = {});

}  // namespace vsearch::process
