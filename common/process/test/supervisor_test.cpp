// Supervisor and run_command against small /bin/sh scripts.
#include "vsearch/process/supervisor.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

namespace vsearch::process {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string make_tmp_dir() {
  std::string tmpl = ::testing::TempDir() + "vsearch_process_XXXXXX";
  char* d = ::mkdtemp(tmpl.data());
  EXPECT_NE(d, nullptr);
  return tmpl;
}

ProcessSpec sh(const std::string& name, const std::string& script) {
  ProcessSpec s;
  s.name = name;
  s.executable = "/bin/sh";
  s.args = {"-c", script};
  return s;
}

long ms_since(Clock::time_point t0) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
}

// State letter, parent and group from /proc/<pid>/stat; false if the process is gone.
bool proc_stat(pid_t pid, char* state, pid_t* pgrp) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(in, line)) return false;
  auto close = line.rfind(')');
  if (close == std::string::npos) return false;
  std::istringstream rest(line.substr(close + 2));
  pid_t ppid;
  rest >> *state >> ppid >> *pgrp;
  return static_cast<bool>(rest);
}

// Processes that still run (not zombies) in process group pgid.
int live_in_group(pid_t pgid) {
  int n = 0;
  DIR* d = ::opendir("/proc");
  if (!d) return -1;
  while (dirent* e = ::readdir(d)) {
    char* end;
    long pid = std::strtol(e->d_name, &end, 10);
    if (*end != '\0' || pid <= 0) continue;
    char state;
    pid_t pgrp;
    if (proc_stat(static_cast<pid_t>(pid), &state, &pgrp) && pgrp == pgid && state != 'Z') ++n;
  }
  ::closedir(d);
  return n;
}

bool alive(pid_t pid) {
  char state;
  pid_t pgrp;
  return proc_stat(pid, &state, &pgrp) && state != 'Z';
}

// Runs before main() when this binary is started as the helper of ChildDiesWithSupervisingProcess.
struct OrphanHelper {
  OrphanHelper() {
    const char* dir = std::getenv("VSEARCH_PROCESS_TEST_ORPHAN_DIR");
    if (!dir) return;
    auto* s = new Supervisor(dir);  // never destroyed: the helper just dies
    pid_t p = s->start(sh("orphan", "exec sleep 100"));
    std::string line = "orphan pid " + std::to_string(p) + "\n";
    ssize_t w = ::write(1, line.data(), line.size());
    ::_exit(w == static_cast<ssize_t>(line.size()) ? 0 : 1);
  }
} orphan_helper;

class SupervisorTest : public ::testing::Test {
 protected:
  std::string dir_ = make_tmp_dir();
};

TEST_F(SupervisorTest, StartCollectsStdoutAndStderr) {
  Supervisor s(dir_ + "/logs");
  pid_t p = s.start(sh("hello", "echo hello out; echo hello err >&2"));
  EXPECT_GT(p, 0);
  EXPECT_EQ(s.pid("hello"), p);
  ExitStatus st = s.wait("hello", 2s);
  EXPECT_EQ(st.kind, ExitKind::kExited);
  EXPECT_EQ(st.code, 0);
  EXPECT_EQ(s.log_path("hello"), dir_ + "/logs/hello.log");
  std::string log = s.read_log("hello");
  EXPECT_NE(log.find("hello out"), std::string::npos) << log;
  EXPECT_NE(log.find("hello err"), std::string::npos) << log;
  EXPECT_FALSE(s.running("hello"));
  EXPECT_EQ(s.names(), std::vector<std::string>{"hello"});
}

TEST_F(SupervisorTest, ExitCodeReported) {
  Supervisor s(dir_);
  s.start(sh("x", "exit 7"));
  ASSERT_TRUE(Supervisor::wait_until([&] { return !s.running("x"); }, 2s));
  ExitStatus st = s.status("x");
  EXPECT_EQ(st.kind, ExitKind::kExited);
  EXPECT_EQ(st.code, 7);
  EXPECT_EQ(to_string(st), "exited 7");
}

