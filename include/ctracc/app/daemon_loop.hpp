#pragma once
// The loop thread's side of ctraccd: one tick reads
//   take the pending changes -> take the commands -> step the state machine -> run the cycle ->
//   publish,
// and nothing else. Other threads reach it only through the hand-over slot, the command mailbox
// (atomics) and the published snapshot and statistics. docs/ARCHITECTURE.md, "The daemon loop".
//
// The loop owns the reference the law tracks. Every change of reference starts from the state
// the running one has at that tick (position, velocity, acceleration), so that the desired
// position never jumps: a hold is a rest position, a stop and a move are RestQuintic plans made
// in the tick, and a trajectory is entered only from holding, through an approach planned from
// the hold position.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>

#include "ctracc/app/control_cycle.hpp"
#include "ctracc/app/daemon_state_machine.hpp"
#include "ctracc/app/loop_event.hpp"
#include "ctracc/app/loop_snapshot.hpp"
#include "ctracc/app/stream_channel.hpp"
#include "ctracc/rt/hand_over_slot.hpp"
#include "ctracc/rt/loop_statistics.hpp"
#include "ctracc/rt/periodic_timer.hpp"
#include "ctracc/safety/guard_limits.hpp"
#include "ctracc/traj/approach_then_track.hpp"
#include "ctracc/traj/move_via_rest.hpp"
#include "ctracc/traj/rest_quintic.hpp"
#include "ctracc/traj/stream_segment.hpp"

namespace ctracc::app {

/// Why the loop did not start a motion it was handed.
enum class MotionRefusal : std::uint8_t {
  kNone,           ///< started
  kState,          ///< the state does not accept it (see LoopChanges::state_after)
  kMoved,          ///< the hold position is no longer the one the approach was planned from
  kLimits,         ///< a move of the requested duration would exceed the reference limits
  kNotStartedYet,  ///< (not written by the loop) the changes were not taken
};
const char* to_string(MotionRefusal refusal) noexcept;

/// A motion for the loop to start, prepared off the loop.
struct MotionRequest {
  enum class Kind : std::uint8_t { kMove, kTrack };
  Kind kind = Kind::kMove;
  /// kMove: where to, rad (m); and in how long (0 = as fast as `limits` allow).
  Eigen::VectorXd target;
  double duration_s = 0.0;
  /// kMove: the move's limits (at most the configured reference limits).
  traj::RestQuinticLimits limits;
  /// kTrack: the approach and trajectory (owned by the daemon), planned from `expected_start`.
  const traj::ApproachThenTrack* trajectory = nullptr;
  Eigen::VectorXd expected_start;
};

/// Everything one hand-over changes, prepared off the loop (a reload, a motion command), applied
/// at one tick boundary as a whole. The pointers name objects the daemon owns; null = unchanged.
/// The daemon releases what a change replaced only once the loop has acknowledged it.
struct LoopChanges {
  control::Ctracc* controller = nullptr;
  /// Carry the learned Θ from the running controller over to `controller` (same rule bases).
  bool adopt_theta = false;
  const safety::GuardLimits* limits = nullptr;
  /// The limits every stop is planned with (reference limits); null = unchanged.
  const traj::RestQuinticLimits* stop_limits = nullptr;
  MotionRequest* motion = nullptr;
  /// The teach torque's gains and walls (copied by the loop; sized as the running ones);
  /// null = unchanged.
  const control::TeachTorqueOptions* teach = nullptr;
  double teach_blend_s = -1.0;  ///< with `teach`: the blend into teach, s

