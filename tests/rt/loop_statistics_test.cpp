// LoopStatistics: a snapshot taken while the loop records is one consistent cut: the tick count
// equals both histograms' counts, and the overrun counters belong to the same tick.

#include "ctracc/rt/loop_statistics.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace {

TEST(LoopStatistics, SnapshotsAreOneConsistentCut) {
  ctracc::rt::LoopStatistics stats;
  std::atomic<bool> stop{false};
  std::thread loop([&] {
    std::uint64_t k = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      // Every 4th tick is an overrun of one missed period.
      const bool overrun = (k % 4) == 3;
      stats.record_tick(1000 + static_cast<std::int64_t>(k % 700), 5000, overrun ? 1 : 0,
                        overrun ? 1 : 0);
      ++k;
      // Bursts of 8 ticks back to back (snapshots taken then must retry and still come out
      // whole), then a pause like a 1 kHz tick's: a writer that never pauses starves the reader,
      // and under ThreadSanitizer, where a snapshot takes milliseconds, even 50 us pauses did.
      if (k % 8 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  int checked = 0;
  // 200 consistent cuts over at least 1000 ticks, or as many as 10 s give (under
  // ThreadSanitizer a snapshot of the two histograms' atomics takes milliseconds, and a tick in
  // between makes it retry).
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::uint64_t seen_ticks = 0;
  while ((checked < 200 || seen_ticks < 1000) && std::chrono::steady_clock::now() < end) {
    const ctracc::rt::LoopStatisticsSnapshot s = stats.snapshot();
    seen_ticks = s.ticks;
    ASSERT_EQ(s.wake_latency.count, s.ticks);
    ASSERT_EQ(s.compute_time.count, s.ticks);
    ASSERT_EQ(s.overrun_ticks, s.ticks / 4);
    ASSERT_EQ(s.missed_periods, s.ticks / 4);
    ++checked;
  }
  stop.store(true);
  loop.join();
  EXPECT_GE(checked, 20);
  const auto last = stats.snapshot();
  EXPECT_GT(last.ticks, 100u);
  EXPECT_EQ(last.wake_latency.count, last.ticks);
}

}  // namespace