TEST_F(SupervisorTest, EnvAddedAndOverridingParentEnv) {
  ::setenv("VSEARCH_PROC_TEST_INHERITED", "from-parent", 1);
  ::setenv("VSEARCH_PROC_TEST_OVERRIDE", "old", 1);
  Supervisor s(dir_);
  ProcessSpec spec = sh("env", "echo A=$VSEARCH_PROC_TEST_A I=$VSEARCH_PROC_TEST_INHERITED O=$VSEARCH_PROC_TEST_OVERRIDE");
  spec.env = {{"VSEARCH_PROC_TEST_A", "alpha"}, {"VSEARCH_PROC_TEST_OVERRIDE", "new"}};
  s.start(spec);
  s.wait("env", 2s);
  EXPECT_NE(s.read_log("env").find("A=alpha I=from-parent O=new"), std::string::npos) << s.read_log("env");
}

TEST_F(SupervisorTest, WorkingDirAndStdinAndNoInheritedFds) {
  // A descriptor without O_CLOEXEC in the parent must not reach the child.
  int leaked = ::open("/dev/null", O_RDONLY);
  ASSERT_GE(leaked, 3);
  Supervisor s(dir_ + "/logs");
  ProcessSpec spec = sh("cwd",
                        "pwd; echo stdin=$(readlink /proc/$$/fd/0); "
                        "if [ -e /proc/$$/fd/" + std::to_string(leaked) + " ]; then echo fd-leaked; else echo fd-closed; fi");
  spec.working_dir = dir_;
  s.start(spec);
  s.wait("cwd", 2s);
  ::close(leaked);
  std::string log = s.read_log("cwd");
  char real[PATH_MAX];
  ASSERT_NE(::realpath(dir_.c_str(), real), nullptr);
  EXPECT_NE(log.find(std::string(real) + "\n"), std::string::npos) << log;
  EXPECT_NE(log.find("stdin=/dev/null"), std::string::npos) << log;
  EXPECT_NE(log.find("fd-closed"), std::string::npos) << log;
}

TEST_F(SupervisorTest, WaitForLogFindsDelayedLine) {
  Supervisor s(dir_);
  s.start(sh("late", "echo starting; sleep 0.3; echo service ready; sleep 5"));
  auto t0 = Clock::now();
  EXPECT_TRUE(s.wait_for_log("late", "service ready", 2s));
  EXPECT_GE(ms_since(t0), 200);
  EXPECT_TRUE(s.running("late"));
  s.stop("late");
}

TEST_F(SupervisorTest, WaitForLogTimesOut) {
  Supervisor s(dir_);
  s.start(sh("quiet", "echo something else; sleep 5"));
  auto t0 = Clock::now();
  EXPECT_FALSE(s.wait_for_log("quiet", "ready", 200ms));
  long ms = ms_since(t0);
  EXPECT_GE(ms, 190);
  EXPECT_LT(ms, 1000);
}

TEST_F(SupervisorTest, WaitForLogFalseWhenProcessExitsFirst) {
  Supervisor s(dir_);
  s.start(sh("dies", "echo not it; sleep 0.1; exit 3"));
  auto t0 = Clock::now();
  EXPECT_FALSE(s.wait_for_log("dies", "ready", 2s));
  EXPECT_LT(ms_since(t0), 1000);
  EXPECT_EQ(s.status("dies").code, 3);
  // A line printed right before exiting still counts.
  s.start(sh("last", "echo ready; exit 0"));
  EXPECT_TRUE(s.wait_for_log("last", "ready", 2s));
}

TEST_F(SupervisorTest, WaitForLogOnlySeesLatestRun) {
  Supervisor s(dir_ + "/logs");
  ProcessSpec spec = sh("once", "if [ -f flag ]; then sleep 5; else touch flag; echo ready; fi");
  spec.working_dir = dir_;
  s.start(spec);
  ASSERT_TRUE(s.wait_for_log("once", "ready", 2s));
  s.wait("once", 2s);
  s.restart("once");
  EXPECT_FALSE(s.wait_for_log("once", "ready", 200ms));
  EXPECT_NE(s.read_log("once").find("ready"), std::string::npos);
  EXPECT_EQ(s.read_run_log("once"), "");
}

