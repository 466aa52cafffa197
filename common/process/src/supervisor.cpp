// Process supervisor: fork/exec with a process group per child, logs appended per name.
#include "vsearch/process/supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "vsearch/core/log.hpp"

namespace vsearch::process {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kReapPoll = std::chrono::milliseconds(2);
constexpr auto kKillWait = std::chrono::seconds(10);  // how long a SIGKILLed process may take to die

std::string errno_text(int err) { return std::strerror(err); }

// Closes an fd on scope exit.
struct Fd {
  int fd = -1;
  explicit Fd(int f = -1) : fd(f) {}
  ~Fd() { reset(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  void reset(int f = -1) {
    if (fd >= 0) ::close(fd);
    fd = f;
  }
  int release() {
    int f = fd;
    fd = -1;
    return f;
  }
};

// Moves fd above 2 so the child's dup2 onto 0..2 never aliases a source (keeps O_CLOEXEC).
int above_stdio(int fd) {
  if (fd < 0 || fd > 2) return fd;
  int moved = ::fcntl(fd, F_DUPFD_CLOEXEC, 3);
  int err = errno;
  ::close(fd);
  errno = err;
  return moved;
}

ExitStatus decode(int st) {
  ExitStatus s;
  if (WIFEXITED(st)) {
    s.kind = ExitKind::kExited;
    s.code = WEXITSTATUS(st);
  } else if (WIFSIGNALED(st)) {
    s.kind = ExitKind::kSignaled;
    s.signal = WTERMSIG(st);
  }
  return s;
}

// Non-blocking reap of one pid. Returns true (and fills out) once it is gone.
bool try_reap(pid_t pid, ExitStatus* out) {
  for (;;) {
    int st = 0;
    pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) {
      *out = decode(st);
      return true;
    }
    if (r == 0) return false;
    if (errno == EINTR) continue;
    // ECHILD: reaped elsewhere (SIGCHLD ignored, or someone's waitpid(-1)); status unknown.
    *out = ExitStatus{ExitKind::kExited, -1, 0};
    return true;
  }
}

bool is_executable_file(const std::string& path, int* err) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    *err = errno;
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    *err = EACCES;
    return false;
  }
  if (::access(path.c_str(), X_OK) != 0) {
    *err = errno;
    return false;
  }
  return true;
}

// A path with '/' is taken as is; a bare name is searched in path_env (like execvp).
std::string resolve_executable(const std::string& exe, const std::string& path_env, const std::string& who) {
  if (exe.empty()) throw std::runtime_error(who + ": empty executable");
  int err = 0;
  if (exe.find('/') != std::string::npos) {
    if (is_executable_file(exe, &err)) return exe;
    if (err == ENOENT || err == ENOTDIR)
      throw std::runtime_error(who + ": executable '" + exe + "' not found");
    throw std::runtime_error(who + ": '" + exe + "' is not executable (" + errno_text(err) + ")");
  }
  std::stringstream dirs(path_env);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + exe;
    if (is_executable_file(candidate, &err)) return candidate;
  }
  throw std::runtime_error(who + ": executable '" + exe + "' not found in PATH");
}

std::vector<std::string> merged_env(const std::map<std::string, std::string>& extra) {
  std::map<std::string, std::string> all;
  for (char** e = environ; e && *e; ++e) {
    const char* eq = std::strchr(*e, '=');
    if (!eq) continue;
    all[std::string(*e, static_cast<std::size_t>(eq - *e))] = eq + 1;
  }
  for (const auto& [k, v] : extra) all[k] = v;
  std::vector<std::string> out;
  out.reserve(all.size());
  for (const auto& [k, v] : all) out.push_back(k + "=" + v);
  return out;
}

std::string path_for_lookup(const std::map<std::string, std::string>& env) {
  auto it = env.find("PATH");
  if (it != env.end()) return it->second;
  const char* p = std::getenv("PATH");
  return p ? p : "/usr/local/bin:/usr/bin:/bin";
}

struct SpawnRequest {
  std::string who;   // for messages
  std::string path;  // resolved executable
  std::vector<std::string> argv;
  std::vector<std::string> env;  // "K=V"
  std::string cwd;
  int out_fd = -1;  // becomes the child's stdout and stderr
};

