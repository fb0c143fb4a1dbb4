#pragma once
// The actuator side of the MIT (mini-cheetah) protocol, as ctracc-plantd plays it: enter/exit
// motor mode, set zero, the impedance command t = t_ff + kp (p_des - p) + kd (v_des - v)
// (clamped to the torque range), a reply to every frame, and the firmware's CAN timeout. The
// rotor is outside: the owner passes the actuator-side position and velocity in and reads the
// torque out.

#include <cstdint>

#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/sim/drive_frame_sink.hpp"

namespace ctracc::sim {

struct MitActuatorEmulatorOptions {
  std::uint8_t motor_id = 1;    ///< CAN-ID of the commands (1..255)
  std::uint32_t master_id = 0;  ///< CAN-ID of the replies
  std::uint8_t interface = 0;   ///< transport interface index of the replies
  hal::protocol::mit::Ranges ranges;
  double timeout_s = 0.1;  ///< no command for this long in motor mode: zero torque (0 = never)
};

struct MitActuatorCounters {
  std::uint64_t commands = 0;  ///< torque commands (not special frames)
  std::uint64_t specials = 0;
  std::uint64_t replies = 0;
  std::uint64_t malformed = 0;
  std::uint64_t timeouts = 0;
};

/// One MIT actuator. Not thread-safe; no call allocates.
class MitActuatorEmulator {
 public:
  using Options = MitActuatorEmulatorOptions;

  explicit MitActuatorEmulator(Options options);

  /// True for a frame addressed to this actuator (its CAN-ID on its interface).
  bool addressed(const hal::can::CanFrame& frame) const noexcept {
    return frame.id == options_.motor_id && frame.interface == options_.interface &&
           !frame.is_extended() && !frame.is_error() && !frame.is_remote();
  }

  /// rt-safe. Handles a frame addressed to the actuator; `position_rad` and `velocity_rad_s` are
  /// the rotor's now (actuator side, before the zero offset). Replies unless faulted.
  void on_frame(const hal::can::CanFrame& frame, std::int64_t now_ns, double position_rad,
                double velocity_rad_s, DriveFrameSink& out) noexcept;

  /// rt-safe. The CAN timeout.
  void poll(std::int64_t now_ns, DriveFrameSink& out) noexcept;

  /// rt-safe. An internal fault: motor mode off, zero torque, no more replies (the protocol has no
  /// fault message; the host sees the feedback go stale).
  void fault(DriveFrameSink& out) noexcept;

  /// Torque the actuator applies now, N·m (actuator side).
  double torque_Nm() const noexcept { return torque_Nm_; }
  bool motor_mode() const noexcept { return motor_mode_; }
  bool faulted() const noexcept { return faulted_; }
  /// Rotor position at which the reported position is 0 (moved by "set zero"), rad.
  double zero_rad() const noexcept { return zero_rad_; }
  /// Position (after the zero offset, multi-turn: the reply wraps it) and velocity the last
  /// reply was encoded from, rad and rad/s actuator side.
  double reported_position_rad() const noexcept { return reported_position_rad_; }
  double reported_velocity_rad_s() const noexcept { return reported_velocity_rad_s_; }
  const MitActuatorCounters& counters() const noexcept { return counters_; }
  const Options& options() const noexcept { return options_; }

 private:
  Options options_;
  bool motor_mode_ = false;
  bool faulted_ = false;
  double torque_Nm_ = 0.0;
  double zero_rad_ = 0.0;
  double reported_position_rad_ = 0.0, reported_velocity_rad_s_ = 0.0;
  std::int64_t last_command_ns_ = 0;
  MitActuatorCounters counters_;
};

}  // namespace ctracc::sim
