// Wake-latency measurement of rt::PeriodicTimer, to run beside cyclictest with the same interval
// and priority (docs/BENCHMARKS.md):
//   bench_rt_timer_latency [--rate HZ] [--seconds S] [--priority P] [--cpu N] [--no-mlock]
//   cyclictest -m -p P -a N -i <1e6/HZ> -l <HZ*S> -h 2000 -q
// Prints one JSON object: the scheduling set-up results and the latency statistics in µs.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "ctracc/rt/loop_statistics.hpp"
#include "ctracc/rt/monotonic_clock.hpp"
#include "ctracc/rt/periodic_timer.hpp"
#include "ctracc/rt/rt_thread.hpp"
#include "ctracc/rt/scheduling.hpp"

namespace {

void print_stats(const char* name, const ctracc::rt::LatencySnapshot& s, bool last) {
  std::printf(
      "  \"%s\": {\"count\": %llu, \"min_us\": %.3f, \"p50_us\": %.3f, \"p99_us\": %.3f, "
      "\"p999_us\": %.3f, \"max_us\": %.3f, \"mean_us\": %.3f}%s\n",
      name, static_cast<unsigned long long>(s.count), s.min_ns * 1e-3, s.p50_ns * 1e-3,
      s.p99_ns * 1e-3, s.p999_ns * 1e-3, s.max_ns * 1e-3, s.mean_ns * 1e-3, last ? "" : ",");
}

}  // namespace

int main(int argc, char** argv) {
  double rate_hz = 1000.0;
  double seconds = 10.0;
  int priority = 80;
  int cpu = -1;
  bool mlock = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--rate" && has_value) {
      rate_hz = std::atof(argv[++i]);
    } else if (arg == "--seconds" && has_value) {
      seconds = std::atof(argv[++i]);
    } else if (arg == "--priority" && has_value) {
      priority = std::atoi(argv[++i]);
    } else if (arg == "--cpu" && has_value) {
      cpu = std::atoi(argv[++i]);
    } else if (arg == "--no-mlock") {
      mlock = false;
    } else {
      std::fprintf(stderr,
                   "usage: %s [--rate HZ] [--seconds S] [--priority P] [--cpu N] [--no-mlock]\n",
                   argv[0]);
      return 2;
    }
  }
  try {
    ctracc::rt::PeriodicTimer timer(ctracc::rt::PeriodicTimerOptions{rate_hz});
    ctracc::rt::LoopStatistics stats;
    const ctracc::rt::SetupResult lock =
        mlock ? ctracc::rt::lock_memory() : ctracc::rt::SetupResult{true, 0, "mlockall: skipped"};
    ctracc::rt::RtThreadOptions options;
    options.name = "ctracc-latency";
    options.fifo_priority = priority;
    if (cpu >= 0) {
      options.cpus = {cpu};
    }
    const auto ticks = static_cast<long long>(seconds * rate_hz);
    ctracc::rt::RtThread thread;
    thread.start(options, [&] {
      timer.start();
      for (long long k = 0; k < ticks; ++k) {
        const ctracc::rt::TickTiming tick = timer.wait();
        const std::int64_t done = ctracc::rt::monotonic_now_ns();
        stats.record_tick(tick.wake_latency_ns, done - tick.wake_ns, tick.missed_periods,
                          tick.overrun_streak);
      }
    });
    thread.join();
    const ctracc::rt::LoopStatisticsSnapshot s = stats.snapshot();
    std::printf("{\n  \"rate_hz\": %g, \"seconds\": %g, \"priority\": %d, \"cpu\": %d,\n", rate_hz,
                seconds, priority, cpu);
    std::printf("  \"setup\": [\"%s\"", lock.message.c_str());
    for (const ctracc::rt::SetupResult& r : thread.setup_results()) {
      std::printf(", \"%s\"", r.message.c_str());
    }
    std::printf("],\n  \"missed_periods\": %llu, \"overrun_ticks\": %llu,\n",
                static_cast<unsigned long long>(s.missed_periods),
                static_cast<unsigned long long>(s.overrun_ticks));
    print_stats("wake_latency", s.wake_latency, true);
    std::printf("}\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_rt_timer_latency: %s\n", e.what());
    return 2;
  }
  return 0;
}
