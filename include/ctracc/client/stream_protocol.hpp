#pragma once
// The setpoint stream's wire format, version 1 (docs/STREAMING.md has the byte layout): one
// datagram of a Unix SOCK_SEQPACKET socket per message, every field little-endian, doubles as
// IEEE 754 binary64. The daemon and the C++ client library both encode and decode through this
// file, so that what one writes the other reads; the Python client follows docs/STREAMING.md and
// is tested against the same literal bytes.
//
// No Eigen and nothing else of ctracc: an application links this and stream_client only.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ctracc::client {

inline constexpr std::uint32_t kSetpointMagic = 0x50535443;  // bytes "CTSP"
inline constexpr std::uint32_t kStateMagic = 0x54535443;     // bytes "CTST"
inline constexpr std::uint16_t kStreamVersion = 1;
/// The most joints one message carries (a header field is 16 bits; 64 keeps a message small).
inline constexpr std::size_t kMaxStreamJoints = 64;
inline constexpr std::size_t kSetpointHeaderBytes = 32;
inline constexpr std::size_t kStateHeaderBytes = 40;
/// The longest reason text a state message carries, bytes.
inline constexpr std::size_t kMaxReasonBytes = 240;

/// What a client sends.
enum class SetpointKind : std::uint16_t {
  kSetpoint = 1,  ///< a sample of the motion
  kEnd = 2,       ///< the client ends its stream: the arm decelerates to hold
};

/// Flags of a setpoint: which optional vectors follow q.
inline constexpr std::uint16_t kHasVelocity = 1U << 0;
inline constexpr std::uint16_t kHasAcceleration = 1U << 1;

struct Setpoint {
  SetpointKind kind = SetpointKind::kSetpoint;
  /// Strictly increasing within a stream (any start, not 0).
  std::uint64_t sequence = 0;
  /// The client's clock, ns; strictly increasing within a stream. The daemon interpolates over
  /// the differences, so any monotonic clock will do (CLOCK_MONOTONIC is the natural one).
  std::int64_t client_time_ns = 0;
  std::vector<double> q;    ///< rad (m for prismatic joints), one per joint
  std::vector<double> dq;   ///< empty, or rad/s per joint
  std::vector<double> ddq;  ///< empty, or rad/s² per joint
};

/// What the daemon's stream reports in a state message.
enum class StreamStatus : std::uint8_t {
  kActive = 0,   ///< the setpoint was taken; the stream goes on
  kRefused = 1,  ///< the stream is refused or ended; `reason` says why; then it closes
  kWaiting = 2,  ///< connected, no stream yet: the first message of every connection
};

/// The daemon's states, with the numbers the state message carries (as ctraccctl prints them).
enum class ArmState : std::uint8_t {
  kDisabled = 0,
  kHolding = 1,
  kMoving = 2,
  kTracking = 3,
  kStopping = 4,
  kDisabling = 5,
  kFaulted = 6,
  kStopped = 7,
  kStreaming = 8,
  kTeach = 9,
};
const char* to_string(ArmState state) noexcept;

struct StateMessage {
  StreamStatus status = StreamStatus::kActive;
  ArmState state = ArmState::kDisabled;
  /// The last setpoint sequence the loop has applied (0 before the first).
  std::uint64_t applied_sequence = 0;
  std::uint64_t tick = 0;          ///< the loop tick these values come from
  double loop_time_s = 0.0;        ///< that tick's loop time, s
  std::uint16_t fault_cause = 0;   ///< 0 = none (the numbers of docs/OPERATIONS.md, "Faults")
  std::int16_t fault_joint = -1;   ///< 0-based, -1 = not one joint
  std::vector<double> q, dq, tau;  ///< measured position, velocity; applied torque (N·m / N)
  /// The reference the law tracks at that tick, rad: a stream's first setpoint starts here
  /// (q differs from it by the tracking error, under gravity a fraction of a mrad).
  std::vector<double> qd;
  std::string reason;  ///< why, when status is kRefused (UTF-8, at most 240 bytes)
};

/// Bytes of a setpoint message with `dof` joints and these flags.
std::size_t setpoint_bytes(std::size_t dof, std::uint16_t flags) noexcept;
/// Bytes of a state message with `dof` joints and a reason of `reason_bytes`.
std::size_t state_bytes(std::size_t dof, std::size_t reason_bytes) noexcept;

/// Encodes into `out` (resized). Throws std::invalid_argument for a setpoint that cannot be
/// sent: no joints, more than kMaxStreamJoints, dq or ddq neither empty nor of q's size.
void encode(const Setpoint& setpoint, std::vector<std::uint8_t>& out);
void encode(const StateMessage& state, std::vector<std::uint8_t>& out);

/// Decodes one whole datagram. Returns an empty string on success, else the reason it is not a
/// valid message ("8 bytes: shorter than the 32-byte header", "magic 0x... is not 'CTSP'", ...).
/// Never throws on any input; the vectors are resized (allocation: not for the loop thread).
std::string decode(std::span<const std::uint8_t> bytes, Setpoint& out);
std::string decode(std::span<const std::uint8_t> bytes, StateMessage& out);

}  // namespace ctracc::client