  // Written by the loop before it acknowledges:
  bool theta_adopted = false;
  MotionRefusal motion_refusal = MotionRefusal::kNotStartedYet;
  double motion_duration_s = 0.0;  ///< a started move's planned duration
  DaemonState state_after = DaemonState::kDisabled;
};

/// Commands posted by other threads; taken by the loop at the next tick.
enum LoopCommand : std::uint32_t {
  kCommandDisable = 1U << 0,
  kCommandEstop = 1U << 1,
  kCommandReset = 1U << 2,
  kCommandStop = 1U << 3,
  kCommandStopNow = 1U << 4,
  kCommandEnable = 1U << 5,
  kCommandHold = 1U << 6,
  kCommandTeach = 1U << 7,
};

/// How the loop follows a setpoint stream (streaming.*, docs/STREAMING.md).
struct StreamLoopOptions {
  double start_tolerance_rad = 0.001;  ///< the first setpoint's distance from the hold, per joint
  double timeout_intervals = 3.0;      ///< timeout = this many of the last interval
  double first_timeout_s = 0.1;        ///< before a second setpoint gives an interval
  /// The reference follows the client's time stamps this far behind, s: a setpoint may arrive
  /// this much later than its time stamp says (less its interval) and still be on time.
  double delay_s = 0.015;
};

struct DaemonLoopOptions {
  double period_s = 1e-3;
  DaemonStateMachineOptions machine;
  /// Stop by itself after tracking this long, s (0 = run until stopped).
  double daemon_duration_s = 0.0;
  /// The limits every stop (hold, disable, SIGTERM) is planned with.
  traj::RestQuinticLimits stop_limits;
  StreamLoopOptions stream;
  /// The torque of teach (teach.*); sized for the bus's joints.
  control::TeachTorqueOptions teach;
};

class DaemonLoop {
 public:
  using Options = DaemonLoopOptions;
  /// `cycle` (and the bus, controller, guard it names) must outlive the loop. Sizes its
  /// references for the bus's joints.
  DaemonLoop(ControlCycle& cycle, hal::JointBus& bus, rt::LoopStatistics& statistics,
             LoopSnapshot& snapshot, Options options);

  /// Before the loop thread starts (the only thread): applies `changes` and `commands` at once
  /// (run.enable_on_start: enable, then track).
  void apply_before_start(std::uint32_t commands, LoopChanges& changes) noexcept;
  /// rt-safe, loop thread: the first deadline of the run (feedback ages count from it).
  void begin(std::int64_t first_deadline_ns) noexcept;
  /// rt-safe, loop thread: one tick for what the timer saw; false once the loop has stopped.
  bool tick(const rt::TickTiming& timing) noexcept;

  /// Any thread: the slot through which changes reach the loop.
  rt::HandOverSlot<LoopChanges>& hand_over() noexcept { return hand_over_; }
  /// Any thread, async-signal-safe (an atomic or).
  void post(LoopCommand command) noexcept { commands_.fetch_or(command); }
  /// Any thread: commands posted and not yet taken.
  std::uint32_t pending_commands() const noexcept { return commands_.load(); }

  /// Before the loop thread starts: the setpoint stream to follow (it must outlive the loop).
  /// Allocates the loop's queue of setpoints (as many as the channel's ring holds).
  void attach_stream(StreamChannel& channel);

  /// Before the loop thread starts: where the loop reports state changes, faults and overruns
  /// (kLoopEventWidth records; the event log drains it). It must outlive the loop.
  void attach_events(rt::SpscRing<double>& ring) noexcept { events_ = &ring; }

  /// Loop thread (or after it ended): the state machine.
  const DaemonStateMachine& state_machine() const noexcept { return machine_; }

 private:
  void apply(LoopChanges& changes, double loop_t) noexcept;
  void start_motion(MotionRequest& request, LoopChanges& changes, double loop_t) noexcept;
  void take_commands(std::uint32_t commands, std::int64_t now_ns, double loop_t) noexcept;
  void on_event(DaemonEvent event, double loop_t) noexcept;
  /// The running reference's state at loop time t into now_q_, now_dq_, now_ddq_ (in teach:
  /// the measured q, q̇ and no acceleration).
  void sample_now(double loop_t) noexcept;
  void use(const traj::Reference& reference, double loop_t) noexcept;
  void hold_at(const Eigen::VectorXd& q, double loop_t) noexcept;
  void check_motion_end(double loop_t) noexcept;
  void publish(const rt::TickTiming& timing, double loop_t, std::int64_t start_ns) noexcept;
  /// What changed since the last tick, into the event ring (at most one overrun report a
  /// second).
  void report_events(const rt::TickTiming& timing, double loop_t) noexcept;
  void push_event(const LoopEvent& event) noexcept;
  // The setpoint stream: every record queued, then the timeout and what ended it otherwise.
  void take_stream(double loop_t) noexcept;
  void take_stream_record(const double* record, double loop_t) noexcept;
  void start_stream(Eigen::Ref<const Eigen::VectorXd> q, double loop_t) noexcept;
  /// Queues a setpoint at client time t_s (from the stream's first).
  void queue_sample(const double* q, const double* dq, const double* ddq, double t_s,
                    double loop_t) noexcept;
  /// Moves the reference on to the queued setpoints whose interval has begun at this tick.
  void advance_stream(double loop_t) noexcept;
  /// The interval from the reference's state at client time `from_s` to queued setpoint `k`.
  bool plan_interval(Eigen::Index k, double from_s, double loop_t) noexcept;
  /// Ends the stream for `why` (what the state machine does about it is the caller's).
  void end_stream(StreamEnd why) noexcept;
  void update_stream_limits() noexcept;

