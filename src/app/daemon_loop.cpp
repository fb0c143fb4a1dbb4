#include "ctracc/app/daemon_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "ctracc/rt/monotonic_clock.hpp"

namespace ctracc::app {

const char* to_string(MotionRefusal refusal) noexcept {
  switch (refusal) {
    case MotionRefusal::kNone:
      return "started";
    case MotionRefusal::kState:
      return "refused in this state";
    case MotionRefusal::kMoved:
      return "the arm moved since the motion was planned";
    case MotionRefusal::kLimits:
      return "the move would exceed the reference limits";
    case MotionRefusal::kNotStartedYet:
      return "not taken by the loop";
  }
  return "unknown";
}

DaemonLoop::DaemonLoop(ControlCycle& cycle, hal::JointBus& bus, rt::LoopStatistics& statistics,
                       LoopSnapshot& snapshot, Options options)
    : cycle_(cycle),
      bus_(bus),
      statistics_(statistics),
      snapshot_(snapshot),
      options_(std::move(options)),
      machine_(options_.machine),
      hold_(bus.dof()),
      stop_(bus.dof()),
      move_a_(bus.dof()),
      move_b_(bus.dof()),
      segment_a_(bus.dof()),
      segment_b_(bus.dof()) {
  const auto n = static_cast<Eigen::Index>(bus.dof());
  for (Eigen::VectorXd* v : {&now_q_, &now_dq_, &now_ddq_, &zeros_}) v->setZero(n);
  // Until enabled the reference is the measured state (the cycle does not sample it); a hold
  // at the start position stands ready.
  hold_at(cycle_.state().q, 0.0);
  update_stream_limits();
  // Disabled means unpowered where power is left through the brakes: the daemon starts with
  // the drives out of operation and their brakes closed, not holding zero torque (under
  // gravity, that is falling).
  if (options_.machine.disable_action == safety::DisableAction::kBrake)
    powered_ = !bus_.request_power(false);
}

void DaemonLoop::begin(std::int64_t first_deadline_ns) noexcept {
  first_deadline_ns_ = first_deadline_ns;
  // The feedback read at start-up may be older than the staleness limit by the time the loop
  // runs (drive start-up, thread creation): ages count from the loop's first deadline.
  cycle_.guard().set_staleness_origin(first_deadline_ns);
}

void DaemonLoop::sample_now(double loop_t) noexcept {
  if (teaching_) {
    now_q_ = cycle_.state().q;
    now_dq_ = cycle_.state().dq;
    now_ddq_.setZero();
    return;
  }
  active_->sample(loop_t - active_start_s_, now_q_, now_dq_, now_ddq_);
}

void DaemonLoop::use(const traj::Reference& reference, double loop_t) noexcept {
  active_ = &reference;
  active_start_s_ = loop_t;
  cycle_.set_reference(reference);
}

void DaemonLoop::hold_at(const Eigen::VectorXd& q, double loop_t) noexcept {
  // A rest quintic from q to q: it stands at q from its start on.
  traj::RestQuinticLimits& l = options_.stop_limits;
  hold_.plan_to(q, zeros_, zeros_, q, l);
  trajectory_ = nullptr;
  use(hold_, loop_t);
}

void DaemonLoop::on_event(DaemonEvent event, double loop_t) noexcept {
  const DaemonState before = machine_.state();
  if (!machine_.on(event, loop_t)) return;
  const DaemonState after = machine_.state();
  if (after == DaemonState::kStopping && before != DaemonState::kStopping) {
    // To rest from wherever the reference is now, within the stop limits.
    sample_now(loop_t);
    stop_.plan_stop(now_q_, now_dq_, now_ddq_, options_.stop_limits);
    trajectory_ = nullptr;
    use(stop_, loop_t);
  }
  if (before == DaemonState::kDisabled && after == DaemonState::kHolding) {
    // Enabled: hold where the arm is (the measured position, the arm at rest or braked).
    if (!powered_) {
      bus_.request_power(true);
      powered_ = true;
    }
    hold_at(cycle_.state().q, loop_t);
  }
  if (after == DaemonState::kDisabling && machine_.brake_requested() && powered_) {
    // The drives leave operation and close their brakes; the law holds meanwhile.
    bus_.request_power(false);
    powered_ = false;
  }
  if (after == DaemonState::kDisabled && powered_ &&
      options_.machine.disable_action == safety::DisableAction::kBrake) {
    // Disabled after a reset: as at start, the brakes hold the arm, not zero torque.
    powered_ = !bus_.request_power(false);
  }
  if (after == DaemonState::kFaulted) trajectory_ = nullptr;
  if (after == DaemonState::kTracking) {
    if (before != DaemonState::kTracking) tracked_since_s_ = loop_t;
  } else if (!(after == DaemonState::kHolding && event == DaemonEvent::kTrajectoryDone)) {
    tracked_since_s_ = -1.0;  // anything else than the trajectory and the hold at its end
  }
  // Entering teach, the law holds on at the hold position while the teach torque blends in.
  teaching_ = after == DaemonState::kTeach;
}

void DaemonLoop::start_motion(MotionRequest& request, LoopChanges& changes,
                              double loop_t) noexcept {
  const DaemonEvent event =
      request.kind == MotionRequest::Kind::kMove ? DaemonEvent::kMove : DaemonEvent::kTrack;
  if (!machine_.accepts(event)) {
    changes.motion_refusal = MotionRefusal::kState;
    return;
  }
  if (request.kind == MotionRequest::Kind::kMove) {
    // From the reference's state at this tick: a move while moving continues without a jump.
    sample_now(loop_t);
    traj::MoveViaRest& plan = move_ == &move_a_ ? move_b_ : move_a_;  // not the running one
    bool within = false;
    if (request.duration_s > 0.0) {
      traj::RestQuinticLimits fixed = request.limits;
      fixed.min_duration_s = request.duration_s;
      fixed.max_duration_s = request.duration_s;
      within = plan.plan_to(now_q_, now_dq_, now_ddq_, request.target, fixed, nullptr);
    } else {
      // Into a running move it may have to stop first (traj::MoveViaRest), as `hold` would.
      within = plan.plan_to(now_q_, now_dq_, now_ddq_, request.target, request.limits,
                            &options_.stop_limits);
    }
    if (!within) {
      // The plan is not used: the reference that runs (a move too) stays as it was.
      changes.motion_refusal = MotionRefusal::kLimits;
      return;
    }
    machine_.on(event, loop_t);
    teaching_ = false;  // a move from teach starts from the measured state
    trajectory_ = nullptr;
    move_ = &plan;
    use(*move_, loop_t);
    changes.motion_duration_s = move_->duration_s();
  } else {
    // A trajectory is entered from holding only, through an approach planned off the loop from
    // the hold position: the position must still be that one.
    sample_now(loop_t);
    for (Eigen::Index i = 0; i < now_q_.size(); ++i) {
      if (std::abs(now_q_[i] - request.expected_start[i]) > 1e-9) {
        changes.motion_refusal = MotionRefusal::kMoved;
        return;
      }
    }
    machine_.on(event, loop_t);
    trajectory_ = request.trajectory;
    use(*request.trajectory, loop_t);
    changes.motion_duration_s = request.trajectory->approach_duration_s();
  }
  changes.motion_refusal = MotionRefusal::kNone;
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
  if (changes.stop_limits != nullptr) options_.stop_limits = *changes.stop_limits;
  if (changes.teach != nullptr) {
    options_.teach = *changes.teach;  // same sizes: no allocation
    machine_.set_teach_blend_s(changes.teach_blend_s);
  }
  if (changes.limits != nullptr || changes.stop_limits != nullptr) update_stream_limits();
  if (changes.motion != nullptr) start_motion(*changes.motion, changes, loop_t);
  changes.state_after = machine_.state();
}

void DaemonLoop::apply_before_start(std::uint32_t commands, LoopChanges& changes) noexcept {
  take_commands(commands, 0, 0.0);
  apply(changes, 0.0);
}

void DaemonLoop::take_commands(std::uint32_t commands, std::int64_t now_ns,
                               double loop_t) noexcept {
  if (commands == 0) return;
  safety::Guard& guard = cycle_.guard();
  if (commands & kCommandEstop) guard.emergency_stop(tick_, loop_t);
  if ((commands & kCommandReset) && machine_.accepts(DaemonEvent::kReset)) {
    // Drives that fault by themselves (CiA 402) are brought back too; the guard latches again
    // if one does not come back.
    bus_.request_fault_reset();
    guard.reset();
    guard.set_staleness_origin(now_ns);
    on_event(DaemonEvent::kReset, loop_t);
  }
  if (commands & kCommandEnable) on_event(DaemonEvent::kEnable, loop_t);
  if (commands & kCommandHold) on_event(DaemonEvent::kHold, loop_t);
  if (commands & kCommandTeach) on_event(DaemonEvent::kTeach, loop_t);
  if (commands & kCommandDisable) on_event(DaemonEvent::kDisable, loop_t);
  if (commands & kCommandStop) on_event(DaemonEvent::kStop, loop_t);
  if (commands & kCommandStopNow) on_event(DaemonEvent::kStopNow, loop_t);
}

void DaemonLoop::check_motion_end(double loop_t) noexcept {
  const double t = loop_t - active_start_s_;
  switch (machine_.state()) {
    case DaemonState::kMoving:
      if (trajectory_ != nullptr) {
        if (trajectory_->tracking(t)) on_event(DaemonEvent::kApproachDone, loop_t);
      } else if (t >= move_->duration_s()) {
        on_event(DaemonEvent::kArrived, loop_t);
      }
      break;
    case DaemonState::kTracking:
      if (trajectory_ != nullptr && options_.daemon_duration_s > 0.0 &&
          trajectory_->tracking_time_s(t) >= options_.daemon_duration_s) {
        on_event(DaemonEvent::kStop, loop_t);
      } else if (t >= active_->duration_s()) {
        on_event(DaemonEvent::kTrajectoryDone, loop_t);  // it holds its last position
      }
      break;
    case DaemonState::kHolding:
      // A trajectory shorter than the duration (a hold, a CSV file): the run still ends when
      // the duration since it began to be tracked is over.
      if (tracked_since_s_ >= 0.0 && options_.daemon_duration_s > 0.0 &&
          loop_t - tracked_since_s_ >= options_.daemon_duration_s) {
        on_event(DaemonEvent::kStop, loop_t);
      }
      break;
    case DaemonState::kStopping:
      if (t >= stop_.duration_s()) on_event(DaemonEvent::kAtRest, loop_t);
      break;
    default:
      break;
  }
}

bool DaemonLoop::tick(const rt::TickTiming& timing) noexcept {
  const std::int64_t start_ns = rt::monotonic_now_ns();
  const double loop_t = static_cast<double>(timing.deadline_ns - first_deadline_ns_) * 1e-9;

  if (LoopChanges* changes = hand_over_.take()) {
    apply(*changes, loop_t);
    hand_over_.done(changes);
  }
  take_commands(commands_.exchange(0), timing.wake_ns, loop_t);
  if (cycle_.guard().faulted()) on_event(DaemonEvent::kFault, loop_t);
  machine_.advance(loop_t);
  take_stream(loop_t);

  CycleCommand command;
  command.reference_time_s = loop_t - active_start_s_;
  // Telemetry shows the trajectory's own time axis while tracking, the loop's otherwise.
  command.log_time_s = loop_t;
  command.dt_s = options_.period_s * static_cast<double>(1 + timing.missed_periods);
  command.now_ns = timing.wake_ns;
  command.tick = tick_;
  command.overrun = timing.missed_periods > 0;
  command.state = machine_.state();
  command.torque_scale = machine_.torque_scale(loop_t);
  command.teach_weight = machine_.teach_weight(loop_t);
  command.teach = &options_.teach;
  const CycleResult result = cycle_.run(command);

  if (!result.guard_ok) on_event(DaemonEvent::kFault, loop_t);
  check_motion_end(loop_t);
  machine_.advance(loop_t);

  // Events first: a command's reply waits for the published tick, and the event log records the
  // command after draining the ring, so the tick's events must be in it by then.
  report_events(timing, loop_t);
  publish(timing, loop_t, start_ns);
  if (stream_notify_) {
    // After the publish: the server's reply carries this tick.
    stream_->notify();
    stream_notify_ = false;
  }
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
                    guard.faulted() ? guard.fault() : safety::FaultRecord{}, stream_view_);
}