// fork + exec in the calling thread. The child is a process group leader, gets SIGKILL when the
// forking thread dies, has stdin /dev/null, stdout+stderr out_fd, no other fds, default signals.
pid_t spawn_now(const SpawnRequest& r) {
  std::vector<char*> argv;
  for (const auto& a : r.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (const auto& e : r.env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const char* path = r.path.c_str();
  const char* cwd = r.cwd.empty() ? nullptr : r.cwd.c_str();

  Fd null_fd(above_stdio(::open("/dev/null", O_RDONLY | O_CLOEXEC)));
  if (null_fd.fd < 0) throw std::runtime_error(r.who + ": cannot open /dev/null: " + errno_text(errno));
  Fd out_fd(above_stdio(::fcntl(r.out_fd, F_DUPFD_CLOEXEC, 3)));
  if (out_fd.fd < 0) throw std::runtime_error(r.who + ": cannot dup output fd: " + errno_text(errno));
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error(r.who + ": pipe2: " + errno_text(errno));
  Fd err_r(p[0]);
  Fd err_w(above_stdio(p[1]));
  if (err_w.fd < 0) throw std::runtime_error(r.who + ": pipe fd: " + errno_text(errno));
  long max_fd = ::sysconf(_SC_OPEN_MAX);
  if (max_fd <= 0 || max_fd > (1L << 20)) max_fd = 1L << 20;
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(r.who + ": fork: " + errno_text(errno));
  if (pid == 0) {
    // Child: async-signal-safe calls only.
    const int ew = err_w.fd;
    auto fail = [ew](int stage) {
      int msg[2] = {stage, errno};
      ssize_t w = ::write(ew, msg, sizeof msg);
      (void)w;
      ::_exit(127);
    };
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    if (::dup2(null_fd.fd, 0) < 0 || ::dup2(out_fd.fd, 1) < 0 || ::dup2(out_fd.fd, 2) < 0) fail(0);
#ifdef SYS_close_range
    bool closed = ::syscall(SYS_close_range, 3u, static_cast<unsigned>(ew - 1), 0u) == 0 &&
                  ::syscall(SYS_close_range, static_cast<unsigned>(ew + 1), ~0u, 0u) == 0;
#else
    bool closed = false;
#endif
    if (!closed)
      for (long fd = 3; fd < max_fd; ++fd)
        if (fd != ew) ::close(static_cast<int>(fd));
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    for (int sig = 1; sig < NSIG; ++sig) {
      struct sigaction sa {};
      sa.sa_handler = SIG_DFL;
      ::sigaction(sig, &sa, nullptr);  // fails harmlessly for SIGKILL/SIGSTOP/reserved ones
    }
    if (cwd && ::chdir(cwd) != 0) fail(1);
    ::execve(path, argv.data(), envp.data());
    fail(2);
  }
  // Parent.
  ::setpgid(pid, pid);  // also here, so the group exists before we return (EACCES after exec: fine)
  err_w.reset();
  null_fd.reset();
  out_fd.reset();
  int msg[2] = {0, 0};
  ssize_t n;
  do {
    n = ::read(err_r.fd, msg, sizeof msg);
  } while (n < 0 && errno == EINTR);
  if (n == static_cast<ssize_t>(sizeof msg)) {
    int st;
    while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    switch (msg[0]) {
      case 1: throw std::runtime_error(r.who + ": cannot chdir to '" + r.cwd + "': " + errno_text(msg[1]));
      case 2: throw std::runtime_error(r.who + ": cannot exec '" + r.path + "': " + errno_text(msg[1]));
      default: throw std::runtime_error(r.who + ": cannot set up stdio for '" + r.path + "': " + errno_text(msg[1]));
    }
  }
  return pid;
}

// PR_SET_PDEATHSIG fires when the *thread* that forked exits. Supervisor children are therefore
// forked by one thread that lives as long as the process, so a child started from a short-lived
// thread (a test's std::thread, a worker) is not killed when that thread ends. Leaked on purpose:
// it must outlive static destruction.
class Keeper {
 public:
  static Keeper& get() {
    // A process forked (without exec) from one that used the keeper has no keeper thread:
    // it gets its own.
    static std::atomic<Keeper*> instance{nullptr};
    static std::mutex create;
    Keeper* k = instance.load();
    if (k && k->owner_ == ::getpid()) return *k;
    std::lock_guard<std::mutex> lock(create);
    k = instance.load();
    if (!k || k->owner_ != ::getpid()) {
      k = new Keeper;
      instance.store(k);
    }
    return *k;
  }
  pid_t spawn(const SpawnRequest& r) {
    Job job{&r, -1, {}, false};
    std::unique_lock<std::mutex> lock(mu_);
    queue_.push_back(&job);
    cv_.notify_all();
    done_cv_.wait(lock, [&job] { return job.done; });
    if (job.pid < 0) throw std::runtime_error(job.error);
    return job.pid;
  }

 private:
  Keeper() {
    // Block every signal in the keeper so it never runs handlers meant for other threads.
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    std::thread([this] { loop(); }).detach();
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }
  struct Job {
    const SpawnRequest* request;
    pid_t pid;
    std::string error;
    bool done;
  };
  [[noreturn]] void loop() {
    for (;;) {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return !queue_.empty(); });
      Job* job = queue_.front();
      queue_.pop_front();
      lock.unlock();
      try {
        job->pid = spawn_now(*job->request);
      } catch (const std::exception& e) {
        job->error = e.what();
      } catch (...) {
        job->error = job->request->who + ": unknown error";
      }
      lock.lock();
      job->done = true;
      done_cv_.notify_all();
    }
  }
  const pid_t owner_ = ::getpid();
  std::mutex mu_;
  std::condition_variable cv_;       // a job was queued
  std::condition_variable done_cv_;  // a job is done
  std::deque<Job*> queue_;
};

