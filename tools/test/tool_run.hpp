// For the tests of the command-line tools (vsearch_model, vsearch_maps): run a tool and keep its
// exit code and output, and a temporary directory of the test's own.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

namespace vsearch::tool_test {

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr together
};

// Runs "EXECUTABLE ARGS" through the shell; code is the exit status (-1 if it did not exit).
inline Result run(const std::string& executable, const std::string& args) {
  const std::string cmd = executable + " " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// /tmp/<name>_<pid>, created.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace vsearch::tool_test
