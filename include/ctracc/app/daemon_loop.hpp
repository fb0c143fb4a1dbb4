#pragma once
// The loop thread's side of ctraccd: one tick reads
//   take the pending changes -> take the commands -> step the state machine -> run the cycle ->
//   publish,
// and nothing else. Other threads reach it only through the hand-over slot, the command mailbox
// (atomics) and the published snapshot and statistics. docs/ARCHITECTURE.md, "The daemon loop".

#include <atomic>
#include <cstdint>

#include "ctracc/app/control_cycle.hpp"
#include "ctracc/app/daemon_state_machine.hpp"
#include "ctracc/app/loop_snapshot.hpp"
#include "ctracc/rt/hand_over_slot.hpp"
#include "ctracc/rt/loop_statistics.hpp"
#include "ctracc/rt/periodic_timer.hpp"
#include "ctracc/safety/guard_limits.hpp"
#include "ctracc/traj/approach_then_track.hpp"

namespace ctracc::app {

/// Everything one hand-over changes, prepared off the loop (a reload, an enable), applied at one
/// tick boundary as a whole. The pointers name objects the daemon owns; null = unchanged. The
/// daemon releases what a change replaced only once the loop has acknowledged it.
struct LoopChanges {
  control::Ctracc* controller = nullptr;
  /// Carry the learned Θ from the running controller over to `controller` (same rule bases).
  bool adopt_theta = false;
  const safety::GuardLimits* limits = nullptr;
  /// A new motion (approach, then the trajectory); accepted only where the state machine accepts
  /// kEnable, otherwise the running reference stays and `motion_started` is false.
  const traj::ApproachThenTrack* motion = nullptr;

  // Written by the loop before it acknowledges:
  bool motion_started = false;
  bool theta_adopted = false;
  DaemonState state_after = DaemonState::kDisabled;
};

/// Commands posted by other threads; taken by the loop at the next tick.
enum LoopCommand : std::uint32_t {
  kCommandDisable = 1U << 0,
  kCommandEstop = 1U << 1,
  kCommandReset = 1U << 2,
  kCommandStop = 1U << 3,
  kCommandStopNow = 1U << 4,
};

struct DaemonLoopOptions {
  double period_s = 1e-3;
  double stop_ramp_s = 0.5;
  /// Stop by itself after tracking this long, s (0 = run until stopped).
  double daemon_duration_s = 0.0;
};

class DaemonLoop {
 public:
  using Options = DaemonLoopOptions;
  /// `cycle` (and the bus, controller, guard and reference it names) must outlive the loop.
  DaemonLoop(ControlCycle& cycle, hal::JointBus& bus, rt::LoopStatistics& statistics,
             LoopSnapshot& snapshot, Options options);

  /// Before the loop thread starts (the only thread): applies `changes` at once (the start's
  /// motion of run.enable_on_start).
  void apply_before_start(LoopChanges& changes) noexcept { apply(changes, 0.0); }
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

  /// Loop thread (or after it ended): the state machine.
  const DaemonStateMachine& state_machine() const noexcept { return machine_; }

 private:
  void apply(LoopChanges& changes, double loop_t) noexcept;
  void take_commands(const rt::TickTiming& timing, double loop_t) noexcept;
  void publish(const rt::TickTiming& timing, double loop_t, std::int64_t start_ns) noexcept;

  ControlCycle& cycle_;
  hal::JointBus& bus_;
  rt::LoopStatistics& statistics_;
  LoopSnapshot& snapshot_;
  Options options_;
  DaemonStateMachine machine_;
  rt::HandOverSlot<LoopChanges> hand_over_;
  std::atomic<std::uint32_t> commands_{0};
  const traj::ApproachThenTrack* motion_ = nullptr;
  double motion_start_s_ = 0.0;
  std::int64_t first_deadline_ns_ = 0;
  std::uint64_t tick_ = 0;
};

}  // namespace ctracc::app
