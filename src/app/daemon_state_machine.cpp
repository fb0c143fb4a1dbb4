#include "ctracc/app/daemon_state_machine.hpp"

#include <algorithm>

namespace ctracc::app {

const char* to_string(DaemonState state) noexcept {
  switch (state) {
    case DaemonState::kDisabled:
      return "disabled";
    case DaemonState::kApproach:
      return "approach";
    case DaemonState::kTracking:
      return "tracking";
    case DaemonState::kFaulted:
      return "faulted";
    case DaemonState::kStopping:
      return "stopping";
    case DaemonState::kStopped:
      return "stopped";
  }
  return "unknown";
}

const char* to_string(DaemonEvent event) noexcept {
  switch (event) {
    case DaemonEvent::kEnable:
      return "enable";
    case DaemonEvent::kApproachDone:
      return "approach done";
    case DaemonEvent::kDurationDone:
      return "duration done";
    case DaemonEvent::kDisable:
      return "disable";
    case DaemonEvent::kStop:
      return "stop";
    case DaemonEvent::kStopNow:
      return "stop now";
    case DaemonEvent::kFault:
      return "fault";
    case DaemonEvent::kReset:
      return "reset";
  }
  return "unknown";
}

DaemonStateMachine::DaemonStateMachine(Options options) noexcept : options_(options) {}

DaemonStateMachine::Next DaemonStateMachine::next(DaemonEvent event) const noexcept {
  using S = DaemonState;
  using E = DaemonEvent;
  const Next same{state_, exit_pending_, false, false};
  if (state_ == S::kStopped) return same;  // terminal
  // Whatever the state: a second stop request, or the stop's bound, ends the loop now; a
  // latched fault takes over from any motion (a pending exit is kept, its bound restarts).
  if (event == E::kStopNow) return {S::kStopped, false, false, true};
  if (event == E::kFault) {
    if (state_ == S::kFaulted) return same;
    return {S::kFaulted, exit_pending_, exit_pending_, true};
  }
  switch (state_) {
    case S::kDisabled:
      if (event == E::kEnable) return {S::kApproach, false, false, true};
      if (event == E::kStop) return {S::kStopped, false, false, true};  // nothing to ramp
      return same;
    case S::kApproach:
    case S::kTracking:
      if (event == E::kApproachDone && state_ == S::kApproach)
        return {S::kTracking, false, false, true};
      if (event == E::kDisable) return {S::kStopping, false, true, true};
      if (event == E::kStop || (event == E::kDurationDone && state_ == S::kTracking))
        return {S::kStopping, true, true, true};
      return same;
    case S::kStopping:
      // A stop during a disable's ramp: the same ramp goes on, and ends the loop.
      if (event == E::kStop && !exit_pending_) return {S::kStopping, true, false, true};
      return same;
    case S::kFaulted:
      // A stop while faulted: the reaction runs on for at most stop_ramp_s, then the loop ends.
      if (event == E::kStop && !exit_pending_) return {S::kFaulted, true, true, true};
      // A reset while a stop is under way would start nothing: the stop goes on.
      if (event == E::kReset && !exit_pending_) return {S::kDisabled, false, false, true};
      return same;
    case S::kStopped:
      return same;
  }
  return same;
}

bool DaemonStateMachine::accepts(DaemonEvent event) const noexcept {
  return next(event).accepted;
}

bool DaemonStateMachine::on(DaemonEvent event, double now_s) noexcept {
  const Next n = next(event);
  if (!n.accepted) return false;
  state_ = n.state;
  exit_pending_ = n.exit_pending;
  if (n.restart_clock) since_s_ = now_s;
  advance(now_s);  // a zero-length ramp or bound ends at once
  return true;
}

void DaemonStateMachine::advance(double now_s) noexcept {
  const bool due = now_s - since_s_ >= options_.stop_ramp_s;
  if (state_ == DaemonState::kStopping && due) {
    state_ = exit_pending_ ? DaemonState::kStopped : DaemonState::kDisabled;
    exit_pending_ = false;
  } else if (state_ == DaemonState::kFaulted && exit_pending_ && due) {
    state_ = DaemonState::kStopped;
    exit_pending_ = false;
  }
}

TorqueMode DaemonStateMachine::torque_mode() const noexcept {
  switch (state_) {
    case DaemonState::kApproach:
    case DaemonState::kTracking:
      return TorqueMode::kControl;
    case DaemonState::kStopping:
      return TorqueMode::kRamp;
    case DaemonState::kFaulted:
      return TorqueMode::kFaultReaction;
    case DaemonState::kDisabled:
    case DaemonState::kStopped:
      return TorqueMode::kZero;
  }
  return TorqueMode::kZero;
}

double DaemonStateMachine::torque_scale(double now_s) const noexcept {
  switch (torque_mode()) {
    case TorqueMode::kControl:
      return 1.0;
    case TorqueMode::kRamp:
      if (!(options_.stop_ramp_s > 0.0)) return 0.0;
      return std::clamp(1.0 - (now_s - since_s_) / options_.stop_ramp_s, 0.0, 1.0);
    case TorqueMode::kZero:
    case TorqueMode::kFaultReaction:
      return 0.0;
  }
  return 0.0;
}

double DaemonStateMachine::exit_due_s() const noexcept {
  return exit_pending_ ? since_s_ + options_.stop_ramp_s : 0.0;
}

}  // namespace ctracc::app
