#pragma once
// Preallocated latency histogram (docs/ARCHITECTURE.md, "Real-time rules": wake latency and compute
// time measured every tick into preallocated histograms, p50/p99/p99.9/max). One writer (the loop
// thread) records; any other thread takes a consistent snapshot without a lock.
//
// Concurrency: a sequence lock built from atomics only (H.-J. Boehm, "Can seqlocks get along with
// programming language memory models?", MSPC 2012). The writer makes the sequence odd, updates
// the bins and scalars with relaxed atomic stores, and makes it even again with a release store.
// The reader loads the sequence (acquire), copies everything with relaxed loads, issues an acquire
// fence and reloads the sequence: equal and even means no record() overlapped the copy, so the
// snapshot is one consistent cut (the sum of the bins equals count, mean = sum / count exactly).
// The writer never waits for the reader; the reader retries (the loop records once per period,
// for tens of nanoseconds, so a retry is rare; a writer recording back to back without pause
// would starve the reader, which the loop never does). Every access is atomic: no data race.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace ctracc::rt {

/// Options of LatencyHistogram: bins [k w, (k+1) w) for k < ceil(range / w), plus one overflow
/// bin for values >= range. Negative values (a clock that read early) land in bin 0.
struct LatencyHistogramOptions {
  std::int64_t bin_width_ns = 1000;   ///< resolution of the percentiles, ns
  std::int64_t range_ns = 2'000'000;  ///< upper end of the regular bins, ns
};

/// A consistent copy of a histogram, with the derived statistics.
struct LatencySnapshot {
  std::uint64_t count = 0;
  std::int64_t min_ns = 0;  ///< exact; 0 when count == 0
  std::int64_t max_ns = 0;  ///< exact; 0 when count == 0
  double mean_ns = 0.0;     ///< exact (from the sum of the recorded values); 0 when count == 0
  std::int64_t p50_ns = 0;
  std::int64_t p99_ns = 0;
  std::int64_t p999_ns = 0;
  std::uint64_t overflow_count = 0;  ///< values >= range_ns
  std::int64_t bin_width_ns = 0;
  std::int64_t range_ns = 0;
  std::vector<std::uint64_t> bins;  ///< regular bins, then the overflow bin last

  /// Sample percentile, 0 < p <= 1: the upper edge of the bin holding the ceil(p count)-th
  /// smallest value, capped at max_ns. An upper bound of the exact sample percentile, at most one
  /// bin width above it; max_ns when that value is in the overflow bin. 0 when count == 0.
  std::int64_t percentile_ns(double p) const noexcept;
  /// The values in the bins wholly below `edge_ns` (all of them from range_ns on, but the
  /// overflow bin's): exactly the values < edge_ns when edge_ns is a multiple of bin_width_ns.
  std::uint64_t count_below(std::int64_t edge_ns) const noexcept;
};

/// Histogram of nanosecond durations; record() is rt-safe, snapshot() is for other threads.
class LatencyHistogram {
 public:
  using Options = LatencyHistogramOptions;

  /// Throws RtError for a non-positive width or range, or more than kMaxBins bins.
  explicit LatencyHistogram(const Options& options = {});
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  static constexpr std::size_t kMaxBins = 1u << 22;

  /// rt-safe (single writer thread): adds one value, ns.
  void record(std::int64_t value_ns) noexcept;

  /// Consistent snapshot, from any thread (allocates: not for the tick).
  LatencySnapshot snapshot() const;

  const Options& options() const noexcept { return options_; }
  std::size_t bin_count() const noexcept { return regular_bins_; }

 private:
  Options options_;
  std::size_t regular_bins_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> bins_;  ///< regular_bins_ + 1 (overflow last)
  std::atomic<std::uint64_t> sequence_{0};              ///< odd while record() is writing
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> sum_ns_{0};
  std::atomic<std::int64_t> min_ns_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

}  // namespace ctracc::rt
