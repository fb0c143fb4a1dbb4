#pragma once
// The setpoint stream between the stream server's thread (producer) and the loop (consumer),
// docs/STREAMING.md. The server decodes and checks each setpoint off the loop, computes its
// interval and (when the client sent none) its velocity and acceleration by backward
// differences, and pushes one fixed-size record; the loop takes the records at its next tick and
// wakes the server through an eventfd once it has published a tick that took some, so that a
// reply carries the tick that used the setpoint.

#include <Eigen/Core>
#include <bit>
#include <cstddef>
#include <cstdint>

#include "ctracc/rt/spsc_ring.hpp"
#include "ctracc/traj/reference_limits.hpp"

namespace ctracc::app {

/// What a record asks of the loop.
enum class StreamRecordKind : std::uint8_t {
  kSample = 1,   ///< a setpoint, checked by the server
  kEnd = 2,      ///< the client ended the stream (an end message, or it closed the socket)
  kRefused = 3,  ///< the server refused the stream (a bad setpoint): end it, decelerate to hold
};

/// Why the loop ended (or did not start) a stream; published with the stream's view.
enum class StreamEnd : std::uint8_t {
  kNone,           ///< active, or not started yet
  kClientEnded,    ///< an end record
  kServerRefused,  ///< a kRefused record (the server has the reason)
  kTimeout,        ///< no setpoint within the timeout: value = s since the last, limit = timeout
  kLimits,         ///< the planned interval breaks a reference limit: joint, quantity, value, limit
  kStartTooFar,    ///< the first setpoint is too far from the hold: joint, value (rad), limit
  kState,          ///< a stream starts from holding only: state = the state at that tick
  kPreempted,      ///< another command or a fault ended it: state = the state it led to
  kQueueFull,      ///< more setpoints ahead of the reference than the loop's queue holds
};

/// "none", "client ended", "refused", "timeout", "limits", "start too far", "state",
/// "preempted", "queue full".
const char* to_string(StreamEnd end) noexcept;

/// The stream as the loop publishes it.
struct StreamView {
  std::uint64_t session = 0;           ///< the connection the loop last took a record of
  std::uint64_t applied_sequence = 0;  ///< that connection's last record taken
  bool active = false;                 ///< the loop follows it (state streaming)
  StreamEnd end = StreamEnd::kNone;
  std::uint8_t end_state = 0;     ///< kState, kPreempted: a DaemonState
  std::uint8_t end_quantity = 0;  ///< kLimits: a traj::LimitBreach::Quantity
  int end_joint = -1;
  double end_value = 0.0, end_limit = 0.0, end_t_s = 0.0;
};

class StreamChannel {
 public:
  /// A record: kind, sequence (bits), interval h (s; 0 for a stream's first), session (bits),
  /// then q, dq, ddq.
  static constexpr std::size_t kHeader = 4;
  static std::size_t record_size(std::size_t dof) noexcept { return kHeader + 3 * dof; }
  static double bits(std::uint64_t v) noexcept { return std::bit_cast<double>(v); }
  static std::uint64_t bits(double v) noexcept { return std::bit_cast<std::uint64_t>(v); }

  /// Throws RtError (ring options) or std::system_error (eventfd).
  StreamChannel(std::size_t dof, std::size_t queue_records);
  ~StreamChannel();
  StreamChannel(const StreamChannel&) = delete;
  StreamChannel& operator=(const StreamChannel&) = delete;

  std::size_t dof() const noexcept { return dof_; }
  rt::SpscRing<double>& ring() noexcept { return ring_; }
  /// The eventfd the server polls (non-blocking; read it to clear).
  int notify_fd() const noexcept { return notify_fd_; }
  /// rt-safe, loop thread: one eventfd write (a non-blocking syscall; no lock, no allocation).
  void notify() noexcept;

 private:
  std::size_t dof_;
  rt::SpscRing<double> ring_;
  int notify_fd_ = -1;
};

}  // namespace ctracc::app
