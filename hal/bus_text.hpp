#pragma once
// Small helpers of the SocketCAN bus's sources (plan, channels, bus): the hexadecimal and time
// forms its messages use, and seconds to nanoseconds. Private to the hal module.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

namespace ctracc::hal::detail {

/// "0192h" for (0x192, 4): CiA's way of writing identifiers, objects and codes.
inline std::string hex(std::uint32_t v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%0*Xh", digits, v);
  return buf;
}

/// "0.05 s".
inline std::string seconds_text(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

inline std::int64_t to_ns(double s) noexcept {
  return static_cast<std::int64_t>(std::llround(s * 1e9));
}

}  // namespace ctracc::hal::detail
