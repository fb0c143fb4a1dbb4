#pragma once
// The safety layer every torque passes (docs/ARCHITECTURE.md, "Modules": safety must not be
// bypassed). It saturates torques at the effort limits, checks the feedback and the command every
// tick, latches the first fault with its cause and joint, applies the configured reaction from then
// on, and keeps a post-mortem ring of the last ticks, frozen at the moment a fault latches.
//
// The limits it enforces (GuardLimits) can be swapped at a tick boundary; what it has observed
// (the latch, the staleness origin, the streaks, the rings) belongs to the Guard and survives
// every swap, so a reload can neither erase a latched fault nor restart a staleness count.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "ctracc/common/joint_state.hpp"
#include "ctracc/safety/fault.hpp"
#include "ctracc/safety/guard_limits.hpp"

namespace ctracc::safety {

/// Everything the guard looks at in one tick.
struct GuardInput {
  const common::JointState* state = nullptr;
  common::BusStatus bus_status = common::BusStatus::kOk;
  const Eigen::VectorXd* qd = nullptr;   ///< reference position
  const Eigen::VectorXd* tau = nullptr;  ///< torque the controller asks for
  // For the post-mortem record only (not checked); zeros where null.
  const Eigen::VectorXd* dqd = nullptr;  ///< reference velocity
  const Eigen::VectorXd* rho = nullptr;  ///< robust bound ρ per joint
  double state_code = 0.0;               ///< the owner's state of this tick, recorded as is
  /// The post-mortem's time, s: the telemetry log's time axis (time_s, the fault record's, can
  /// restart with each motion). NaN: time_s.
  double log_time_s = std::numeric_limits<double>::quiet_NaN();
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

  /// Post-mortem record per tick, the columns of the telemetry log (docs/CONFIG.md,
  /// telemetry.log_path) and then the torque asked for, so that the dump reads like a log:
  ///   t; per joint qd, q, q̇d, q̇, τ applied, ρ; the state code; per joint τ requested.
  static constexpr std::size_t kPostmortemPerJoint = 6;

  /// Throws SafetyOptionsError for inconsistent options; options.postmortem_ticks sizes the
  /// post-mortem ring for the guard's lifetime.
  Guard(std::size_t dof, Options options);
  Guard(Guard&&) noexcept = default;

  std::size_t dof() const noexcept { return n_; }
  /// The options in force (those of the current limits).
  const Options& options() const noexcept { return limits_->options(); }
  const GuardLimits& limits() const noexcept { return *limits_; }

  /// rt-safe: enforces `limits` from the next filter() on. The latch, the staleness origin, the
  /// streaks and the post-mortem ring stay as they are. `limits` must outlive its use (the caller
  /// releases it only after the next swap); false (nothing changed) when it is sized for another
  /// number of joints.
  bool set_limits(const GuardLimits& limits) noexcept;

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
  /// 2 + (kPostmortemPerJoint + 1) · n doubles, oldest first. Empty before the first fault.
  static constexpr std::size_t postmortem_record_width(std::size_t dof) noexcept {
    return 2 + (kPostmortemPerJoint + 1) * dof;
  }
  std::size_t postmortem_record_width() const noexcept { return postmortem_record_width(n_); }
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
  std::unique_ptr<const GuardLimits> own_limits_;  // the limits given at construction
  const GuardLimits* limits_;                      // the limits in force
  std::size_t postmortem_ticks_;
  std::int64_t staleness_origin_ns_ = 0;
  int overrun_streak_ = 0;
  int bus_error_streak_ = 0;
  FaultRecord fault_;
  std::array<std::uint64_t, kFaultCauseCount> fault_counts_{};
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
