#pragma once
// CLOCK_MONOTONIC in integer nanoseconds (docs/ARCHITECTURE.md, "Real-time rules": deadlines are
// absolute).

#include <cstdint>
#include <ctime>

namespace ctracc::rt {

/// rt-safe: CLOCK_MONOTONIC now, ns (a vDSO call, no system call on x86-64 and arm64).
inline std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// rt-safe: sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute, so a signal that
/// interrupts the sleep does not shift the deadline: the sleep is simply resumed).
inline void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    // The only possible error with a valid timespec is EINTR: resume the same absolute sleep.
  }
}

}  // namespace ctracc::rt
