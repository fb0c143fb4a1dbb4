#pragma once
// The limits and the fault reaction a Guard enforces, validated once, off the loop. A reload
// builds a new GuardLimits and swaps it into the running Guard at a tick boundary; what the
// guard has observed (a latched fault, staleness origins, streaks, the post-mortem ring) stays
// in the Guard and survives the swap (docs/ARCHITECTURE.md, "Safety state is not configuration").

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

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
  Eigen::VectorXd damping_Nms;  ///< d of the damping reaction, per joint, N·m·s/rad
  double period_s = 1e-3;       ///< loop period, for staleness
  /// Ticks kept in the post-mortem ring. It sizes the Guard's buffers at construction: a later
  /// GuardLimits cannot change it (a reload refuses the key).
  std::size_t postmortem_ticks = 500;
};

/// All limits off except the effort limits: a guard that only saturates.
GuardOptions permissive_guard_options(std::size_t dof, double effort_limit_Nm);

/// Thrown for inconsistent options.
class SafetyOptionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Validated, immutable guard options for a fixed number of joints.
class GuardLimits {
 public:
  /// Throws SafetyOptionsError naming the option and the joint.
  GuardLimits(std::size_t dof, GuardOptions options);

  std::size_t dof() const noexcept { return n_; }
  const GuardOptions& options() const noexcept { return options_; }
  /// stale_feedback_ticks periods, ns.
  std::int64_t stale_after_ns() const noexcept { return stale_after_ns_; }

 private:
  std::size_t n_;
  GuardOptions options_;
  std::int64_t stale_after_ns_;
};

}  // namespace ctracc::safety
