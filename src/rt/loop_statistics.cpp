#include "ctracc/rt/loop_statistics.hpp"

#include <thread>

namespace ctracc::rt {

LoopStatistics::LoopStatistics(const Options& options)
    : wake_latency_(options.wake_latency), compute_time_(options.compute_time) {}

void LoopStatistics::record_tick(std::int64_t wake_latency_ns, std::int64_t compute_ns,
                                 std::uint64_t missed_periods,
                                 std::uint64_t overrun_streak) noexcept {
  const std::uint64_t s = sequence_.load(std::memory_order_relaxed);
  sequence_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);  // the odd sequence before the stores
  wake_latency_.record(wake_latency_ns);
  compute_time_.record(compute_ns);
  // Single writer: relaxed load + store are exact increments; readers see untorn values.
  ticks_.store(ticks_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  if (missed_periods > 0) {
    missed_periods_.store(missed_periods_.load(std::memory_order_relaxed) + missed_periods,
                          std::memory_order_relaxed);
    overrun_ticks_.store(overrun_ticks_.load(std::memory_order_relaxed) + 1,
                         std::memory_order_relaxed);
  }
  if (overrun_streak > longest_streak_.load(std::memory_order_relaxed)) {
    longest_streak_.store(overrun_streak, std::memory_order_relaxed);
  }
  sequence_.store(s + 2, std::memory_order_release);  // the stores before the even sequence
}

LoopStatisticsSnapshot LoopStatistics::snapshot() const {
  LoopStatisticsSnapshot s;
  for (;;) {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if (before & 1U) {
      std::this_thread::yield();
      continue;
    }
    s.wake_latency = wake_latency_.snapshot();
    s.compute_time = compute_time_.snapshot();
    s.ticks = ticks_.load(std::memory_order_relaxed);
    s.missed_periods = missed_periods_.load(std::memory_order_relaxed);
    s.overrun_ticks = overrun_ticks_.load(std::memory_order_relaxed);
    s.longest_overrun_streak = longest_streak_.load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);  // the loads before the second read
    if (sequence_.load(std::memory_order_relaxed) == before) return s;
  }
}

}  // namespace ctracc::rt
