#pragma once
// The check every reference source passes before the loop may follow it (docs/ARCHITECTURE.md,
// "Limits on every reference"): position within [lower, upper], |velocity| and |acceleration|
// within the reference limits (motion.max_velocity_rad_s, motion.max_acceleration_rad_s2),
// every value finite. The guard's limits stay as the second line of defence in the tick; this
// check refuses a trajectory before it starts instead of latching a fault half-way through it.
//
// Off the loop (it samples the whole horizon): the reference is sampled at the loop's period,
// the instants the law will see, from t = 0 to the horizon inclusive.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>

#include "ctracc/traj/reference.hpp"

namespace ctracc::traj {

/// Per joint; +inf (or -inf for the lower bound) = no limit.
struct ReferenceLimits {
  Eigen::VectorXd position_lower_rad;
  Eigen::VectorXd position_upper_rad;
  Eigen::VectorXd max_velocity_rad_s;
  Eigen::VectorXd max_acceleration_rad_s2;
};

/// The first sample that breaks a limit.
struct LimitBreach {
  std::size_t joint = 0;  ///< 0-based
  double t_s = 0.0;       ///< the reference's own time
  enum class Quantity { kPosition, kVelocity, kAcceleration } quantity = Quantity::kPosition;
  double value = 0.0;  ///< rad, rad/s or rad/s² (NaN: not finite)
  double limit = 0.0;  ///< the bound it crossed
};

/// "position", "velocity", "acceleration".
const char* to_string(LimitBreach::Quantity q) noexcept;

/// The horizon to check a reference over: its duration when finite, else its period (a
/// periodic reference repeats what one period shows), else nullopt (it cannot be checked).
std::optional<double> check_horizon_s(const Reference& reference) noexcept;

/// Samples `reference` every `step_s` over [0, horizon_s] (and at horizon_s itself). Returns
/// the first breach, or nullopt when every sample is within the limits. Throws
/// TrajectoryError when the limits do not have dof() entries, or step_s / horizon_s are not
/// positive and finite, or the horizon holds more than 10^8 samples.
std::optional<LimitBreach> first_limit_breach(const Reference& reference,
                                              const ReferenceLimits& limits, double step_s,
                                              double horizon_s);

/// One sentence: "joint2 at t = 1.234 s: velocity 1.7 rad/s beyond the limit 1 rad/s".
/// `joint_name` names the joint (the caller's names; "joint N" when empty).
std::string describe(const LimitBreach& breach, const std::string& joint_name);

}  // namespace ctracc::traj