  ControlCycle& cycle_;
  hal::JointBus& bus_;
  rt::LoopStatistics& statistics_;
  LoopSnapshot& snapshot_;
  Options options_;
  DaemonStateMachine machine_;
  rt::HandOverSlot<LoopChanges> hand_over_;
  std::atomic<std::uint32_t> commands_{0};

  // The references the loop plans itself (preallocated), and the one in use. Two moves: a new
  // one is planned into the one not running, so that a plan the limits refuse leaves the
  // running move as it was (planning overwrites the quintic it plans into).
  traj::RestQuintic hold_, stop_;
  traj::MoveViaRest move_a_, move_b_;
  traj::MoveViaRest* move_ = &move_a_;  ///< the move running, or the last one that ran
  const traj::Reference* active_ = nullptr;
  const traj::ApproachThenTrack* trajectory_ = nullptr;  // the active one, when tracking
  double active_start_s_ = 0.0;
  // Loop time the configured trajectory began to be tracked (-1: not tracking it, nor holding
  // at its end): what daemon_duration_s counts from, also once a finite trajectory (a hold, a
  // CSV file) has ended and the arm holds its last position.
  double tracked_since_s_ = -1.0;
  Eigen::VectorXd now_q_, now_dq_, now_ddq_, zeros_;
  std::int64_t first_deadline_ns_ = 0;
  std::uint64_t tick_ = 0;
  bool powered_ = true;  // what the bus was last asked for
  // The event ring (null: none), and what it was last told.
  rt::SpscRing<double>* events_ = nullptr;
  DaemonState reported_state_ = DaemonState::kDisabled;
  bool reported_fault_ = false;
  double overruns_reported_s_ = -1e300;  // loop time of the last overrun report
  std::uint64_t missed_unreported_ = 0;
  // In teach there is no reference: what a stop or a move starts from is the measured state.
  bool teaching_ = false;

  // The setpoint stream (null: none). The loop takes every setpoint at once (so that the reply
  // is prompt) into its own queue, and follows them delay_s behind the client's clock: client
  // time tau = loop time - offset. Between two setpoints the reference is the quintic with
  // both setpoints' own q, dq, ddq at its ends (C² through every setpoint); when the next one is
  // late it goes on at constant velocity, and the next interval starts from there. Two
  // segments: the next is planned and checked in the spare one, so that a refused interval
  // leaves the running one untouched.
  StreamChannel* stream_ = nullptr;
  traj::StreamSegment segment_a_, segment_b_;
  traj::StreamSegment* segment_ = &segment_a_;
  traj::ReferenceLimits stream_limits_;  // guard positions, stop velocities and accelerations
  StreamView stream_view_;
  bool stream_ended_ = false;   // the current session has ended: its later records are dropped
  double stream_last_s_ = 0.0;  // loop time of the last setpoint taken
  double stream_timeout_s_ = 0.0;
  bool stream_notify_ = false;    // wake the server after this tick's publish
  double stream_offset_s_ = 0.0;  // loop time - client time
  double stream_clock_s_ = 0.0;   // client time of the last setpoint taken
  double segment_start_s_ = 0.0;  // client time at which the running interval starts
  double segment_end_s_ = 0.0;    // ... and ends (its setpoint's time)
  bool stream_late_ = false;      // this tick uses the running interval past its end
  Eigen::MatrixXd queue_q_, queue_dq_, queue_ddq_;  // dof x capacity, a ring
  Eigen::VectorXd queue_t_;                         // client time of each
  Eigen::Index queue_head_ = 0, queue_size_ = 0;
};

}  // namespace ctracc::app