void DaemonLoop::push_event(const LoopEvent& event) noexcept {
  std::array<double, kLoopEventWidth> record{};
  encode_loop_event(event, record.data());
  events_->try_push(record);  // a full ring counts the loss (EventLog::lost)
}

void DaemonLoop::report_events(const rt::TickTiming& timing, double loop_t) noexcept {
  // The drives' events first: an EMCY comes before the fault it latched. Taken even without an
  // event ring, so that the bus's queue does not fill; at most the queue's 64 a tick.
  std::array<hal::BusEvent, 16> drive{};
  for (std::size_t n = drive.size(); n == drive.size();) {
    n = bus_.take_events(drive.data(), drive.size());
    for (std::size_t k = 0; k < n && events_ != nullptr; ++k) {
      LoopEvent e;
      e.kind = LoopEventKind::kDrive;
      e.tick = tick_;
      e.loop_time_s = loop_t;
      e.drive = drive[k];
      push_event(e);
    }
  }
  if (events_ == nullptr) return;
  const safety::Guard& guard = cycle_.guard();
  if (guard.faulted() && !reported_fault_) {
    LoopEvent e;
    e.kind = LoopEventKind::kFault;
    e.fault = guard.fault();
    e.tick = e.fault.tick;
    e.loop_time_s = e.fault.time_s;
    push_event(e);
  }
  reported_fault_ = guard.faulted();
  if (machine_.state() != reported_state_) {
    LoopEvent e;
    e.kind = LoopEventKind::kState;
    e.tick = tick_;
    e.loop_time_s = loop_t;
    e.from = reported_state_;
    e.to = machine_.state();
    push_event(e);
    reported_state_ = machine_.state();
  }
  missed_unreported_ += timing.missed_periods;
  if (missed_unreported_ > 0 && loop_t - overruns_reported_s_ >= 1.0) {
    LoopEvent e;
    e.kind = LoopEventKind::kOverruns;
    e.tick = tick_;
    e.loop_time_s = loop_t;
    e.count = missed_unreported_;
    push_event(e);
    missed_unreported_ = 0;
    overruns_reported_s_ = loop_t;
  }
}

