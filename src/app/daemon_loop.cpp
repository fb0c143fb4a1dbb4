#include "ctracc/app/daemon_loop.hpp"

#include "ctracc/rt/monotonic_clock.hpp"

namespace ctracc::app {

DaemonLoop::DaemonLoop(ControlCycle& cycle, hal::JointBus& bus, rt::LoopStatistics& statistics,
                       LoopSnapshot& snapshot, Options options)
    : cycle_(cycle),
      bus_(bus),
      statistics_(statistics),
      snapshot_(snapshot),
      options_(options),
      machine_(DaemonStateMachineOptions{options.stop_ramp_s}) {}

void DaemonLoop::begin(std::int64_t first_deadline_ns) noexcept {
  first_deadline_ns_ = first_deadline_ns;
  // The feedback read at start-up may be older than the staleness limit by the time the loop
  // runs (drive start-up, thread creation): ages count from the loop's first deadline.
  cycle_.guard().set_staleness_origin(first_deadline_ns);
}

void DaemonLoop::apply(LoopChanges& changes, double loop_t) noexcept {
  if (changes.controller != nullptr) {
    // Θ is copied out of the running controller before it is replaced; the daemon releases the
    // old one only after done() below.
    if (changes.adopt_theta)
      changes.theta_adopted = changes.controller->adopt_adaptation(cycle_.controller());
    cycle_.set_controller(*changes.controller);
  }
  if (changes.limits != nullptr) cycle_.guard().set_limits(*changes.limits);
  if (changes.motion != nullptr && machine_.on(DaemonEvent::kEnable, loop_t)) {
    cycle_.set_reference(*changes.motion);
    motion_ = changes.motion;
    motion_start_s_ = loop_t;
    changes.motion_started = true;
  }
  changes.state_after = machine_.state();
}

void DaemonLoop::take_commands(const rt::TickTiming& timing, double loop_t) noexcept {
  const std::uint32_t commands = commands_.exchange(0);
  if (commands == 0) return;
  safety::Guard& guard = cycle_.guard();
  if (commands & kCommandEstop) guard.emergency_stop(tick_, loop_t);
  if ((commands & kCommandReset) && machine_.accepts(DaemonEvent::kReset)) {
    // Drives that fault by themselves (CiA 402) are brought back too; the guard latches again
    // if one does not come back.
    bus_.request_fault_reset();
    guard.reset();
    guard.set_staleness_origin(timing.wake_ns);
    machine_.on(DaemonEvent::kReset, loop_t);
  }
  if (commands & kCommandDisable) machine_.on(DaemonEvent::kDisable, loop_t);
  if (commands & kCommandStop) machine_.on(DaemonEvent::kStop, loop_t);
  if (commands & kCommandStopNow) machine_.on(DaemonEvent::kStopNow, loop_t);
}

bool DaemonLoop::tick(const rt::TickTiming& timing) noexcept {
  const std::int64_t start_ns = rt::monotonic_now_ns();
  const double loop_t = static_cast<double>(timing.deadline_ns - first_deadline_ns_) * 1e-9;

  if (LoopChanges* changes = hand_over_.take()) {
    apply(*changes, loop_t);
    hand_over_.done(changes);
  }
  take_commands(timing, loop_t);
  if (cycle_.guard().faulted()) machine_.on(DaemonEvent::kFault, loop_t);
  machine_.advance(loop_t);

  CycleCommand command;
  command.reference_time_s = loop_t - motion_start_s_;
  command.log_time_s = loop_t;
  command.dt_s = options_.period_s * static_cast<double>(1 + timing.missed_periods);
  command.now_ns = timing.wake_ns;
  command.tick = tick_;
  command.overrun = timing.missed_periods > 0;
  command.torque_scale = machine_.torque_scale(loop_t);
  const CycleResult result = cycle_.run(command);

  if (!result.guard_ok) machine_.on(DaemonEvent::kFault, loop_t);
  if (motion_ != nullptr && machine_.state() == DaemonState::kApproach &&
      motion_->tracking(command.reference_time_s)) {
    machine_.on(DaemonEvent::kApproachDone, loop_t);
  }
  if (motion_ != nullptr && machine_.state() == DaemonState::kTracking &&
      options_.daemon_duration_s > 0.0 &&
      motion_->tracking_time_s(command.reference_time_s) >= options_.daemon_duration_s) {
    machine_.on(DaemonEvent::kDurationDone, loop_t);
  }
  machine_.advance(loop_t);

  publish(timing, loop_t, start_ns);
  ++tick_;
  return !machine_.finished();
}

void DaemonLoop::publish(const rt::TickTiming& timing, double loop_t,
                         std::int64_t start_ns) noexcept {
  // Compute time on the real clock, from the tick's start (the timer's clock may be simulated).
  const std::int64_t done_ns = rt::monotonic_now_ns();
  statistics_.record_tick(timing.wake_latency_ns, done_ns - start_ns, timing.missed_periods,
                          timing.overrun_streak);
  const safety::Guard& guard = cycle_.guard();
  snapshot_.publish(machine_.state(), machine_.exit_pending(), tick_, loop_t, cycle_.state().q,
                    cycle_.state().dq, cycle_.qd(), cycle_.tau_applied(), cycle_.controller().rho(),
                    guard.faulted() ? guard.fault() : safety::FaultRecord{});
}

}  // namespace ctracc::app
