#pragma once
// The daemon's states and every transition between them, in one pure type (no clock, no I/O):
// the loop feeds it events and the loop time, and reads back what to do with the torque and the
// reference, and whether to exit. docs/OPERATIONS.md ("States") has the table; tests/app check
// every state against every event.
//
// The arm is never left to fall by a command: `disable` and a stop first bring the reference to
// rest (stopping), then leave power the configured way (disabling: zero torque at once, the
// torque ramped down over stop_ramp_s, or the drives' holding brakes), and only then is it
// disabled (or the loop ends).

#include <cstdint>

#include "ctracc/safety/fault.hpp"

namespace ctracc::app {

enum class DaemonState : std::uint8_t {
  kDisabled,   ///< drives not powered (or zero torque): the controller is not run
  kHolding,    ///< the full law holds a fixed position
  kMoving,     ///< a move to a target (or the approach to a trajectory's start)
  kTracking,   ///< a trajectory (the configured one, a file)
  kStopping,   ///< the reference is brought to rest within the limits
  kDisabling,  ///< at rest: power is left the configured way (safety.disable_action)
  kFaulted,    ///< a fault is latched: the guard's reaction until reset
  kStopped,    ///< the loop has ended (terminal)
  kStreaming,  ///< an application streams setpoints (docs/STREAMING.md)
  kTeach,      ///< hand guiding: gravity compensation, damping, soft-limit walls (no reference)
};
const char* to_string(DaemonState state) noexcept;
inline constexpr int kDaemonStateCount = 10;

enum class DaemonEvent : std::uint8_t {
  kEnable,          ///< ctraccctl enable: power on and hold where the arm is
  kMove,            ///< a move was handed to the loop (ctraccctl move)
  kTrack,           ///< a trajectory with its approach was handed to the loop (ctraccctl track)
  kHold,            ///< ctraccctl hold: decelerate and hold where the arm comes to rest
  kArrived,         ///< a move reached its target
  kApproachDone,    ///< the approach reached the trajectory's start
  kTrajectoryDone,  ///< a finite trajectory reached its end
  kAtRest,          ///< the deceleration of a stop has ended
  kPowerOff,        ///< disabling has ended (the ramp, the brakes' delay)
  kDisable,         ///< ctraccctl disable: to rest, then leave power, stay running
  kStop,            ///< SIGTERM/SIGINT, the configured duration: as disable, then exit
  kStopNow,         ///< a second SIGTERM/SIGINT, or the stop's time bound: exit at once
  kFault,           ///< the guard has a latched fault (an estop included)
  kReset,           ///< ctraccctl reset, the guard's latch cleared
  kStream,          ///< the first setpoint of a stream was taken (from holding only)
  kTeach,           ///< ctraccctl teach: hand guiding (from holding only)
};
const char* to_string(DaemonEvent event) noexcept;
inline constexpr int kDaemonEventCount = 16;

/// What the tick does with the torque.
enum class TorqueMode : std::uint8_t {
  kZero,           ///< the controller is not run; τ = 0 (disabled, stopped)
  kControl,        ///< the controller's torque (holding, moving, tracking, stopping)
  kRamp,           ///< the controller's torque times torque_scale() (disabling with a ramp)
  kFaultReaction,  ///< the guard's reaction (faulted)
  kTeach,          ///< the teach torque, blended in from the law's over teach_blend_s (teach)
};

using safety::DisableAction;

struct DaemonStateMachineOptions {
  DisableAction disable_action = DisableAction::kBrake;
  /// The torque ramp of kRamp, s (loop.stop_ramp_s). It also bounds how long the fault reaction
  /// runs once a stop is requested while faulted.
  double stop_ramp_s = 0.5;
  /// kBrake: how long the law holds after the drives were told to brake, s, so that the brakes
  /// have closed before the torque goes (safety.brake_delay_s).
  double brake_delay_s = 0.2;
  /// kTeach: the torque goes from the law's to the teach torque linearly over this long, s
  /// (teach.blend_s), so that entering teach is no step in the torque.
  double teach_blend_s = 0.2;
};

class DaemonStateMachine {
 public:
  using Options = DaemonStateMachineOptions;
  explicit DaemonStateMachine(Options options = {}) noexcept;

  /// rt-safe: applies `event` at loop time `now_s`. Returns true when it was accepted (changed
  /// the state or what is pending), false when the state ignores or refuses it.
  bool on(DaemonEvent event, double now_s) noexcept;
  /// rt-safe: the transitions time drives at `now_s`: the end of disabling, the fault
  /// reaction's bound once a stop is pending.
  void advance(double now_s) noexcept;

  DaemonState state() const noexcept { return state_; }
  /// A stop is under way: the loop ends once the arm is at rest and power is left.
  bool exit_pending() const noexcept { return pending_ == Pending::kExit; }
  /// A disable (or a stop) is under way: power is left once the arm is at rest.
  bool disable_pending() const noexcept { return pending_ != Pending::kNone; }
  bool finished() const noexcept { return state_ == DaemonState::kStopped; }
  /// Whether `event` would be accepted now (for replies: "cannot move while disabled").
  bool accepts(DaemonEvent event) const noexcept;

  TorqueMode torque_mode() const noexcept;
  /// The factor on the controller's torque at `now_s`: 1 under control, 1 → 0 linearly over
  /// stop_ramp_s while disabling with a ramp, 0 otherwise.
  double torque_scale(double now_s) const noexcept;
  /// The teach torque's share at `now_s`: 0 → 1 linearly over teach_blend_s from the start of
  /// teach (the law's torque has the rest); 0 in every other state.
  double teach_weight(double now_s) const noexcept;
  /// rt-safe: a new teach.blend_s (a reload); a blend under way goes on with it.
  void set_teach_blend_s(double blend_s) noexcept { options_.teach_blend_s = blend_s; }
  /// While disabling: the drives should be told to leave operation (kBrake) now.
  bool brake_requested() const noexcept;
  /// Loop time at which the current state's clock started (disabling, faulted with an exit).
  double since_s() const noexcept { return since_s_; }
  /// How long disabling takes, s.
  double disabling_s() const noexcept;

 private:
  enum class Pending : std::uint8_t { kNone, kDisable, kExit };
  // The transition function itself: no side effect, so that accepts() and on() share it.
  struct Next {
    DaemonState state;
    Pending pending;
    bool restart_clock;  // the state's time origin is `now` (disabling, a bounded reaction)
    bool accepted;
  };
  Next next(DaemonEvent event) const noexcept;

  Options options_;
  DaemonState state_ = DaemonState::kDisabled;
  Pending pending_ = Pending::kNone;
  double since_s_ = 0.0;
};

}  // namespace ctracc::app
