#pragma once
// The safety layer every torque passes (DESIGN.md "safety": must not be bypassed). It saturates
// torques at the effort limits, checks the feedback and the command every tick, latches the
// first fault with its cause and joint, applies the configured reaction from then on, and keeps a
// post-mortem ring of the last ticks, frozen at the moment a fault latches.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/safety/fault.hpp"

namespace ctracc::safety {

struct GuardOptions {
  /// Per-joint limits (size n). Infinite = no limit. Effort limits must be positive.
  Eigen::VectorXd effort_limit_Nm;
  Eigen::VectorXd position_lower_rad;
  Eigen::VectorXd position_upper_rad;
  Eigen::VectorXd velocity_limit_rad_s;
  Eigen::VectorXd tracking_error_limit_rad;
  /// Feedback older than this many loop periods is stale (a fault).
  int stale_feedback_ticks = 5;
  /// This many consecutive overruns latch a fault.
  int overrun_streak_limit = 10;
  /// This many consecutive kBusError ticks latch a fault.
  int bus_error_streak_limit = 3;
  FaultReaction reaction = FaultReaction::kDamping;
  Eigen::VectorXd damping_Nms;         ///< d of the damping reaction, per joint, N·m·s/rad
  double period_s = 1e-3;              ///< loop period, for staleness
  std::size_t postmortem_ticks = 500;  ///< ticks kept in the post-mortem ring
};

/// All limits off except the effort limits: a guard that only saturates.
GuardOptions permissive_guard_options(std::size_t dof, double effort_limit_Nm);

/// Thrown by the constructor for inconsistent options.
class SafetyOptionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Everything the guard looks at in one tick.
struct GuardInput {
  const hal::JointState* state = nullptr;
  hal::BusStatus bus_status = hal::BusStatus::kOk;
  const Eigen::VectorXd* qd = nullptr;   ///< reference position
  const Eigen::VectorXd* tau = nullptr;  ///< torque the controller asks for
  bool controller_ok = true;
  std::uint32_t controller_status = 0;
  bool overrun = false;     ///< this tick started late by more than a period
  std::int64_t now_ns = 0;  ///< CLOCK_MONOTONIC (or simulated) time of this tick
  std::uint64_t tick = 0;
  double time_s = 0.0;
};

class Guard {
 public:
  using Options = GuardOptions;

  /// Post-mortem record per tick: time, then per joint q, q̇, qd, τ requested, τ applied.
  static constexpr std::size_t kPostmortemPerJoint = 5;

  Guard(std::size_t dof, Options options);

  std::size_t dof() const noexcept { return n_; }
  const Options& options() const noexcept { return options_; }

  /// rt-safe: checks the tick, writes the torque to apply into `tau_out` (saturated command,
  /// or the fault reaction once latched). Returns true while no fault is latched.
  bool filter(const GuardInput& in, Eigen::Ref<Eigen::VectorXd> tau_out) noexcept;

  /// rt-safe: latches kEmergencyStop (if nothing else is latched).
  void emergency_stop(std::uint64_t tick, double time_s) noexcept;

  /// rt-safe: clears the latch (the post-mortem snapshot stays until the next fault).
  void reset() noexcept;

  /// rt-safe: feedback ages are counted from no earlier than `origin_ns` (the loop's start, a
  /// reset): a stamp from before it counts as taken at it.
  void set_staleness_origin(std::int64_t origin_ns) noexcept { staleness_origin_ns_ = origin_ns; }

  bool faulted() const noexcept { return fault_.cause != FaultCause::kNone; }
  const FaultRecord& fault() const noexcept { return fault_; }

  /// Counters since construction (rt-safe reads by the owner thread).
  std::uint64_t fault_count(FaultCause cause) const noexcept {
    return fault_counts_[static_cast<std::size_t>(cause)];
  }
  std::uint64_t saturated_ticks(std::size_t joint) const noexcept { return saturations_[joint]; }

  /// The post-mortem snapshot of the last latched fault: up to postmortem_ticks records of
  /// 1 + kPostmortemPerJoint · n doubles, oldest first. Empty before the first fault.
  std::size_t postmortem_record_width() const noexcept { return 1 + kPostmortemPerJoint * n_; }
  std::size_t postmortem_size() const noexcept { return frozen_count_; }
  std::span<const double> postmortem_record(std::size_t i) const noexcept;
  /// The fault the snapshot belongs to.
  const FaultRecord& postmortem_fault() const noexcept { return frozen_fault_; }

 private:
  void latch(FaultCause cause, int joint, double value, double limit, std::uint32_t code,
             const GuardInput& in) noexcept;
  void record(const GuardInput& in, const Eigen::Ref<const Eigen::VectorXd>& tau_out) noexcept;
  void freeze_postmortem() noexcept;

  std::size_t n_;
  Options options_;
  std::int64_t stale_after_ns_;
  std::int64_t staleness_origin_ns_ = 0;
  int overrun_streak_ = 0;
  int bus_error_streak_ = 0;
  FaultRecord fault_;
  std::array<std::uint64_t, 11> fault_counts_{};
  std::vector<std::uint64_t> saturations_;
  // Post-mortem ring (live) and its frozen copy.
  std::vector<double> ring_;
  std::size_t ring_next_ = 0;
  std::size_t ring_count_ = 0;
  std::vector<double> frozen_;
  std::size_t frozen_count_ = 0;
  FaultRecord frozen_fault_;
};

}  // namespace ctracc::safety
