#include "ctracc/app/daemon_state_machine.hpp"

#include <algorithm>

namespace ctracc::app {

const char* to_string(DaemonState state) noexcept {
  switch (state) {
    case DaemonState::kDisabled:
      return "disabled";
    case DaemonState::kHolding:
      return "holding";
    case DaemonState::kMoving:
      return "moving";
    case DaemonState::kTracking:
      return "tracking";
    case DaemonState::kStopping:
      return "stopping";
    case DaemonState::kDisabling:
      return "disabling";
    case DaemonState::kFaulted:
      return "faulted";
    case DaemonState::kStopped:
      return "stopped";
    case DaemonState::kStreaming:
      return "streaming";
    case DaemonState::kTeach:
      return "teach";
  }
  return "unknown";
}

const char* to_string(DaemonEvent event) noexcept {
  switch (event) {
    case DaemonEvent::kEnable:
      return "enable";
    case DaemonEvent::kMove:
      return "move";
    case DaemonEvent::kTrack:
      return "track";
    case DaemonEvent::kHold:
      return "hold";
    case DaemonEvent::kArrived:
      return "arrived";
    case DaemonEvent::kApproachDone:
      return "approach done";
    case DaemonEvent::kTrajectoryDone:
      return "trajectory done";
    case DaemonEvent::kAtRest:
      return "at rest";
    case DaemonEvent::kPowerOff:
      return "power off";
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
    case DaemonEvent::kStream:
      return "stream";
    case DaemonEvent::kTeach:
      return "teach";
  }
  return "unknown";
}

DaemonStateMachine::DaemonStateMachine(Options options) noexcept : options_(options) {}

DaemonStateMachine::Next DaemonStateMachine::next(DaemonEvent event) const noexcept {
  using S = DaemonState;
  using E = DaemonEvent;
  using P = Pending;
  const Next same{state_, pending_, false, false};
  const auto go = [](S s, P p, bool restart = false) { return Next{s, p, restart, true}; };
  if (state_ == S::kStopped) return same;  // terminal
  // Whatever the state: a second stop request, or the stop's bound, ends the loop now; a latched
  // fault takes over from anything (a pending exit is kept and its bound starts; a pending
  // disable is moot: the reaction runs until reset).
  if (event == E::kStopNow) return go(S::kStopped, P::kNone);
  if (event == E::kFault) {
    if (state_ == S::kFaulted) return same;
    const bool exit = pending_ == P::kExit;
    return go(S::kFaulted, exit ? P::kExit : P::kNone, exit);
  }
  switch (state_) {
    case S::kDisabled:
      if (event == E::kEnable) return go(S::kHolding, P::kNone);
      if (event == E::kStop) return go(S::kStopped, P::kNone);  // nothing moves, nothing to leave
      return same;
    case S::kHolding:
      if (event == E::kMove || event == E::kTrack) return go(S::kMoving, P::kNone);
      if (event == E::kStream) return go(S::kStreaming, P::kNone);
      if (event == E::kTeach) return go(S::kTeach, P::kNone, true);  // the blend's clock
      if (event == E::kHold) return go(S::kHolding, P::kNone);       // already: nothing to do
      if (event == E::kDisable) return go(S::kDisabling, P::kDisable, true);
      if (event == E::kStop) return go(S::kDisabling, P::kExit, true);
      return same;
    case S::kMoving:
    case S::kTracking:
    case S::kStreaming:
      // A new move continues from where the reference is (no jump); a trajectory needs an
      // approach planned from rest: hold first.
      if (event == E::kMove) return go(S::kMoving, P::kNone);
      if (event == E::kHold) return go(S::kStopping, P::kNone);
      if (event == E::kDisable) return go(S::kStopping, P::kDisable);
      if (event == E::kStop) return go(S::kStopping, P::kExit);
      if (state_ == S::kMoving && event == E::kArrived) return go(S::kHolding, P::kNone);
      if (state_ == S::kMoving && event == E::kApproachDone) return go(S::kTracking, P::kNone);
      if (state_ == S::kTracking && event == E::kTrajectoryDone) return go(S::kHolding, P::kNone);
      return same;
    case S::kTeach:
      // The arm is where the hand left it, maybe moving: a hold, a disable or a stop bring it
      // to rest from its measured state, a move starts from there. A trajectory or a stream
      // starts from holding only.
      if (event == E::kMove) return go(S::kMoving, P::kNone);
      if (event == E::kHold) return go(S::kStopping, P::kNone);
      if (event == E::kDisable) return go(S::kStopping, P::kDisable);
      if (event == E::kStop) return go(S::kStopping, P::kExit);
      return same;
    case S::kStopping:
      if (pending_ == P::kNone && event == E::kMove) return go(S::kMoving, P::kNone);
      if (pending_ == P::kNone && event == E::kHold) return go(S::kStopping, P::kNone);
      if (pending_ == P::kNone && event == E::kDisable) return go(S::kStopping, P::kDisable);
      if (pending_ != P::kExit && event == E::kStop) return go(S::kStopping, P::kExit);
      if (event == E::kAtRest) {
        if (pending_ == P::kNone) return go(S::kHolding, P::kNone);
        return go(S::kDisabling, pending_, true);
      }
      return same;
    case S::kDisabling:
      // A stop during a disable: the same disabling goes on, and ends the loop.
      if (pending_ != P::kExit && event == E::kStop) return go(S::kDisabling, P::kExit);
      if (event == E::kPowerOff)
        return go(pending_ == P::kExit ? S::kStopped : S::kDisabled, P::kNone);
      return same;
    case S::kFaulted:
      // A stop while faulted: the reaction runs on for at most stop_ramp_s, then the loop ends.
      if (event == E::kStop && pending_ != P::kExit) return go(S::kFaulted, P::kExit, true);
      // A reset while a stop is under way would start nothing: the stop goes on.
      if (event == E::kReset && pending_ != P::kExit) return go(S::kDisabled, P::kNone);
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
  pending_ = n.pending;
  if (n.restart_clock) since_s_ = now_s;
  advance(now_s);  // a disabling of zero length, or a zero bound, ends at once
  return true;
}

double DaemonStateMachine::disabling_s() const noexcept {
  switch (options_.disable_action) {
    case DisableAction::kBrake:
      return options_.brake_delay_s;
    case DisableAction::kZeroTorque:
      return 0.0;
    case DisableAction::kRamp:
      return options_.stop_ramp_s;
  }
  return 0.0;
}

void DaemonStateMachine::advance(double now_s) noexcept {
  if (state_ == DaemonState::kDisabling && now_s - since_s_ >= disabling_s()) {
    state_ = pending_ == Pending::kExit ? DaemonState::kStopped : DaemonState::kDisabled;
    pending_ = Pending::kNone;
  } else if (state_ == DaemonState::kFaulted && pending_ == Pending::kExit &&
             now_s - since_s_ >= options_.stop_ramp_s) {
    state_ = DaemonState::kStopped;
    pending_ = Pending::kNone;
  }
}

TorqueMode DaemonStateMachine::torque_mode() const noexcept {
  switch (state_) {
    case DaemonState::kHolding:
    case DaemonState::kMoving:
    case DaemonState::kTracking:
    case DaemonState::kStreaming:
    case DaemonState::kStopping:
      return TorqueMode::kControl;
    case DaemonState::kDisabling:
      return options_.disable_action == DisableAction::kRamp ? TorqueMode::kRamp
                                                             : TorqueMode::kControl;
    case DaemonState::kFaulted:
      return TorqueMode::kFaultReaction;
    case DaemonState::kTeach:
      return TorqueMode::kTeach;
    case DaemonState::kDisabled:
    case DaemonState::kStopped:
      return TorqueMode::kZero;
  }
  return TorqueMode::kZero;
}

double DaemonStateMachine::torque_scale(double now_s) const noexcept {
  switch (torque_mode()) {
    case TorqueMode::kControl:
    case TorqueMode::kTeach:  // the law's share is 1 - teach_weight()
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

double DaemonStateMachine::teach_weight(double now_s) const noexcept {
  if (state_ != DaemonState::kTeach) return 0.0;
  if (!(options_.teach_blend_s > 0.0)) return 1.0;
  return std::clamp((now_s - since_s_) / options_.teach_blend_s, 0.0, 1.0);
}

bool DaemonStateMachine::brake_requested() const noexcept {
  return state_ == DaemonState::kDisabling && options_.disable_action == DisableAction::kBrake;
}

}  // namespace ctracc::app
