#pragma once
// The drives of `hal.socketcan` around the true plant: what ctracc-plantd runs. Frames from the
// bus go to the emulated drives (CiA 402 or MIT per joint); at every SYNC (CiA 402) and every
// MIT command the plant is integrated from the last instant to now with the torques that were in
// effect (zero-order hold, RK4 sub-steps), then the new set-points take effect and the replies
// carry the plant's state at that instant. The injected faults (sim::InjectedFaults) act on the
// frames the drives send (drop, delay, silence, stop) or on the drives themselves (a fault, a
// muted heartbeat, a stuck mode, an SDO abort, another device type). Transport-free: the caller
// moves frames between a CanTransport and on_frame()/take_due(), so the same code runs against vcan
// and the in-memory transport.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/socketcan_options.hpp"
#include "ctracc/sim/cia402_drive_emulator.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"
#include "ctracc/sim/drive_frame_sink.hpp"
#include "ctracc/sim/mit_actuator_emulator.hpp"
#include "ctracc/sim/plant.hpp"

namespace ctracc::sim {

struct PlantDrivesOptions {
  /// The drives, in joint order (hal.socketcan.joints; names used in messages).
  std::vector<hal::SocketCanJointOptions> joints;
  /// Transport interface names; CanFrame::interface indexes this list. Every joint's interface
  /// must be in it.
  std::vector<std::string> interfaces;
  DriveEmulatorSettings settings;
  /// The plant is integrated in pieces of at most this long, each one Plant::step (which does
  /// PlantOptions::substeps RK4 steps). ctracc-plantd gives the plant 1 sub-step and this
  /// period / hal.sim.substeps, so that the work follows the time integrated, not the number of
  /// frames.
  double max_step_s = 1e-4;
  /// With no SYNC or command for this long, poll() integrates anyway (the arm moves on while
  /// the host is away).
  double idle_step_s = 0.02;
  /// A longer gap between two integrations (the process was stopped) is integrated as this long.
  double max_gap_s = 1.0;
  std::size_t queue_capacity = 4096;  ///< frames waiting to be sent (delayed replies included)
  std::size_t event_capacity = 1024;  ///< events not yet taken
};

/// What happened, for ctracc-plantd's log and for tests.
enum class PlantEvent : std::uint8_t {
  kDrive,              ///< an emulated drive reported `drive_event`
  kCyclicStart,        ///< first cyclic exchange: the fault schedule's time 0
  kDropBegins,         ///< injected: replies are dropped from now on
  kDelayBegins,        ///< injected: replies are delayed from now on
  kSilenceBegins,      ///< injected: the joint's drive transmits nothing from now on
  kFaultInjected,      ///< injected: the joint's drive faulted (value = error code)
  kStopBegins,         ///< injected: no drive transmits anything from now on
  kIntegrationFailed,  ///< the plant's dynamics failed (singular, non-finite); state kept
  kBrakeClosed,        ///< the joint's holding brake closed (value: position, µrad, as int32)
  kBrakeOpened,        ///< the joint's holding brake opened
  kMuteBegins,         ///< injected: the joint's drive produces no heartbeat from now on
  kMuteEnds,           ///< injected: the joint's drive produces its heartbeat again
};

struct PlantDrivesEvent {
  std::int64_t time_ns = 0;
  int joint = -1;  ///< 0-based, -1 = all / none
  PlantEvent kind = PlantEvent::kDrive;
  DriveEvent drive_event = DriveEvent::kBootUp;
  std::uint32_t value = 0;
};

struct PlantDrivesCounters {
  std::uint64_t frames_in = 0;
  std::uint64_t frames_out = 0;  ///< handed out by take_due()
  std::uint64_t syncs = 0;
  std::uint64_t replies_dropped = 0;    ///< by drop_fraction
  std::uint64_t replies_delayed = 0;    ///< by delay_s
  std::uint64_t frames_suppressed = 0;  ///< by silence or stop
  std::uint64_t queue_overflows = 0;
  std::uint64_t events_lost = 0;
  std::uint64_t integrations = 0;
  std::uint64_t integration_failures = 0;
  std::uint64_t gaps_clipped = 0;  ///< gaps longer than max_gap_s
};

/// The emulated drives of a robot and its true plant. Not thread-safe. Every call gets the
/// current CLOCK_MONOTONIC time (or a test clock); after construction nothing allocates.
class PlantDrives {
 public:
  using Options = PlantDrivesOptions;
  using Event = PlantDrivesEvent;

  /// `plant` in its initial state (Plant::reset). Throws EmulatorError naming the joint.
  PlantDrives(Plant plant, Options options);
  ~PlantDrives();
  PlantDrives(const PlantDrives&) = delete;
  PlantDrives& operator=(const PlantDrives&) = delete;