void DaemonLoop::update_stream_limits() noexcept {
  // Copies into vectors of the same size after the first time (no allocation in the tick).
  const safety::GuardOptions& guard = cycle_.guard().limits().options();
  stream_limits_.position_lower_rad = guard.position_lower_rad;
  stream_limits_.position_upper_rad = guard.position_upper_rad;
  // Setpoints within the limits (the server checks them exactly) can be joined by an interval
  // that exceeds them a little: the interval may use 10 % more; the guard's own limits stand
  // behind both.
  stream_limits_.max_velocity_rad_s = options_.stop_limits.max_velocity_rad_s * 1.1;
  stream_limits_.max_acceleration_rad_s2 = options_.stop_limits.max_acceleration_rad_s2 * 1.1;
}

void DaemonLoop::end_stream(StreamEnd why) noexcept {
  stream_view_.active = false;
  stream_view_.end = why;
  stream_view_.end_state = static_cast<std::uint8_t>(machine_.state());
  stream_ended_ = true;
  stream_notify_ = true;
}

void DaemonLoop::attach_stream(StreamChannel& channel) {
  stream_ = &channel;
  const auto n = static_cast<Eigen::Index>(channel.dof());
  const auto capacity = static_cast<Eigen::Index>(channel.ring().capacity());
  for (Eigen::MatrixXd* m : {&queue_q_, &queue_dq_, &queue_ddq_}) m->setZero(n, capacity);
  queue_t_.setZero(capacity);
}

