#include "ctracc/config/reference_limit_check.hpp"

#include <fmt/format.h>

#include <optional>
#include <vector>

namespace ctracc::config {

traj::ReferenceLimits reference_limits(const Config& config) {
  traj::ReferenceLimits l;
  l.position_lower_rad = config.safety.guard.position_lower_rad;
  l.position_upper_rad = config.safety.guard.position_upper_rad;
  l.max_velocity_rad_s = config.motion.max_velocity_rad_s;
  l.max_acceleration_rad_s2 = config.motion.max_acceleration_rad_s2;
  return l;
}

std::string reference_limit_problem(const Config& config, const traj::Reference& reference) {
  const std::optional<double> horizon = traj::check_horizon_s(reference);
  if (!horizon) return "it neither ends nor repeats, so it cannot be checked against the limits";
  const std::optional<traj::LimitBreach> breach = traj::first_limit_breach(
      reference, reference_limits(config), 1.0 / config.loop.rate_hz, *horizon);
  if (!breach) return "";
  const std::vector<std::string> names = config.nominal.joint_names();
  using Q = traj::LimitBreach::Quantity;
  const char* key = breach->quantity == Q::kPosition
                        ? "safety.position_lower_rad/position_upper_rad"
                    : breach->quantity == Q::kVelocity ? "motion.max_velocity_rad_s"
                                                       : "motion.max_acceleration_rad_s2";
  return fmt::format(
      "{} ({})", traj::describe(*breach, breach->joint < names.size() ? names[breach->joint] : ""),
      key);
}

}  // namespace ctracc::config
