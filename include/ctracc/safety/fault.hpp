#pragma once
// What a latched fault records: its cause, the joint, the value that crossed the limit.

#include <cstddef>
#include <cstdint>
#include <string>

namespace ctracc::safety {

enum class FaultCause : std::uint8_t {
  kNone = 0,
  kNonFinite,        ///< a non-finite position, velocity, reference or commanded torque
  kPositionLimit,    ///< q outside [lower, upper]
  kVelocityLimit,    ///< |q̇| above the limit
  kTrackingError,    ///< |qd − q| above the limit
  kStaleFeedback,    ///< no fresh feedback of a joint for more than the allowed ticks
  kOverrunStreak,    ///< too many consecutive deadline overruns
  kDriveFault,       ///< the drive reported a fault (EMCY, statusword, MIT error)
  kBusError,         ///< the bus failed for too many consecutive ticks
  kControllerError,  ///< the control law refused its inputs or produced a non-finite torque
  kEmergencyStop,    ///< requested by an operator (ctraccctl estop)
};

/// The number of FaultCause values (kEmergencyStop is the last): the size of per-cause tables.
inline constexpr std::size_t kFaultCauseCount =
    static_cast<std::size_t>(FaultCause::kEmergencyStop) + 1;

/// "none", "non-finite value", "position limit", ...
const char* to_string(FaultCause cause) noexcept;

enum class FaultReaction : std::uint8_t {
  kZeroTorque,  ///< τ = 0 on every joint
  kDamping,     ///< τ = −d q̇ per joint, within the effort limits: brakes a moving arm
};

const char* to_string(FaultReaction reaction) noexcept;

/// How `disable` and a stop leave power once the arm is at rest (safety.disable_action).
enum class DisableAction : std::uint8_t {
  kBrake,       ///< the drives leave operation and their holding brakes hold (after brake_delay_s)
  kZeroTorque,  ///< zero torque at once (an arm that cannot fall)
  kRamp,        ///< the holding torque ramped to zero over loop.stop_ramp_s
};

/// "brake", "zero_torque", "ramp".
const char* to_string(DisableAction action) noexcept;

/// The first fault since the last reset (later ones are only counted).
struct FaultRecord {
  FaultCause cause = FaultCause::kNone;
  int joint = -1;          ///< 0-based; −1 when not joint-specific
  double value = 0.0;      ///< the offending value (rad, rad/s, ticks, ...)
  double limit = 0.0;      ///< the limit it crossed
  std::uint32_t code = 0;  ///< drive fault code, controller status, bus status
  std::uint64_t tick = 0;  ///< tick index at which it latched
  double time_s = 0.0;     ///< loop time at which it latched
};

/// One line for people: "tracking error limit (joint 2, value 0.1, limit 0.1, t = 2.034 s)";
/// the joint is left out for faults that belong to no joint (an estop, a bus error); "none".
/// Allocates: not for the tick.
std::string describe(const FaultRecord& fault);

}  // namespace ctracc::safety