void DaemonLoop::take_stream(double loop_t) noexcept {
  if (stream_ == nullptr) return;
  // Another command (move, hold, disable, a stop) or a fault has taken over since the last tick.
  if (stream_view_.active && machine_.state() != DaemonState::kStreaming)
    end_stream(StreamEnd::kPreempted);
  rt::SpscRing<double>& ring = stream_->ring();
  while (const double* record = ring.front()) {
    take_stream_record(record, loop_t);
    ring.pop();
    stream_notify_ = true;
  }
  if (stream_view_.active) advance_stream(loop_t);
  if (stream_view_.active && loop_t - stream_last_s_ > stream_timeout_s_) {
    // libfranka's communication-constraint stop: decelerate from where the reference is.
    stream_view_.end_value = loop_t - stream_last_s_;
    stream_view_.end_limit = stream_timeout_s_;
    end_stream(StreamEnd::kTimeout);
    on_event(DaemonEvent::kHold, loop_t);
  }
}

void DaemonLoop::take_stream_record(const double* record, double loop_t) noexcept {
  const auto kind = static_cast<StreamRecordKind>(static_cast<int>(record[0]));
  const std::uint64_t sequence = StreamChannel::bits(record[1]);
  const double h_s = record[2];
  const std::uint64_t session = StreamChannel::bits(record[3]);
  if (session != stream_view_.session) {
    // A new connection (sessions only grow): whatever the last one left is over.
    if (session < stream_view_.session) return;
    if (stream_view_.active) {
      end_stream(StreamEnd::kClientEnded);
      on_event(DaemonEvent::kHold, loop_t);
    }
    stream_view_ = StreamView{};
    stream_view_.session = session;
    stream_ended_ = false;
  }
  if (stream_ended_) return;  // queued behind the end of its stream
  stream_view_.applied_sequence = sequence;
  if (kind != StreamRecordKind::kSample) {
    const bool was_active = stream_view_.active;
    end_stream(kind == StreamRecordKind::kEnd ? StreamEnd::kClientEnded
                                              : StreamEnd::kServerRefused);
    if (was_active) on_event(DaemonEvent::kHold, loop_t);
    return;
  }
  const std::size_t n = stream_->dof();
  const double* q = record + StreamChannel::kHeader;
  if (!stream_view_.active) {
    start_stream(Eigen::Map<const Eigen::VectorXd>(q, static_cast<Eigen::Index>(n)), loop_t);
  } else if (machine_.state() != DaemonState::kStreaming) {
    end_stream(StreamEnd::kPreempted);
  } else {
    stream_clock_s_ += h_s;
    queue_sample(q, q + n, q + 2 * n, stream_clock_s_, loop_t);
    stream_last_s_ = loop_t;
    // The reference has delay_s of setpoints ahead of it: a stall shorter than that changes
    // nothing yet; the stream times out timeout_intervals intervals after the reference would
    // have run out of setpoints.
    stream_timeout_s_ = options_.stream.delay_s +
                        std::max(options_.stream.timeout_intervals * h_s, 3.0 * options_.period_s);
  }
}