  std::size_t dof() const noexcept { return joints_.size(); }

  /// Power on: every CiA 402 drive sends its boot-up message; the plant's clock starts here.
  void power_on(std::int64_t now_ns) noexcept;
  /// rt-safe. One frame received from the bus at `now_ns` (its kernel stamp where known).
  void on_frame(const hal::can::CanFrame& frame, std::int64_t now_ns) noexcept;
  /// rt-safe. Timers: heartbeats, consumer and command timeouts, the fault schedule, idle
  /// integration. Call it often (every few ms) and whenever a frame is due.
  void poll(std::int64_t now_ns) noexcept;

  /// rt-safe. The drive of `joint` faults now, as fault_joint does on the schedule (CiA 402: EMCY
  /// with `error_code`, 603Fh, Fault, zero torque; MIT: motor mode off, no more replies).
  void raise_fault(std::size_t joint, std::uint16_t error_code, std::int64_t now_ns) noexcept;
  /// rt-safe. The CiA 402 drive of `joint` restarts (a power cycle: everything to its power-on
  /// values, boot-up message, pre-operational); false for an MIT joint.
  bool power_cycle(std::size_t joint, std::int64_t now_ns) noexcept;

  /// rt-safe. Moves the frames due at `now_ns` into `out` in the order they were queued; returns
  /// how many (the rest stay queued).
  std::size_t take_due(std::int64_t now_ns, std::span<hal::can::CanFrame> out) noexcept;
  /// When the next queued frame is due (INT64_MAX when none is queued).
  std::int64_t next_due_ns() const noexcept;
  std::size_t queued() const noexcept { return queue_.size(); }

  /// Moves the events recorded since the last call into `out`; returns how many.
  std::size_t take_events(std::span<Event> out) noexcept;
  /// One line describing an event ("joint2 (node 2): fault 2310h").
  std::string describe(const Event& event) const;

  const Plant& plant() const noexcept { return plant_; }
  /// Joint torques in effect now (what the drives apply), N·m.
  const Eigen::VectorXd& torque_Nm() const noexcept { return tau_; }
  bool cyclic_started() const noexcept { return t0_ns_ != 0; }
  /// The emulated drive of a joint (nullptr when it has the other protocol).
  const Cia402DriveEmulator* cia402(std::size_t joint) const noexcept;
  const MitActuatorEmulator* mit(std::size_t joint) const noexcept;
  const PlantDrivesCounters& counters() const noexcept { return counters_; }
  const Options& options() const noexcept { return options_; }

  /// Drive units of a joint's state (what its TPDO or reply carries), for tests and logs.
  std::int32_t position_counts(std::size_t joint, double q_rad) const noexcept;
  std::int32_t velocity_units(std::size_t joint, double dq_rad_s) const noexcept;
  double actuator_position_rad(std::size_t joint, double q_rad) const noexcept;

 private:
  struct Joint;
  struct Pending {
    std::int64_t due_ns = 0;
    hal::can::CanFrame frame;
  };

  void integrate_to(std::int64_t now_ns) noexcept;
  void handle_sync(std::uint8_t interface, std::int64_t now_ns) noexcept;
  void run_schedule(std::int64_t now_ns) noexcept;
  void start_cyclic(std::int64_t now_ns) noexcept;
  double schedule_time_s(std::int64_t now_ns) const noexcept;
  void queue(const Joint& j, const hal::can::CanFrame& frame, DriveFrameSink::Kind kind) noexcept;
  void record(int joint, PlantEvent kind, DriveEvent drive_event, std::uint32_t value) noexcept;
  void refresh_torque(Joint& j) noexcept;
  // Brakes (DriveEmulatorSettings::brakes): closes and opens them per the drives' power state
  // at now_ns, and holds the joints whose brake is closed where it closed.
  void update_brakes(std::int64_t now_ns) noexcept;
  void hold_braked_joints() noexcept;

  Plant plant_;
  Options options_;
  std::vector<std::unique_ptr<Joint>> joints_;
  Eigen::VectorXd tau_, q_meas_, dq_meas_;
  Eigen::VectorXd q_hold_, dq_hold_;  // preallocated for hold_braked_joints()
  std::int64_t now_ns_ = 0;           // time of the call being handled
  std::int64_t plant_ns_ = 0;         // the instant the plant's state belongs to
  std::int64_t t0_ns_ = 0;            // cyclic start (0 = not yet)
  bool drop_on_ = false, delay_on_ = false, silence_on_ = false, fault_done_ = false,
       stop_on_ = false, mute_on_ = false;
  std::mt19937_64 rng_;
  std::vector<Pending> queue_;
  std::vector<Event> events_;
  std::size_t events_head_ = 0, events_count_ = 0;
  PlantDrivesCounters counters_;
};

}  // namespace ctracc::sim
