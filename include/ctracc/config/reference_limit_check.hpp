#pragma once
// The reference limits of a configuration (docs/CONFIG.md, `motion`; docs/ARCHITECTURE.md,
// "Limits on every reference") and the check of a trajectory against them, in one place for
// the configuration loader (the configured trajectory, at load and reload) and the daemon
// (track, play: checked again when they start).

#include <string>

#include "ctracc/config/config.hpp"
#include "ctracc/traj/reference.hpp"
#include "ctracc/traj/reference_limits.hpp"

namespace ctracc::config {

/// Positions within safety.position_lower_rad/position_upper_rad, velocities within
/// motion.max_velocity_rad_s, accelerations within motion.max_acceleration_rad_s2.
traj::ReferenceLimits reference_limits(const Config& config);

/// "" when `reference`, sampled at the loop's period over its duration (or one period), stays
/// within reference_limits(config); else one sentence naming the joint, the time, the quantity,
/// the value, the limit and the key it comes from.
std::string reference_limit_problem(const Config& config, const traj::Reference& reference);

}  // namespace ctracc::config
