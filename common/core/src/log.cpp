// Log lines on stderr, one write per line so that lines of threads do not interleave.
#include "vsearch/core/log.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>

namespace vsearch::core {
namespace {
std::string& log_name() {
  static std::string name = "vsearch";
  return name;
}
std::mutex& log_mutex() {
  static std::mutex m;
  return m;
}
const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug: return "DEBUG";
    case LogLevel::kInfo: return "INFO";
    case LogLevel::kWarn: return "WARN";
    case LogLevel::kError: return "ERROR";
  }
  return "?";
}
}  // namespace

void set_log_name(const std::string& name) {
  std::lock_guard<std::mutex> lock(log_mutex());
  log_name() = name;
}

void log_line(LogLevel level, const std::string& message) {
  const auto now = std::chrono::system_clock::now();
  const auto t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%H:%M:%S", &tm);
  std::lock_guard<std::mutex> lock(log_mutex());
  std::fprintf(stderr, "%s.%03lld %s %s %s\n", stamp, static_cast<long long>(ms), log_name().c_str(),
               level_name(level), message.c_str());
  std::fflush(stderr);
}

}  // namespace vsearch::core
