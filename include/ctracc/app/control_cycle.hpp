#pragma once
// One tick of the servo loop, the only hot path (docs/ARCHITECTURE.md, "The tick"):
//   read -> reference -> control -> safety -> write -> telemetry push.
// The same object runs in the daemon's real-time loop and in `ctracc sim` (faster than real
// time on the simulated plant), so the offline results are the daemon's behaviour.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "ctracc/app/daemon_state_machine.hpp"
#include "ctracc/control/ctracc.hpp"
#include "ctracc/control/teach_torque.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/safety/guard.hpp"
#include "ctracc/telemetry/tick_record_layout.hpp"
#include "ctracc/traj/reference.hpp"

namespace ctracc::app {

/// Where the tick's telemetry record goes (the log writer's ring, or memory offline).
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// rt-safe: false if the record could not be taken (counted by the sink).
  virtual bool push(std::span<const double> record) noexcept = 0;
};

/// What the loop decides, per tick, about the controller's torque.
struct CycleCommand {
  double reference_time_s = 0.0;  ///< time at which the reference is sampled
  double log_time_s = 0.0;        ///< time written to telemetry (the trajectory's own time axis)
  double dt_s = 1e-3;             ///< time since the previous tick (the adaptive law's step)
  std::int64_t now_ns = 0;        ///< time base of the feedback stamps
  std::uint64_t tick = 0;
  bool overrun = false;
  /// The state the tick runs in: the telemetry record's and the post-mortem's state column.
  DaemonState state = DaemonState::kTracking;
  /// 1 = the controller's torque; 0 = zero torque without running the controller (disabled:
  /// the reference is then the measured state, so the guard sees no tracking error); in between
  /// = the controller's torque scaled (the ramp to zero on stop).
  double torque_scale = 1.0;
  /// Teach (hand guiding): the share of the teach torque (control/teach_torque.hpp), 0 … 1;
  /// the law's torque has 1 − teach_weight (and is not run at 1). With a positive weight the
  /// reference shown to the guard and telemetry is the measured state: there is none.
  double teach_weight = 0.0;
  const control::TeachTorqueOptions* teach = nullptr;  ///< required with teach_weight > 0
};

struct CycleResult {
  hal::BusStatus read_status = hal::BusStatus::kOk;
  hal::BusStatus write_status = hal::BusStatus::kOk;
  control::Ctracc::Status control_status = control::Ctracc::Status::kOk;
  bool guard_ok = true;
  bool record_pushed = true;
};

class ControlCycle {
 public:
  /// All references must outlive the cycle. `sink` may be null (no telemetry).
  ControlCycle(hal::JointBus& bus, const traj::Reference& reference, control::Ctracc& controller,
               safety::Guard& guard, RecordSink* sink);

  /// rt-safe: one tick. No allocation, no lock, no exception.
  CycleResult run(const CycleCommand& command) noexcept;
  /// rt-safe: reads the feedback into state() without running the rest of the tick (where the
  /// robot is before the loop starts).
  hal::BusStatus read_feedback() noexcept { return bus_.read(state_); }

  /// Swaps the controller (a reload prepared off the loop thread), at a tick boundary.
  void set_controller(control::Ctracc& controller) noexcept { controller_ = &controller; }
  control::Ctracc& controller() noexcept { return *controller_; }
  void set_reference(const traj::Reference& reference) noexcept { reference_ = &reference; }
  /// Swaps the guard (new safety limits), at a tick boundary.
  void set_guard(safety::Guard& guard) noexcept { guard_ = &guard; }
  safety::Guard& guard() noexcept { return *guard_; }

  const hal::JointState& state() const noexcept { return state_; }
  const Eigen::VectorXd& qd() const noexcept { return qd_; }
  const Eigen::VectorXd& dqd() const noexcept { return dqd_; }
  const Eigen::VectorXd& ddqd() const noexcept { return ddqd_; }
  const Eigen::VectorXd& tau_requested() const noexcept { return tau_cmd_; }
  const Eigen::VectorXd& tau_applied() const noexcept { return tau_out_; }
  const telemetry::TickRecordLayout& layout() const noexcept { return layout_; }

 private:
  hal::JointBus& bus_;
  const traj::Reference* reference_;
  control::Ctracc* controller_;
  safety::Guard* guard_;
  RecordSink* sink_;
  telemetry::TickRecordLayout layout_;
  hal::JointState state_;
  Eigen::VectorXd qd_, dqd_, ddqd_, tau_cmd_, tau_out_, zeros_, gravity_, tau_teach_;
  std::vector<double> record_;
};

}  // namespace ctracc::app
