#pragma once
// Internal helpers of the protocol codecs: little/big endian field access and the common frame
// format check. Not installed; codecs only.

#include <cstdint>

#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/protocol/decode_status.hpp"

namespace ctracc::hal::protocol::detail {

/// CANopen and MIT frames are classic data frames with 11-bit identifiers. An identifier with
/// bits above the 11 (no transport makes one, but a CanFrame can hold it) is not one either:
/// without this check a decoder that takes any identifier (mit::decode_command) accepted it.
constexpr DecodeStatus check_classic_standard(const can::CanFrame& f) noexcept {
  if (f.is_extended() || f.is_remote() || f.is_fd() || f.is_error() ||
      (f.id & ~can::kStandardIdMask) != 0) {
    return DecodeStatus::kBadFrameFormat;
  }
  return DecodeStatus::kOk;
}

inline std::uint32_t get_le(const can::CanFrame& f, unsigned offset, unsigned bytes) noexcept {
  std::uint32_t v = 0;
  for (unsigned i = 0; i < bytes; ++i) v |= std::uint32_t{f.data[offset + i]} << (8 * i);
  return v;
}

inline void put_le(can::CanFrame& f, unsigned offset, unsigned bytes, std::uint32_t v) noexcept {
  for (unsigned i = 0; i < bytes; ++i) f.data[offset + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

inline can::CanFrame frame(std::uint32_t id, std::uint8_t len) noexcept {
  can::CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}

}  // namespace ctracc::hal::protocol::detail