TEST_F(SupervisorTest, StopSendsTermFirst) {
  Supervisor s(dir_);
  s.start(sh("polite", "trap 'echo bye; exit 0' TERM; echo started; while :; do sleep 0.05; done"));
  ASSERT_TRUE(s.wait_for_log("polite", "started", 2s));
  auto t0 = Clock::now();
  ExitStatus st = s.stop("polite");
  EXPECT_LT(ms_since(t0), 1000);
  EXPECT_EQ(st.kind, ExitKind::kExited);
  EXPECT_EQ(st.code, 0);
  EXPECT_NE(s.read_log("polite").find("bye"), std::string::npos) << s.read_log("polite");
  EXPECT_FALSE(s.running("polite"));
  // Stopping again is harmless and returns the same status.
  EXPECT_EQ(s.stop("polite").code, 0);
}

TEST_F(SupervisorTest, StopKillsAfterGraceWhenTermIgnored) {
  Supervisor s(dir_);
  s.start(sh("stubborn", "trap '' TERM; echo started; while :; do sleep 0.05; done"));
  ASSERT_TRUE(s.wait_for_log("stubborn", "started", 2s));
  auto t0 = Clock::now();
  ExitStatus st = s.stop("stubborn", 300ms);
  long ms = ms_since(t0);
  EXPECT_GE(ms, 290);
  EXPECT_LT(ms, 1500);
  EXPECT_EQ(st.kind, ExitKind::kSignaled);
  EXPECT_EQ(st.signal, SIGKILL);
}

TEST_F(SupervisorTest, KillReportsSignal) {
  Supervisor s(dir_);
  pid_t p = s.start(sh("victim", "sleep 100"));
  ASSERT_TRUE(s.running("victim"));
  ExitStatus st = s.kill("victim");
  EXPECT_EQ(st.kind, ExitKind::kSignaled);
  EXPECT_EQ(st.signal, 9);
  EXPECT_FALSE(s.running("victim"));
  EXPECT_EQ(to_string(st).rfind("signaled 9", 0), 0u);
  // Reaped: no zombie left behind.
  errno = 0;
  EXPECT_EQ(::waitpid(p, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
  EXPECT_FALSE(alive(p));
}

TEST_F(SupervisorTest, KillWithOtherSignalDoesNotBlock) {
  Supervisor s(dir_);
  s.start(sh("usr", "trap 'echo got usr1' USR1; echo started; while :; do sleep 0.05; done"));
  ASSERT_TRUE(s.wait_for_log("usr", "started", 2s));
  EXPECT_EQ(s.kill("usr", SIGUSR1).kind, ExitKind::kRunning);
  EXPECT_TRUE(s.wait_for_log("usr", "got usr1", 2s));
  s.kill("usr", SIGTERM);
  ExitStatus st = s.wait("usr", 2s);
  EXPECT_EQ(st.kind, ExitKind::kSignaled);
  EXPECT_EQ(st.signal, SIGTERM);
}

TEST_F(SupervisorTest, RestartAppendsToSameLogWithNewPid) {
  Supervisor s(dir_);
  pid_t p1 = s.start(sh("again", "echo run pid $$; sleep 100"));
  ASSERT_TRUE(s.wait_for_log("again", "run pid", 2s));
  EXPECT_EQ(s.kill("again").signal, SIGKILL);
  pid_t p2 = s.restart("again");
  EXPECT_NE(p1, p2);
  EXPECT_EQ(s.pid("again"), p2);
  ASSERT_TRUE(s.wait_for_log("again", "run pid " + std::to_string(p2), 2s));
  std::string log = s.read_log("again");
  EXPECT_NE(log.find("run pid " + std::to_string(p1) + "\n"), std::string::npos) << log;
  EXPECT_LT(log.find(std::to_string(p1)), log.find(std::to_string(p2))) << log;
  EXPECT_EQ(s.read_run_log("again"), "run pid " + std::to_string(p2) + "\n");
  EXPECT_EQ(s.names(), std::vector<std::string>{"again"});
}

TEST_F(SupervisorTest, StartWhileRunningThrows) {
  Supervisor s(dir_);
  s.start(sh("dup", "sleep 5"));
  EXPECT_THROW(s.start(sh("dup", "sleep 5")), std::runtime_error);
  EXPECT_THROW(s.restart("dup"), std::runtime_error);
  EXPECT_THROW(s.start(sh("bad/name", "true")), std::invalid_argument);
  EXPECT_THROW(s.status("nobody"), std::out_of_range);
  EXPECT_THROW(s.restart("nobody"), std::out_of_range);
}

TEST_F(SupervisorTest, MissingExecutableThrowsNamingIt) {
  Supervisor s(dir_);
  ProcessSpec spec;
  spec.name = "ghost";
  spec.executable = dir_ + "/no/such/binary";
  try {
    s.start(spec);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(spec.executable), std::string::npos) << e.what();
  }
  // Not executable.
  spec.executable = dir_ + "/plain.txt";
  std::ofstream(spec.executable) << "hi\n";
  try {
    s.start(spec);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(spec.executable), std::string::npos) << e.what();
  }
  // Executable, but exec fails (missing interpreter).
  spec.executable = dir_ + "/bad_interp.sh";
  std::ofstream(spec.executable) << "#!/no/such/interpreter\n";
  ::chmod(spec.executable.c_str(), 0755);
  try {
    s.start(spec);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(spec.executable), std::string::npos) << e.what();
  }
  EXPECT_TRUE(s.names().empty());
  // Bare names are searched in PATH.
  spec.executable = "sh";
  spec.args = {"-c", "echo via path"};
  s.start(spec);
  EXPECT_TRUE(s.wait_for_log("ghost", "via path", 2s));
}

