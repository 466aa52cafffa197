// Counters (see counters.hpp).
#include "vsearch/core/counters.hpp"

namespace vsearch::core {

void Counters::add(const std::string& name, std::uint64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  values_[name] += n;
}

std::uint64_t Counters::get(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = values_.find(name);
  return it == values_.end() ? 0 : it->second;
}

std::map<std::string, std::uint64_t> Counters::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return values_;
}

}  // namespace vsearch::core