void DaemonLoop::start_stream(Eigen::Ref<const Eigen::VectorXd> q, double loop_t) noexcept {
  if (!machine_.accepts(DaemonEvent::kStream)) {
    end_stream(StreamEnd::kState);
    return;
  }
  sample_now(loop_t);  // the hold position
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    if (!(std::abs(q[i] - now_q_[i]) <= options_.stream.start_tolerance_rad)) {
      stream_view_.end_joint = static_cast<int>(i);
      stream_view_.end_value = q[i] - now_q_[i];
      stream_view_.end_limit = options_.stream.start_tolerance_rad;
      end_stream(StreamEnd::kStartTooFar);
      return;
    }
  }
  // The first setpoint is the hold itself (within the tolerance): client time 0 is loop time
  // now + delay, and until then the reference stands at the hold.
  stream_clock_s_ = 0.0;
  stream_offset_s_ = loop_t + options_.stream.delay_s;
  segment_start_s_ = -options_.stream.delay_s;
  segment_end_s_ = 0.0;
  queue_head_ = queue_size_ = 0;
  stream_late_ = false;
  segment_->plan(now_q_, zeros_, zeros_, now_q_, zeros_, zeros_, options_.stream.delay_s);
  machine_.on(DaemonEvent::kStream, loop_t);
  trajectory_ = nullptr;
  use(*segment_, loop_t);
  stream_view_.active = true;
  stream_last_s_ = loop_t;
  stream_timeout_s_ = options_.stream.first_timeout_s + options_.stream.delay_s;
}