TEST_F(SupervisorTest, StopReachesChildrenOfChild) {
  Supervisor s(dir_);
  pid_t p = s.start(sh("parent", "sleep 100 & echo started; wait"));
  ASSERT_TRUE(s.wait_for_log("parent", "started", 2s));
  ASSERT_TRUE(Supervisor::wait_until([&] { return live_in_group(p) == 2; }, 1s)) << live_in_group(p);
  s.stop("parent");
  EXPECT_TRUE(Supervisor::wait_until([&] { return live_in_group(p) == 0; }, 1s)) << live_in_group(p);
}

TEST_F(SupervisorTest, KillReachesChildrenOfChild) {
  Supervisor s(dir_);
  pid_t p = s.start(sh("parent", "sleep 100 & echo started; wait"));
  ASSERT_TRUE(s.wait_for_log("parent", "started", 2s));
  ASSERT_TRUE(Supervisor::wait_until([&] { return live_in_group(p) == 2; }, 1s));
  EXPECT_EQ(s.kill("parent").signal, SIGKILL);
  EXPECT_TRUE(Supervisor::wait_until([&] { return live_in_group(p) == 0; }, 1s)) << live_in_group(p);
}

TEST_F(SupervisorTest, StopAllInReverseStartOrder) {
  Supervisor s(dir_ + "/logs");
  for (const char* n : {"a", "b", "c"}) {
    ProcessSpec spec = sh(n, std::string("trap 'echo ") + n + " >> order.txt; exit 0' TERM; echo started; "
                             "while :; do sleep 0.05; done");
    spec.working_dir = dir_;
    s.start(spec);
    ASSERT_TRUE(s.wait_for_log(n, "started", 2s));
  }
  // b restarted last: stopped first.
  s.kill("b");
  s.restart("b");
  ASSERT_TRUE(s.wait_for_log("b", "started", 2s));
  s.stop_all();
  std::ifstream in(dir_ + "/order.txt");
  std::stringstream order;
  order << in.rdbuf();
  EXPECT_EQ(order.str(), "b\nc\na\n");
  for (const auto& n : s.names()) EXPECT_FALSE(s.running(n));
}

