// A blocking queue between DDS receive threads (which must return quickly) and a service's
// run() loop, where the work happens. Bounded: when full, push() drops and returns false, so a
// flood of input is counted instead of exhausting memory. It never blocks the producer: a
// blocked Fast DDS receive thread also stops the acknowledgements the run loop's own reliable
// writers wait for, which deadlocks the service. Pacing is the sender's job (the launcher
// sends the next view once the map server has integrated the last).
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>

namespace vsearch::core {

template <typename T>
class WorkQueue {
 public:
  explicit WorkQueue(std::size_t capacity = 64) : capacity_(capacity) {}

  bool push(T item) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (items_.size() >= capacity_) return false;
      items_.push_back(std::move(item));
    }
    cv_.notify_one();
    return true;
  }

  std::optional<T> pop(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return !items_.empty(); })) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<T> items_;
};

}  // namespace vsearch::core
