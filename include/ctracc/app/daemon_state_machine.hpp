#pragma once
// The daemon's states and every transition between them, in one pure type (no clock, no I/O):
// the loop feeds it events and the loop time, and reads back what to do with the torque and
// whether to exit. docs/OPERATIONS.md ("States") has the table; tests/app check every state
// against every event.

#include <cstdint>

namespace ctracc::app {

enum class DaemonState : std::uint8_t {
  kDisabled,  ///< zero torque, the controller not run
  kApproach,  ///< the smooth move to the trajectory's start
  kTracking,  ///< the trajectory
  kFaulted,   ///< a fault is latched: the guard's reaction until reset
  kStopping,  ///< the controller's torque ramped to zero (disable, stop)
  kStopped    ///< the loop has ended (terminal)
};
const char* to_string(DaemonState state) noexcept;

enum class DaemonEvent : std::uint8_t {
  kEnable,        ///< a motion was handed to the loop (ctraccctl enable, run.enable_on_start)
  kApproachDone,  ///< the approach move reached the trajectory's start
  kDurationDone,  ///< tracked for run.daemon_duration_s
  kDisable,       ///< ctraccctl disable: ramp down, stay running
  kStop,          ///< SIGTERM/SIGINT, Daemon::stop(): ramp down (or react to the fault), exit
  kStopNow,       ///< a second SIGTERM/SIGINT, or the stop's time bound passed: exit at once
  kFault,         ///< the guard has a latched fault (an estop included)
  kReset,         ///< ctraccctl reset, the guard's latch cleared
};
const char* to_string(DaemonEvent event) noexcept;
inline constexpr int kDaemonEventCount = 8;
inline constexpr int kDaemonStateCount = 6;

/// What the tick does with the torque.
enum class TorqueMode : std::uint8_t {
  kZero,           ///< the controller is not run; τ = 0 (disabled, stopped)
  kControl,        ///< the controller's torque (approach, tracking)
  kRamp,           ///< the controller's torque times ramp_scale() (stopping)
  kFaultReaction,  ///< the guard's reaction (faulted)
};

struct DaemonStateMachineOptions {
  /// Length of the torque ramp to zero on disable and stop, s (loop.stop_ramp_s). It also
  /// bounds how long the fault reaction runs once a stop is requested while faulted, so that a
  /// stop always ends within 2 stop_ramp_s (ramp, then a fault that latched during it).
  double stop_ramp_s = 0.5;
};

class DaemonStateMachine {
 public:
  using Options = DaemonStateMachineOptions;
  explicit DaemonStateMachine(Options options = {}) noexcept;

  /// rt-safe: applies `event` at loop time `now_s`. Returns true when it was accepted (changed
  /// the state or the pending exit), false when the state ignores or refuses it.
  bool on(DaemonEvent event, double now_s) noexcept;
  /// rt-safe: the transitions that time drives at `now_s`: the ramp's end, the fault reaction's
  /// bound once a stop is pending.
  void advance(double now_s) noexcept;

  DaemonState state() const noexcept { return state_; }
  /// A stop is under way: the loop ends once the ramp or the bounded fault reaction is over.
  bool exit_pending() const noexcept { return exit_pending_; }
  bool finished() const noexcept { return state_ == DaemonState::kStopped; }
  /// Whether `event` would be accepted now (for replies: "cannot enable while tracking").
  bool accepts(DaemonEvent event) const noexcept;

  TorqueMode torque_mode() const noexcept;
  /// The factor on the controller's torque at `now_s`: 1 under control, 1 → 0 linearly over
  /// stop_ramp_s while stopping, 0 otherwise.
  double torque_scale(double now_s) const noexcept;
  /// Loop time at which the exit is due once a stop is pending (the ramp's end, or the end of
  /// the fault reaction's bound); 0 while none is pending.
  double exit_due_s() const noexcept;

 private:
  // The transition function itself: no side effect, so that accepts() and on() share it.
  struct Next {
    DaemonState state;
    bool exit_pending;
    bool restart_clock;  // the state's time origin is `now` (a ramp or a fault reaction starts)
    bool accepted;
  };
  Next next(DaemonEvent event) const noexcept;

  Options options_;
  DaemonState state_ = DaemonState::kDisabled;
  bool exit_pending_ = false;
  double since_s_ = 0.0;  // loop time at which the ramp, or the fault reaction's bound, began
};

}  // namespace ctracc::app
