#include "ctracc/client/stream_protocol.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace ctracc::client {
namespace {

// Little-endian field access at a byte offset (docs/STREAMING.md: every field little-endian).
template <class T>
void put(std::vector<std::uint8_t>& out, std::size_t offset, T value) {
  using U = std::conditional_t<
      sizeof(T) == 8, std::uint64_t,
      std::conditional_t<sizeof(T) == 4, std::uint32_t,
                         std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint8_t>>>;
  const U bits = std::bit_cast<U>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out[offset + i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

template <class T>
T get(std::span<const std::uint8_t> in, std::size_t offset) {
  using U = std::conditional_t<
      sizeof(T) == 8, std::uint64_t,
      std::conditional_t<sizeof(T) == 4, std::uint32_t,
                         std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint8_t>>>;
  U bits = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) bits |= static_cast<U>(U{in[offset + i]} << (8 * i));
  return std::bit_cast<T>(bits);
}

void put_vector(std::vector<std::uint8_t>& out, std::size_t offset, const std::vector<double>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) put(out, offset + 8 * i, v[i]);
}

void get_vector(std::span<const std::uint8_t> in, std::size_t offset, std::size_t n,
                std::vector<double>& v) {
  v.resize(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = get<double>(in, offset + 8 * i);
}

std::size_t vectors_of(std::uint16_t flags) noexcept {
  return 1 + ((flags & kHasVelocity) ? 1 : 0) + ((flags & kHasAcceleration) ? 1 : 0);
}

}  // namespace

const char* to_string(ArmState state) noexcept {
  switch (state) {
    case ArmState::kDisabled:
      return "disabled";
    case ArmState::kHolding:
      return "holding";
    case ArmState::kMoving:
      return "moving";
    case ArmState::kTracking:
      return "tracking";
    case ArmState::kStopping:
      return "stopping";
    case ArmState::kDisabling:
      return "disabling";
    case ArmState::kFaulted:
      return "faulted";
    case ArmState::kStopped:
      return "stopped";
    case ArmState::kStreaming:
      return "streaming";
    case ArmState::kTeach:
      return "teach";
  }
  return "unknown";
}

std::size_t setpoint_bytes(std::size_t dof, std::uint16_t flags) noexcept {
  return kSetpointHeaderBytes + 8 * dof * vectors_of(flags);
}

std::size_t state_bytes(std::size_t dof, std::size_t reason_bytes) noexcept {
  return kStateHeaderBytes + 32 * dof + reason_bytes;
}

void encode(const Setpoint& s, std::vector<std::uint8_t>& out) {
  const bool end = s.kind == SetpointKind::kEnd;
  const std::size_t n = end ? 0 : s.q.size();
  if (!end && (n == 0 || n > kMaxStreamJoints))
    throw std::invalid_argument(
        fmt::format("a setpoint has {} joints; 1 to {} are allowed", n, kMaxStreamJoints));
  if (!end && !s.dq.empty() && s.dq.size() != n)
    throw std::invalid_argument(fmt::format("dq has {} values for {} joints", s.dq.size(), n));
  if (!end && !s.ddq.empty() && s.ddq.size() != n)
    throw std::invalid_argument(fmt::format("ddq has {} values for {} joints", s.ddq.size(), n));
  std::uint16_t flags = 0;
  if (!end && !s.dq.empty()) flags |= kHasVelocity;
  if (!end && !s.ddq.empty()) flags |= kHasAcceleration;
  out.assign(setpoint_bytes(n, flags), 0);
  put(out, 0, kSetpointMagic);
  put(out, 4, kStreamVersion);
  put(out, 6, static_cast<std::uint16_t>(s.kind));
  put(out, 8, s.sequence);
  put(out, 16, s.client_time_ns);
  put(out, 24, static_cast<std::uint16_t>(n));
  put(out, 26, flags);
  put(out, 28, std::uint32_t{0});
  if (end) return;
  put_vector(out, kSetpointHeaderBytes, s.q);
  std::size_t offset = kSetpointHeaderBytes + 8 * n;
  if (flags & kHasVelocity) {
    put_vector(out, offset, s.dq);
    offset += 8 * n;
  }
  if (flags & kHasAcceleration) put_vector(out, offset, s.ddq);
}

void encode(const StateMessage& s, std::vector<std::uint8_t>& out) {
  const std::size_t n = s.q.size();
  if (n > kMaxStreamJoints || s.dq.size() != n || s.tau.size() != n || s.qd.size() != n)
    throw std::invalid_argument(
        fmt::format("a state message has q, dq, tau, qd of {}, {}, {}, {} "
                    "values (equal, at most {})",
                    n, s.dq.size(), s.tau.size(), s.qd.size(), kMaxStreamJoints));
  // A longer reason is cut, at a UTF-8 character boundary.
  std::size_t reason_bytes = std::min(s.reason.size(), kMaxReasonBytes);
  while (reason_bytes > 0 && reason_bytes < s.reason.size() &&
         (static_cast<unsigned char>(s.reason[reason_bytes]) & 0xC0) == 0x80)
    --reason_bytes;
  out.assign(state_bytes(n, reason_bytes), 0);
  put(out, 0, kStateMagic);
  put(out, 4, kStreamVersion);
  put(out, 6, static_cast<std::uint8_t>(s.status));
  put(out, 7, static_cast<std::uint8_t>(s.state));
  put(out, 8, s.applied_sequence);
  put(out, 16, s.tick);
  put(out, 24, s.loop_time_s);
  put(out, 32, s.fault_cause);
  put(out, 34, s.fault_joint);
  put(out, 36, static_cast<std::uint16_t>(n));
  put(out, 38, static_cast<std::uint16_t>(reason_bytes));
  put_vector(out, kStateHeaderBytes, s.q);
  put_vector(out, kStateHeaderBytes + 8 * n, s.dq);
  put_vector(out, kStateHeaderBytes + 16 * n, s.tau);
  put_vector(out, kStateHeaderBytes + 24 * n, s.qd);
  std::memcpy(out.data() + kStateHeaderBytes + 32 * n, s.reason.data(), reason_bytes);
}

std::string decode(std::span<const std::uint8_t> in, Setpoint& out) {
  if (in.size() < kSetpointHeaderBytes)
    return fmt::format("{} bytes: shorter than the {}-byte setpoint header", in.size(),
                       kSetpointHeaderBytes);
  if (const auto magic = get<std::uint32_t>(in, 0); magic != kSetpointMagic)
    return fmt::format("magic 0x{:08x} is not 0x{:08x} ('CTSP')", magic, kSetpointMagic);
  if (const auto version = get<std::uint16_t>(in, 4); version != kStreamVersion)
    return fmt::format("version {} is not {} (the only version this daemon speaks)", version,
                       kStreamVersion);
  const auto kind = get<std::uint16_t>(in, 6);
  if (kind != static_cast<std::uint16_t>(SetpointKind::kSetpoint) &&
      kind != static_cast<std::uint16_t>(SetpointKind::kEnd))
    return fmt::format("kind {} is neither 1 (setpoint) nor 2 (end)", kind);
  out.kind = static_cast<SetpointKind>(kind);
  out.sequence = get<std::uint64_t>(in, 8);
  out.client_time_ns = get<std::int64_t>(in, 16);
  const std::size_t n = get<std::uint16_t>(in, 24);
  const auto flags = get<std::uint16_t>(in, 26);
  if ((flags & ~(kHasVelocity | kHasAcceleration)) != 0)
    return fmt::format("flags 0x{:04x} set bits other than 0x1 (dq) and 0x2 (ddq)", flags);
  if (get<std::uint32_t>(in, 28) != 0) return "the reserved field (bytes 28-31) is not 0";
  if (out.kind == SetpointKind::kEnd) {
    if (n != 0 || flags != 0 || in.size() != kSetpointHeaderBytes)
      return "an end message is the 32-byte header alone, with 0 joints and no flags";
    out.q.clear();
    out.dq.clear();
    out.ddq.clear();
    return {};
  }
  if (n == 0 || n > kMaxStreamJoints)
    return fmt::format("{} joints; 1 to {} are allowed", n, kMaxStreamJoints);
  if (in.size() != setpoint_bytes(n, flags))
    return fmt::format("{} bytes for {} joints with flags 0x{:x}: {} expected", in.size(), n, flags,
                       setpoint_bytes(n, flags));
  get_vector(in, kSetpointHeaderBytes, n, out.q);
  std::size_t offset = kSetpointHeaderBytes + 8 * n;
  out.dq.clear();
  out.ddq.clear();
  if (flags & kHasVelocity) {
    get_vector(in, offset, n, out.dq);
    offset += 8 * n;
  }
  if (flags & kHasAcceleration) get_vector(in, offset, n, out.ddq);
  return {};
}

std::string decode(std::span<const std::uint8_t> in, StateMessage& out) {
  if (in.size() < kStateHeaderBytes)
    return fmt::format("{} bytes: shorter than the {}-byte state header", in.size(),
                       kStateHeaderBytes);
  if (const auto magic = get<std::uint32_t>(in, 0); magic != kStateMagic)
    return fmt::format("magic 0x{:08x} is not 0x{:08x} ('CTST')", magic, kStateMagic);
  if (const auto version = get<std::uint16_t>(in, 4); version != kStreamVersion)
    return fmt::format("version {} is not {}", version, kStreamVersion);
  const auto status = get<std::uint8_t>(in, 6);
  if (status > static_cast<std::uint8_t>(StreamStatus::kWaiting))
    return fmt::format("stream status {} is not 0, 1 or 2", status);
  const auto state = get<std::uint8_t>(in, 7);
  if (state > static_cast<std::uint8_t>(ArmState::kTeach))
    return fmt::format("arm state {} is not 0 to 9", state);
  const std::size_t n = get<std::uint16_t>(in, 36);
  const std::size_t reason_bytes = get<std::uint16_t>(in, 38);
  if (n > kMaxStreamJoints) return fmt::format("{} joints; at most {}", n, kMaxStreamJoints);
  if (reason_bytes > kMaxReasonBytes)
    return fmt::format("a reason of {} bytes; at most {}", reason_bytes, kMaxReasonBytes);
  if (in.size() != state_bytes(n, reason_bytes))
    return fmt::format("{} bytes for {} joints and a {}-byte reason: {} expected", in.size(), n,
                       reason_bytes, state_bytes(n, reason_bytes));
  out.status = static_cast<StreamStatus>(status);
  out.state = static_cast<ArmState>(state);
  out.applied_sequence = get<std::uint64_t>(in, 8);
  out.tick = get<std::uint64_t>(in, 16);
  out.loop_time_s = get<double>(in, 24);
  out.fault_cause = get<std::uint16_t>(in, 32);
  out.fault_joint = get<std::int16_t>(in, 34);
  get_vector(in, kStateHeaderBytes, n, out.q);
  get_vector(in, kStateHeaderBytes + 8 * n, n, out.dq);
  get_vector(in, kStateHeaderBytes + 16 * n, n, out.tau);
  get_vector(in, kStateHeaderBytes + 24 * n, n, out.qd);
  out.reason.assign(reinterpret_cast<const char*>(in.data()) + kStateHeaderBytes + 32 * n,
                    reason_bytes);
  return {};
}

}  // namespace ctracc::client
