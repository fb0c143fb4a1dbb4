#include "ctracc/rt/latency_histogram.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "allocation_counter.hpp"
#include "ctracc/rt/loop_statistics.hpp"
#include "ctracc/rt/rt_error.hpp"

namespace ctracc::rt {
namespace {

using ::testing::HasSubstr;

TEST(LatencyHistogram, RejectsInvalidOptions) {
  EXPECT_THROW(LatencyHistogram(LatencyHistogramOptions{0, 1000}), RtError);
  EXPECT_THROW(LatencyHistogram(LatencyHistogramOptions{-1, 1000}), RtError);
  EXPECT_THROW(LatencyHistogram(LatencyHistogramOptions{10, 0}), RtError);
  EXPECT_THAT(
      [&] {
        LatencyHistogram h(LatencyHistogramOptions{1, 1'000'000'000});
      },
      ::testing::ThrowsMessage<RtError>(HasSubstr("bins")))
      << "a billion bins accepted";
  // A range that is not a multiple of the width gets a partial last bin.
  LatencyHistogram h(LatencyHistogramOptions{300, 1000});
  EXPECT_EQ(h.bin_count(), 4u);
}

TEST(LatencyHistogram, EmptySnapshotIsAllZero) {
  LatencyHistogram h;
  const LatencySnapshot s = h.snapshot();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.max_ns, 0);
  EXPECT_EQ(s.p99_ns, 0);
  EXPECT_EQ(s.mean_ns, 0.0);
}

// Values 1, 2, ..., 10000 ns with 10 ns bins: the exact sample percentiles are known
// (p50 = 5000, p99 = 9900, p99.9 = 9990), and the reported ones are the upper edges of their
// bins: exact value rounded up to the next multiple of 10 (5000 lies in [5000, 5010)).
TEST(LatencyHistogram, PercentilesOfAUniformRampAreTheirBinUpperEdges) {
  LatencyHistogram h(LatencyHistogramOptions{10, 20'000});
  for (std::int64_t v = 1; v <= 10'000; ++v) {
    h.record(v);
  }
  const LatencySnapshot s = h.snapshot();
  EXPECT_EQ(s.count, 10'000u);
  EXPECT_EQ(s.min_ns, 1);
  EXPECT_EQ(s.max_ns, 10'000);
  EXPECT_DOUBLE_EQ(s.mean_ns, 5000.5);
  EXPECT_EQ(s.p50_ns, 5010);
  EXPECT_EQ(s.p99_ns, 9910);
  EXPECT_EQ(s.p999_ns, 10'000);  // 9990 lies in [9990, 10000)
  EXPECT_EQ(s.overflow_count, 0u);
  EXPECT_EQ(s.percentile_ns(1.0), 10'000);
  EXPECT_EQ(s.percentile_ns(1e-9), 10);  // the smallest value's bin [0, 10)
}

TEST(LatencyHistogram, OverflowBinAndExactMax) {
  LatencyHistogram h(LatencyHistogramOptions{1000, 100'000});
  for (int i = 0; i < 998; ++i) {
    h.record(5'500);
  }
  h.record(250'000);  // beyond the range
  h.record(7'000'000);
  const LatencySnapshot s = h.snapshot();
  EXPECT_EQ(s.overflow_count, 2u);
  EXPECT_EQ(s.max_ns, 7'000'000);
  EXPECT_EQ(s.p50_ns, 6'000);  // 5500 lies in [5000, 6000)
  EXPECT_EQ(s.p99_ns, 6'000);
  // rank ceil(0.999 * 1000) = 999 is the 250 µs value, in the overflow bin: reported as the max.
  EXPECT_EQ(s.p999_ns, 7'000'000);
  EXPECT_DOUBLE_EQ(s.mean_ns, (998.0 * 5500 + 250'000 + 7'000'000) / 1000.0);
}

// What a Prometheus bucket le="edge" is built from: the values below the edge, exactly at the
// bins' edges; an edge inside a bin counts only the bins wholly below it; the overflow bin never.
TEST(LatencyHistogram, CountBelowAnEdgeCountsTheBinsWhollyBelowIt) {
  LatencyHistogram h(LatencyHistogramOptions{1000, 10'000});  // bins of 1 µs up to 10 µs
  for (const std::int64_t v : {0, 999, 1000, 4999, 5000, 9999, 10'000, 50'000}) h.record(v);
  const LatencySnapshot s = h.snapshot();
  EXPECT_EQ(s.count_below(0), 0u);
  EXPECT_EQ(s.count_below(1000), 2u);    // 0 and 999, not 1000
  EXPECT_EQ(s.count_below(1500), 2u);    // 1000 is in the bin [1000, 2000), not wholly below
  EXPECT_EQ(s.count_below(5000), 4u);    // + 1000, 4999
  EXPECT_EQ(s.count_below(10'000), 6u);  // + 5000, 9999; 10 000 and 50 000 overflow
  EXPECT_EQ(s.count_below(1'000'000), 6u);
  EXPECT_EQ(s.count, 8u);
  EXPECT_EQ(LatencySnapshot{}.count_below(1000), 0u);
}

TEST(LatencyHistogram, NegativeValuesCountInTheFirstBinAndTheMin) {
  LatencyHistogram h(LatencyHistogramOptions{100, 1000});
  h.record(-50);
  h.record(150);
  const LatencySnapshot s = h.snapshot();
  EXPECT_EQ(s.bins[0], 1u);
  EXPECT_EQ(s.bins[1], 1u);
  EXPECT_EQ(s.min_ns, -50);
  EXPECT_DOUBLE_EQ(s.mean_ns, 50.0);
}

TEST(LatencyHistogram, RecordDoesNotAllocate) {
  LatencyHistogram h;
  LoopStatistics stats;
  ctracc::test::NoAllocationScope scope;
  for (std::int64_t v = 0; v < 10'000; v += 7) {
    h.record(v * 331);
    stats.record_tick(v, v / 2, v % 5 == 0 ? 1 : 0, 0);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

// A writer records a constant value as fast as it can while a reader snapshots: with a torn
// snapshot the bin total and count, or sum and count, would disagree, and the mean would differ
// from the constant. The seqlock makes every snapshot one consistent cut.
TEST(LatencyHistogram, ConcurrentSnapshotsAreConsistent) {
  constexpr std::int64_t kValue = 12'345;
  LatencyHistogram h(LatencyHistogramOptions{1000, 100'000});
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      h.record(kValue);
      // A short pause, like the gaps between ticks (only shorter): a writer that never pauses
      // would leave a seqlock reader no window to copy in.
      for (int spin = 0; spin < 100 && !stop.load(std::memory_order_relaxed); ++spin) {
      }
    }
  });
  while (h.snapshot().count < 1000) {
    std::this_thread::yield();  // the writer is running
  }
  int inconsistent = 0;
  std::uint64_t last_count = h.snapshot().count;
  // Back-to-back snapshots whose counts differ: the writer ran between them, i.e. truly at the
  // same time as the reader (on a loaded machine the threads may only time-slice). Keep reading
  // until 500 of those, for at most 10 s.
  int concurrent = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (concurrent < 500 && std::chrono::steady_clock::now() < deadline) {
    const LatencySnapshot s = h.snapshot();
    std::uint64_t total = 0;
    for (const std::uint64_t b : s.bins) {
      total += b;
    }
    if (total != s.count || (s.count > 0 && s.mean_ns != static_cast<double>(kValue)) ||
        s.count < last_count) {
      ++inconsistent;
    }
    concurrent += s.count != last_count ? 1 : 0;
    last_count = s.count;
  }
  stop.store(true);
  writer.join();
  EXPECT_EQ(inconsistent, 0);
  EXPECT_GT(concurrent, 0);  // the writer kept recording during the snapshots
}

TEST(LoopStatistics, CountsOverrunsAndStreaks) {
  LoopStatistics stats;
  stats.record_tick(1000, 500, 0, 0);
  stats.record_tick(2000, 1500, 2, 1);
  stats.record_tick(3000, 1500, 1, 2);
  stats.record_tick(1000, 500, 0, 0);
  const LoopStatisticsSnapshot s = stats.snapshot();
  EXPECT_EQ(s.ticks, 4u);
  EXPECT_EQ(s.missed_periods, 3u);
  EXPECT_EQ(s.overrun_ticks, 2u);
  EXPECT_EQ(s.longest_overrun_streak, 2u);
  EXPECT_EQ(s.wake_latency.count, 4u);
  EXPECT_EQ(s.wake_latency.max_ns, 3000);
  EXPECT_DOUBLE_EQ(s.compute_time.mean_ns, 1000.0);
}

}  // namespace
}  // namespace ctracc::rt
