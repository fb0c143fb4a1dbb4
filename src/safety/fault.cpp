#include "ctracc/safety/fault.hpp"

#include <fmt/format.h>

namespace ctracc::safety {

const char* to_string(FaultCause cause) noexcept {
  switch (cause) {
    case FaultCause::kNone:
      return "none";
    case FaultCause::kNonFinite:
      return "non-finite value";
    case FaultCause::kPositionLimit:
      return "position limit";
    case FaultCause::kVelocityLimit:
      return "velocity limit";
    case FaultCause::kTrackingError:
      return "tracking error limit";
    case FaultCause::kStaleFeedback:
      return "stale feedback";
    case FaultCause::kOverrunStreak:
      return "overrun streak";
    case FaultCause::kDriveFault:
      return "drive fault";
    case FaultCause::kBusError:
      return "bus error";
    case FaultCause::kControllerError:
      return "controller error";
    case FaultCause::kEmergencyStop:
      return "emergency stop";
  }
  return "unknown";
}

const char* to_string(FaultReaction reaction) noexcept {
  return reaction == FaultReaction::kDamping ? "damping" : "zero_torque";
}

const char* to_string(DisableAction action) noexcept {
  switch (action) {
    case DisableAction::kBrake:
      return "brake";
    case DisableAction::kZeroTorque:
      return "zero_torque";
    case DisableAction::kRamp:
      return "ramp";
  }
  return "unknown";
}

std::string describe(const FaultRecord& f) {
  if (f.cause == FaultCause::kNone) return "none";
  const std::string joint = f.joint >= 0 ? fmt::format("joint {}, ", f.joint + 1) : std::string();
  return fmt::format("{} ({}value {:.6g}, limit {:.6g}, t = {:.3f} s)", to_string(f.cause), joint,
                     f.value, f.limit, f.time_s);
}

}  // namespace ctracc::safety
