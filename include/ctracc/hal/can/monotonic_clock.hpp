#pragma once
// CLOCK_MONOTONIC in integer nanoseconds, the clock of CanFrame::stamp_ns and of the bus's
// deadlines: one definition for the hal sources that read it (hal depends on common only, so it
// cannot use rt's monotonic_now_ns()).

#include <cstdint>
#include <ctime>

namespace ctracc::hal::can {

/// rt-safe: CLOCK_MONOTONIC now, ns (a vDSO call, no system call on x86-64 and arm64).
inline std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace ctracc::hal::can
