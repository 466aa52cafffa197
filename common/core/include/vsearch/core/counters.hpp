// Thread-safe named counters: every service counts what it processed and what bad input it
// rejected, by reason, and publishes them in its ServiceStatus.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace vsearch::core {

class Counters {
 public:
  void add(const std::string& name, std::uint64_t n = 1);
  std::uint64_t get(const std::string& name) const;
  std::map<std::string, std::uint64_t> snapshot() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> values_;
};

}  // namespace vsearch::core