void DaemonLoop::queue_sample(const double* q, const double* dq, const double* ddq, double t_s,
                              double loop_t) noexcept {
  const Eigen::Index capacity = queue_t_.size();
  if (queue_size_ == capacity) {
    end_stream(StreamEnd::kQueueFull);
    on_event(DaemonEvent::kHold, loop_t);
    return;
  }
  const Eigen::Index k = (queue_head_ + queue_size_) % capacity;
  const auto n = queue_q_.rows();
  queue_q_.col(k) = Eigen::Map<const Eigen::VectorXd>(q, n);
  queue_dq_.col(k) = Eigen::Map<const Eigen::VectorXd>(dq, n);
  queue_ddq_.col(k) = Eigen::Map<const Eigen::VectorXd>(ddq, n);
  queue_t_[k] = t_s;
  ++queue_size_;
}

void DaemonLoop::advance_stream(double loop_t) noexcept {
  // 1 ns of slack: the client times are sums of intervals, and a tick that lands on the end of
  // an interval must see it ended, whatever the rounding.
  const double tau = loop_t - stream_offset_s_ + 1e-9;
  while (stream_view_.active && queue_size_ > 0 && tau >= segment_end_s_) {
    // On time: the next interval starts where the running one ends, at its setpoint (C²).
    // Late (a tick has already used the running one past its end, at constant velocity): from
    // the reference's state now.
    if (!plan_interval(queue_head_, stream_late_ ? tau : segment_end_s_, loop_t)) return;
    stream_late_ = false;
  }
  if (queue_size_ == 0 && tau > segment_end_s_ + 2e-9) stream_late_ = true;
}

bool DaemonLoop::plan_interval(Eigen::Index k, double from_s, double loop_t) noexcept {
  // The reference's state at client time from_s, from the running interval.
  active_->sample(from_s + stream_offset_s_ - active_start_s_, now_q_, now_dq_, now_ddq_);
  double h = queue_t_[k] - from_s;
  if (h < options_.period_s) {
    // Later than its own time stamp: the stream's clock slips by what is missing, so that the
    // interval is at least a tick (the delay grows; docs/STREAMING.md).
    stream_offset_s_ += options_.period_s - h;
    h = options_.period_s;
  }
  traj::StreamSegment* next = segment_ == &segment_a_ ? &segment_b_ : &segment_a_;
  next->plan(now_q_, now_dq_, now_ddq_, queue_q_.col(k), queue_dq_.col(k), queue_ddq_.col(k), h);
  if (const std::optional<traj::LimitBreach> breach = next->first_breach(stream_limits_)) {
    stream_view_.end_joint = static_cast<int>(breach->joint);
    stream_view_.end_quantity = static_cast<std::uint8_t>(breach->quantity);
    stream_view_.end_value = breach->value;
    stream_view_.end_limit = breach->limit;
    stream_view_.end_t_s = breach->t_s;
    end_stream(StreamEnd::kLimits);
    on_event(DaemonEvent::kHold, loop_t);  // from the running interval, which is within them
    return false;
  }
  segment_ = next;
  segment_start_s_ = queue_t_[k] - h;
  segment_end_s_ = queue_t_[k];
  use(*segment_, segment_start_s_ + stream_offset_s_);
  queue_head_ = (queue_head_ + 1) % queue_t_.size();
  --queue_size_;
  return true;
}
}  // namespace ctracc::app