std::string read_file_from(const std::string& path, std::streamoff offset) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  in.seekg(offset);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string to_string(const ExitStatus& s) {
  switch (s.kind) {
    case ExitKind::kRunning: return "running";
    case ExitKind::kExited: return "exited " + std::to_string(s.code);
    case ExitKind::kSignaled: {
      const char* d = ::strsignal(s.signal);
      return "signaled " + std::to_string(s.signal) + (d ? std::string(" (") + d + ")" : std::string());
    }
  }
  return "?";
}

struct Supervisor::Entry {
  ProcessSpec spec;
  pid_t pid = -1;
  bool alive = false;  // started and not reaped yet
  ExitStatus status;
  std::streamoff log_start = 0;  // log size when the latest run started
  std::uint64_t seq = 0;         // order of the latest start
};

Supervisor::Supervisor(std::string log_dir) : log_dir_(std::move(log_dir)) {
  if (log_dir_.empty()) log_dir_ = ".";
  std::error_code ec;
  std::filesystem::create_directories(log_dir_, ec);
  if (ec || !std::filesystem::is_directory(log_dir_))
    throw std::runtime_error("Supervisor: cannot create log dir '" + log_dir_ + "': " + ec.message());
}

Supervisor::~Supervisor() {
  try {
    stop_all();
  } catch (...) {
  }
}

Supervisor::Entry& Supervisor::entry_locked(const std::string& name) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) throw std::out_of_range("Supervisor: no process named '" + name + "'");
  return *it->second;
}

void Supervisor::reap_locked(Entry& e) {
  if (!e.alive) return;
  ExitStatus s;
  if (try_reap(e.pid, &s)) {
    e.alive = false;
    e.status = s;
  }
}

pid_t Supervisor::start(const ProcessSpec& spec) {
  if (spec.name.empty() || spec.name.find('/') != std::string::npos || spec.name == "." || spec.name == "..")
    throw std::invalid_argument("Supervisor: bad process name '" + spec.name + "'");
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(spec.name);
  if (it != entries_.end()) {
    reap_locked(*it->second);
    if (it->second->alive)
      throw std::runtime_error("Supervisor: process '" + spec.name + "' is already running (pid " +
                               std::to_string(it->second->pid) + ")");
    Entry& e = *it->second;
    ProcessSpec old = e.spec;
    e.spec = spec;
    try {
      return start_locked(e);
    } catch (...) {
      e.spec = std::move(old);
      throw;
    }
  }
  auto e = std::make_unique<Entry>();
  e->spec = spec;
  pid_t pid = start_locked(*e);
  entries_.emplace(spec.name, std::move(e));
  order_.push_back(spec.name);
  return pid;
}

pid_t Supervisor::restart(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = entry_locked(name);
  reap_locked(e);
  if (e.alive)
    throw std::runtime_error("Supervisor: cannot restart '" + name + "': still running (pid " +
                             std::to_string(e.pid) + ")");
  return start_locked(e);
}

