// A wake-up counter shared by the readers of one loop: each reader's listener calls notify()
// when data arrives (on a Fast DDS thread), and the loop sleeps in wait_until() until
// something arrived or its deadline passed, instead of polling each reader in turn.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace ddsrl::core::dds {

class Signal {
 public:
  using Clock = std::chrono::steady_clock;

  // Thread-safe; never blocks for long (takes the lock to bump the counter).
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++count_;
    }
    changed_.notify_all();
  }

  // Waits until notify() has been called since the caller last saw `seen` (updated to the
  // current count), or until `deadline`. Returns true when woken by a notification.
  bool wait_until(std::uint64_t& seen, Clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool woken = changed_.wait_until(lock, deadline, [&] { return count_ != seen; });
    seen = count_;
    return woken;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::uint64_t count_ = 0;
};

}  // namespace ddsrl::core::dds
