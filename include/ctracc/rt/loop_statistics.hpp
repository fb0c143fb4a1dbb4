#pragma once
// Per-tick timing statistics of the loop: wake latency, compute time and overruns measured every
// tick (ros2_control publishes such statistics instead of logging each overrun). A snapshot is
// one consistent cut: the tick count, the counters and both histograms belong to the same tick.

#include <atomic>
#include <cstdint>

#include "ctracc/rt/latency_histogram.hpp"

namespace ctracc::rt {

/// Options of LoopStatistics: one histogram each for wake latency and compute time.
struct LoopStatisticsOptions {
  LatencyHistogramOptions wake_latency{1000, 2'000'000};  ///< 1 µs bins up to 2 ms
  LatencyHistogramOptions compute_time{100, 1'000'000};   ///< 0.1 µs bins up to 1 ms
};

/// A snapshot of LoopStatistics.
struct LoopStatisticsSnapshot {
  LatencySnapshot wake_latency;
  LatencySnapshot compute_time;
  std::uint64_t ticks = 0;           ///< ticks recorded
  std::uint64_t missed_periods = 0;  ///< deadlines skipped in total (TickTiming::missed_periods)
  std::uint64_t overrun_ticks = 0;   ///< ticks that found their deadline missed
  std::uint64_t longest_overrun_streak = 0;
};

/// Wake latency and compute time histograms plus overrun counters; the loop thread records,
/// any thread reads.
class LoopStatistics {
 public:
  using Options = LoopStatisticsOptions;
  /// Throws RtError for invalid histogram options.
  explicit LoopStatistics(const Options& options = {});

  /// rt-safe (loop thread only): one tick's wake latency and compute time (ns), and the
  /// missed_periods and overrun_streak the timer reported for it.
  void record_tick(std::int64_t wake_latency_ns, std::int64_t compute_ns,
                   std::uint64_t missed_periods, std::uint64_t overrun_streak) noexcept;

  /// From any thread (allocates). Every field is of the same tick: ticks equals both
  /// histograms' counts. A sequence lock over the whole record (as in LatencyHistogram); the
  /// reader retries while a record_tick() overlaps its copy.
  LoopStatisticsSnapshot snapshot() const;

 private:
  std::atomic<std::uint64_t> sequence_{0};  ///< odd while record_tick() is writing
  LatencyHistogram wake_latency_;
  LatencyHistogram compute_time_;
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::uint64_t> missed_periods_{0};
  std::atomic<std::uint64_t> overrun_ticks_{0};
  std::atomic<std::uint64_t> longest_streak_{0};
};

}  // namespace ctracc::rt