pid_t Supervisor::start_locked(Entry& e) {
  const ProcessSpec& spec = e.spec;
  SpawnRequest r;
  r.who = "Supervisor: cannot start '" + spec.name + "'";
  r.path = resolve_executable(spec.executable, path_for_lookup(spec.env), r.who);
  r.argv.push_back(spec.executable);
  r.argv.insert(r.argv.end(), spec.args.begin(), spec.args.end());
  r.env = merged_env(spec.env);
  r.cwd = spec.working_dir;
  const std::string log = log_path(spec.name);
  Fd log_fd(::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644));
  if (log_fd.fd < 0) throw std::runtime_error(r.who + ": cannot open log '" + log + "': " + errno_text(errno));
  struct stat st {};
  if (::fstat(log_fd.fd, &st) != 0) throw std::runtime_error(r.who + ": fstat '" + log + "': " + errno_text(errno));
  r.out_fd = log_fd.fd;
  const pid_t pid = Keeper::get().spawn(r);
  e.pid = pid;
  e.alive = true;
  e.status = ExitStatus{};
  e.log_start = static_cast<std::streamoff>(st.st_size);
  e.seq = ++start_seq_;
  return pid;
}

bool Supervisor::running(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = entry_locked(name);
  reap_locked(e);
  return e.alive;
}

ExitStatus Supervisor::status(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = entry_locked(name);
  reap_locked(e);
  return e.status;
}

pid_t Supervisor::pid(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  return entry_locked(name).pid;
}

ProcessSpec Supervisor::spec(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mu_);
  return entry_locked(name).spec;
}

std::vector<std::string> Supervisor::names() const {
  std::lock_guard<std::mutex> lock(mu_);
  return order_;
}

ExitStatus Supervisor::wait(const std::string& name, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      Entry& e = entry_locked(name);
      reap_locked(e);
      if (!e.alive || Clock::now() >= deadline) return e.status;
    }
    std::this_thread::sleep_for(kReapPoll);
  }
}

ExitStatus Supervisor::stop(const std::string& name, std::chrono::milliseconds grace) {
  pid_t p;
  {
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = entry_locked(name);
    reap_locked(e);
    if (!e.alive) return e.status;
    p = e.pid;
    ::kill(-p, SIGTERM);
  }
  // Polls until run p of name is reaped or the deadline passes; true when reaped.
  auto wait_gone = [&](Clock::time_point deadline, ExitStatus* out) {
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        Entry& e = entry_locked(name);
        if (e.pid != p) {  // reaped and restarted by another thread meanwhile
          *out = ExitStatus{ExitKind::kExited, -1, 0};
          return true;
        }
        reap_locked(e);
        if (!e.alive) {
          ::kill(-p, SIGKILL);  // whatever else is left in its group
          *out = e.status;
          return true;
        }
        if (Clock::now() >= deadline) return false;
      }
      std::this_thread::sleep_for(kReapPoll);
    }
  };
  ExitStatus s;
  if (wait_gone(Clock::now() + grace, &s)) return s;
  core::log_warn("process '", name, "' (pid ", p, ") still running ", grace.count(),
                 " ms after SIGTERM: sending SIGKILL");
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (entry_locked(name).pid == p) ::kill(-p, SIGKILL);
  }
  if (wait_gone(Clock::now() + kKillWait, &s)) return s;
  core::log_error("process '", name, "' (pid ", p, ") did not die after SIGKILL");
  return ExitStatus{};
}

ExitStatus Supervisor::kill(const std::string& name, int sig) {
  pid_t p;
  {
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = entry_locked(name);
    reap_locked(e);
    if (!e.alive) return e.status;
    p = e.pid;
    if (::kill(-p, sig) != 0 && errno == ESRCH) ::kill(p, sig);
    reap_locked(e);
    if (sig != SIGKILL || !e.alive) return e.status;
  }
  const auto deadline = Clock::now() + kKillWait;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = entry_locked(name);
    if (e.pid != p) return ExitStatus{ExitKind::kSignaled, 0, SIGKILL};
    reap_locked(e);
    if (!e.alive || Clock::now() >= deadline) return e.status;
  }
}

void Supervisor::stop_all(std::chrono::milliseconds grace) {
  std::vector<std::pair<std::uint64_t, std::string>> by_start;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [name, e] : entries_) by_start.emplace_back(e->seq, name);
  }
  std::sort(by_start.rbegin(), by_start.rend());
  for (const auto& [seq, name] : by_start) stop(name, grace);
}