TEST_F(SupervisorTest, DestructorStopsEverything) {
  pid_t p;
  {
    Supervisor s(dir_);
    p = s.start(sh("left", "sleep 100"));
    ASSERT_TRUE(alive(p));
  }
  EXPECT_FALSE(alive(p));
  errno = 0;
  EXPECT_EQ(::waitpid(p, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
}

TEST_F(SupervisorTest, StartFromShortLivedThreadsKeepsProcessesAlive) {
  // PR_SET_PDEATHSIG follows the forking thread: processes must survive their starter thread.
  Supervisor s(dir_);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&s, i] { s.start(sh("t" + std::to_string(i), "echo up; sleep 100")); });
  for (auto& t : threads) t.join();
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(s.wait_for_log("t" + std::to_string(i), "up", 2s));
  std::this_thread::sleep_for(50ms);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(s.running("t" + std::to_string(i)));
  // Concurrent stops.
  threads.clear();
  for (int i = 0; i < 4; ++i) threads.emplace_back([&s, i] { s.stop("t" + std::to_string(i)); });
  for (auto& t : threads) t.join();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.status("t" + std::to_string(i)).signal, SIGTERM);
}

TEST_F(SupervisorTest, ChildDiesWithSupervisingProcess) {
  // This binary, re-run as a helper (see OrphanHelper below), starts "sleep 100" under a
  // Supervisor it never destroys, prints the pid and exits: PR_SET_PDEATHSIG must kill the sleep.
  RunResult r = run_command({"/proc/self/exe"}, 2s, {{"VSEARCH_PROCESS_TEST_ORPHAN_DIR", dir_}});
  ASSERT_EQ(r.status.kind, ExitKind::kExited) << r.output;
  ASSERT_EQ(r.status.code, 0) << r.output;
  auto at = r.output.find("orphan pid ");
  ASSERT_NE(at, std::string::npos) << r.output;
  pid_t p = static_cast<pid_t>(std::stol(r.output.substr(at + 11)));
  ASSERT_GT(p, 0);
  EXPECT_TRUE(Supervisor::wait_until([&] { return !alive(p); }, 2s)) << "pid " << p;
}

TEST(WaitUntil, TrueWhenPredicateTurnsTrueFalseOnTimeout) {
  std::atomic<int> n{0};
  EXPECT_TRUE(Supervisor::wait_until([&] { return ++n >= 3; }, 1s));
  EXPECT_EQ(n.load(), 3);
  auto t0 = Clock::now();
  EXPECT_FALSE(Supervisor::wait_until([] { return false; }, 100ms));
  EXPECT_GE(ms_since(t0), 95);
  EXPECT_LT(ms_since(t0), 500);
}

TEST(RunCommand, ReturnsOutputAndExitCode) {
  RunResult r = run_command({"sh", "-c", "echo out; echo err >&2; exit 4"}, 2s);
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.status.kind, ExitKind::kExited);
  EXPECT_EQ(r.status.code, 4);
  EXPECT_NE(r.output.find("out\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("err\n"), std::string::npos) << r.output;
}

TEST(RunCommand, PassesEnvAndLargeOutput) {
  RunResult r = run_command({"/bin/sh", "-c", "echo X=$X; seq 1 20000"}, 2s, {{"X", "y"}});
  EXPECT_EQ(r.status.code, 0);
  EXPECT_EQ(r.output.rfind("X=y\n1\n", 0), 0u);
  EXPECT_NE(r.output.find("\n20000\n"), std::string::npos);
}

TEST(RunCommand, TimesOutAndKillsItsGroup) {
  auto t0 = Clock::now();
  RunResult r = run_command({"sh", "-c", "sleep 10 & echo begun; sleep 10"}, 300ms);
  long ms = ms_since(t0);
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.status.kind, ExitKind::kSignaled);
  EXPECT_EQ(r.status.signal, SIGKILL);
  EXPECT_NE(r.output.find("begun"), std::string::npos);
  EXPECT_GE(ms, 290);
  EXPECT_LT(ms, 1500);
}

TEST(RunCommand, MissingCommandThrows) {
  EXPECT_THROW(run_command({"/no/such/tool"}, 1s), std::runtime_error);
  EXPECT_THROW(run_command({"no-such-tool-vsearch"}, 1s), std::runtime_error);
  EXPECT_THROW(run_command({}, 1s), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::process
