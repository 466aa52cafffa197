// One log line format for every service: "<time> <service> <LEVEL> message" on stderr,
// which the process supervisor collects into per-service log files.
#pragma once

#include <sstream>
#include <string>

namespace vsearch::core {

enum class LogLevel { kDebug, kInfo, kWarn, kError };

void set_log_name(const std::string& name);
void log_line(LogLevel level, const std::string& message);

namespace detail {
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream s;
  (s << ... << args);
  return s.str();
}
}  // namespace detail

template <typename... Args>
void log_info(const Args&... args) { log_line(LogLevel::kInfo, detail::concat(args...)); }
template <typename... Args>
void log_warn(const Args&... args) { log_line(LogLevel::kWarn, detail::concat(args...)); }
template <typename... Args>
void log_error(const Args&... args) { log_line(LogLevel::kError, detail::concat(args...)); }

}  // namespace vsearch::core