bool Supervisor::wait_for_log(const std::string& name, const std::string& needle,
                              std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  pid_t p;
  std::streamoff offset;
  {
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = entry_locked(name);
    p = e.pid;
    offset = e.log_start;
  }
  if (needle.empty()) return true;
  Fd fd(::open(log_path(name).c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.fd >= 0) ::lseek(fd.fd, offset, SEEK_SET);
  std::string window;  // unread tail that may still hold the start of a match
  auto scan = [&] {
    if (fd.fd < 0) return false;
    char buf[8192];
    for (;;) {
      ssize_t n = ::read(fd.fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      window.append(buf, static_cast<std::size_t>(n));
      if (window.find(needle) != std::string::npos) return true;
      if (window.size() >= needle.size()) window.erase(0, window.size() - (needle.size() - 1));
    }
    return false;
  };
  for (;;) {
    bool gone;
    {
      std::lock_guard<std::mutex> lock(mu_);
      Entry& e = entry_locked(name);
      if (e.pid == p) reap_locked(e);
      gone = e.pid != p || !e.alive;
    }
    // Scanning after the exit check sees everything the process wrote before it died.
    if (scan()) return true;
    if (gone || Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

bool Supervisor::wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (pred()) return true;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::min<Clock::duration>(std::chrono::milliseconds(10), deadline - now));
  }
}

std::string Supervisor::log_path(const std::string& name) const { return log_dir_ + "/" + name + ".log"; }

std::string Supervisor::read_log(const std::string& name) const { return read_file_from(log_path(name), 0); }

std::string Supervisor::read_run_log(const std::string& name) const {
  std::streamoff offset;
  {
    std::lock_guard<std::mutex> lock(mu_);
    offset = entry_locked(name).log_start;
  }
  return read_file_from(log_path(name), offset);
}

RunResult run_command(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                      const std::map<std::string, std::string>& env) {
  if (argv.empty()) throw std::invalid_argument("run_command: empty argv");
  SpawnRequest r;
  r.who = "run_command: cannot start '" + argv[0] + "'";
  r.path = resolve_executable(argv[0], path_for_lookup(env), r.who);
  r.argv = argv;
  r.env = merged_env(env);
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error(r.who + ": pipe2: " + errno_text(errno));
  Fd rd(p[0]);
  {
    Fd wr(p[1]);
    r.out_fd = wr.fd;
    // Forked by this thread, which blocks below until the command ends: PDEATHSIG is right here.
    const pid_t pid = spawn_now(r);
    wr.reset();
    ::fcntl(rd.fd, F_SETFL, ::fcntl(rd.fd, F_GETFL) | O_NONBLOCK);

    RunResult result;
    const auto deadline = Clock::now() + timeout;
    bool reaped = false, eof = false;
    Clock::time_point drain_until{};
    constexpr auto kDrain = std::chrono::milliseconds(200);  // output from leftovers after exit
    auto read_some = [&] {
      char buf[8192];
      for (;;) {
        ssize_t n = ::read(rd.fd, buf, sizeof buf);
        if (n > 0) {
          result.output.append(buf, static_cast<std::size_t>(n));
          continue;
        }
        if (n == 0) eof = true;
        if (n < 0 && errno == EINTR) continue;
        return;
      }
    };
    for (;;) {
      const auto now = Clock::now();
      auto until = reaped ? drain_until : deadline;
      auto wait_ms = std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count();
      wait_ms = std::clamp<long long>(wait_ms, 0, 20);
      if (!eof) {
        struct pollfd pfd {rd.fd, POLLIN, 0};
        ::poll(&pfd, 1, static_cast<int>(wait_ms));
        read_some();
      } else if (!reaped) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      if (!reaped && try_reap(pid, &result.status)) {
        reaped = true;
        drain_until = Clock::now() + kDrain;
      }
      if (reaped && (eof || Clock::now() >= drain_until)) break;
      if (!reaped && Clock::now() >= deadline) {
        result.timed_out = true;
        ::kill(-pid, SIGKILL);
        ::kill(pid, SIGKILL);
        int st = 0;
        pid_t w;
        while ((w = ::waitpid(pid, &st, 0)) < 0 && errno == EINTR) {
        }
        result.status = w == pid ? decode(st) : ExitStatus{ExitKind::kSignaled, 0, SIGKILL};
        reaped = true;
        drain_until = Clock::now() + kDrain;
      }
    }
    return result;
  }
}

}  // namespace vsearch::process
