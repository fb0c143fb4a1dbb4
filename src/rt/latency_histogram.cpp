#include "ctracc/rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "ctracc/rt/rt_error.hpp"

namespace ctracc::rt {

namespace {
constexpr auto kRelaxed = std::memory_order_relaxed;

// Single-writer increment: a plain load and store (no locked read-modify-write in the tick).
template <class V>
void add_relaxed(std::atomic<V>& a, V v) noexcept {
  a.store(a.load(kRelaxed) + v, kRelaxed);
}
}  // namespace

std::uint64_t LatencySnapshot::count_below(std::int64_t edge_ns) const noexcept {
  if (bins.empty() || bin_width_ns <= 0 || edge_ns <= 0) return 0;
  const std::size_t regular = bins.size() - 1;  // the overflow bin is last
  const auto whole = static_cast<std::size_t>(
      std::min<std::int64_t>(edge_ns / bin_width_ns, static_cast<std::int64_t>(regular)));
  std::uint64_t n = 0;
  for (std::size_t k = 0; k < whole; ++k) n += bins[k];
  return n;
}

std::int64_t LatencySnapshot::percentile_ns(double p) const noexcept {
  if (count == 0 || bins.empty() || !(p > 0.0)) {
    return 0;
  }
  p = std::min(p, 1.0);
  // ceil(p * count) computed in long double: p = 0.999 and count = 1000 must give rank 999.
  auto rank = static_cast<std::uint64_t>(
      std::ceil(static_cast<long double>(p) * static_cast<long double>(count) - 1e-9L));
  rank = std::clamp<std::uint64_t>(rank, 1, count);
  std::uint64_t cumulative = 0;
  const std::size_t regular = bins.size() - 1;
  for (std::size_t k = 0; k < regular; ++k) {
    cumulative += bins[k];
    if (cumulative >= rank) {
      const std::int64_t upper_edge = static_cast<std::int64_t>(k + 1) * bin_width_ns;
      return std::min(upper_edge, max_ns);
    }
  }
  return max_ns;  // the rank lies in the overflow bin
}

LatencyHistogram::LatencyHistogram(const Options& options) : options_(options) {
  if (options.bin_width_ns <= 0) {
    throw RtError("histogram bin_width_ns " + std::to_string(options.bin_width_ns) +
                  ": must be > 0");
  }
  if (options.range_ns <= 0) {
    throw RtError("histogram range_ns " + std::to_string(options.range_ns) + ": must be > 0");
  }
  const auto bins = static_cast<std::uint64_t>((options.range_ns + options.bin_width_ns - 1) /
                                               options.bin_width_ns);
  if (bins > kMaxBins) {
    throw RtError("histogram range_ns " + std::to_string(options.range_ns) + " / bin_width_ns " +
                  std::to_string(options.bin_width_ns) + " gives " + std::to_string(bins) +
                  " bins: at most " + std::to_string(kMaxBins));
  }
  regular_bins_ = static_cast<std::size_t>(bins);
  bins_ = std::make_unique<std::atomic<std::uint64_t>[]>(regular_bins_ + 1);
  for (std::size_t k = 0; k <= regular_bins_; ++k) {
    bins_[k].store(0, kRelaxed);  // touches every page before the loop starts
  }
}

void LatencyHistogram::record(std::int64_t value_ns) noexcept {
  std::size_t bin = regular_bins_;  // overflow
  if (value_ns < options_.range_ns) {
    bin = value_ns <= 0 ? 0 : static_cast<std::size_t>(value_ns / options_.bin_width_ns);
  }
  const std::uint64_t seq = sequence_.load(kRelaxed);
  sequence_.store(seq + 1, kRelaxed);
  // Orders the odd sequence before the data stores below (Boehm's writer side).
  std::atomic_thread_fence(std::memory_order_release);
  const std::uint64_t n = count_.load(kRelaxed);
  if (n == 0 || value_ns < min_ns_.load(kRelaxed)) {
    min_ns_.store(value_ns, kRelaxed);
  }
  if (n == 0 || value_ns > max_ns_.load(kRelaxed)) {
    max_ns_.store(value_ns, kRelaxed);
  }
  add_relaxed(bins_[bin], std::uint64_t{1});
  add_relaxed(sum_ns_, value_ns);
  count_.store(n + 1, kRelaxed);
  // Release: a reader that sees seq + 2 also sees every store above.
  sequence_.store(seq + 2, std::memory_order_release);
}

LatencySnapshot LatencyHistogram::snapshot() const {
  LatencySnapshot s;
  s.bin_width_ns = options_.bin_width_ns;
  s.range_ns = options_.range_ns;
  s.bins.resize(regular_bins_ + 1);
  std::int64_t sum = 0;
  for (unsigned attempt = 0;; ++attempt) {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if ((before & 1u) == 0) {
      for (std::size_t k = 0; k <= regular_bins_; ++k) {
        s.bins[k] = bins_[k].load(kRelaxed);
      }
      s.count = count_.load(kRelaxed);
      sum = sum_ns_.load(kRelaxed);
      s.min_ns = min_ns_.load(kRelaxed);
      s.max_ns = max_ns_.load(kRelaxed);
      // Orders the loads above before the re-check (Boehm's reader side).
      std::atomic_thread_fence(std::memory_order_acquire);
      if (sequence_.load(kRelaxed) == before) {
        break;
      }
    }
    if (attempt % 64 == 63) {
      std::this_thread::yield();  // the writer was preempted mid-record; let it finish
    }
  }
  s.overflow_count = s.bins.back();
  if (s.count > 0) {
    s.mean_ns = static_cast<double>(sum) / static_cast<double>(s.count);
    s.p50_ns = s.percentile_ns(0.5);
    s.p99_ns = s.percentile_ns(0.99);
    s.p999_ns = s.percentile_ns(0.999);
  }
  return s;
}

}  // namespace ctracc::rt
