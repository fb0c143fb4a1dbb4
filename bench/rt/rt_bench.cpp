// Micro benchmarks of the per-tick rt primitives: histogram record, ring push/pop.
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>
#include <vector>

#include "ctracc/rt/latency_histogram.hpp"
#include "ctracc/rt/loop_statistics.hpp"
#include "ctracc/rt/spsc_ring.hpp"

namespace {

using ctracc::rt::LatencyHistogram;
using ctracc::rt::SpscRing;

void BM_HistogramRecord(benchmark::State& state) {
  LatencyHistogram h;
  std::int64_t v = 0;
  for (auto _ : state) {
    h.record(v);
    v = (v + 7919) % 3'000'000;  // spread over the bins and the overflow bin
  }
}
BENCHMARK(BM_HistogramRecord);

void BM_LoopStatisticsRecordTick(benchmark::State& state) {
  ctracc::rt::LoopStatistics stats;
  std::int64_t v = 0;
  for (auto _ : state) {
    stats.record_tick(v, v / 3, 0, 0);
    v = (v + 7919) % 300'000;
  }
}
BENCHMARK(BM_LoopStatisticsRecordTick);

void BM_HistogramSnapshot(benchmark::State& state) {
  LatencyHistogram h;  // 2000 bins + overflow (the default wake-latency layout)
  for (std::int64_t v = 0; v < 100'000; ++v) {
    h.record(v * 13 % 2'000'000);
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(h.snapshot());
  }
}
BENCHMARK(BM_HistogramSnapshot);

// One telemetry record of a two-, six- and twelve-joint arm: 2 + 6 n doubles.
void BM_RingPushPop(benchmark::State& state) {
  const auto width = static_cast<std::size_t>(state.range(0));
  SpscRing<double> ring(ctracc::rt::SpscRingOptions{1024}, width);
  std::vector<double> record(width, 1.5);
  std::vector<double> out(width);
  for (auto _ : state) {
    ring.try_push(record);
    ring.try_pop(out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_RingPushPop)->Arg(14)->Arg(38)->Arg(74);

// Sustained two-thread throughput: the producer retries until each record is accepted while a
// consumer thread drains (the cache lines of the indices bounce between the cores).
void BM_RingTwoThreadThroughput(benchmark::State& state) {
  constexpr std::size_t kWidth = 37;
  SpscRing<double> ring(ctracc::rt::SpscRingOptions{4096}, kWidth);
  std::atomic<bool> stop{false};
  std::thread consumer([&] {
    std::vector<double> out(kWidth);
    while (!stop.load(std::memory_order_relaxed)) {
      while (ring.try_pop(out)) {
      }
    }
  });
  std::vector<double> record(kWidth, 2.5);
  for (auto _ : state) {
    while (!ring.try_push(record)) {
    }
  }
  stop.store(true);
  consumer.join();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["overflows_per_push"] =
      static_cast<double>(ring.counters().overflows) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_RingTwoThreadThroughput)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
