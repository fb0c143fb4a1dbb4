#include "ctracc/traj/reference_limits.hpp"

#include <cmath>
#include <sstream>

#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {

const char* to_string(LimitBreach::Quantity q) noexcept {
  switch (q) {
    case LimitBreach::Quantity::kPosition:
      return "position";
    case LimitBreach::Quantity::kVelocity:
      return "velocity";
    case LimitBreach::Quantity::kAcceleration:
      return "acceleration";
  }
  return "?";
}

std::optional<double> check_horizon_s(const Reference& reference) noexcept {
  const double d = reference.duration_s();
  if (std::isfinite(d)) return d;
  if (const auto p = reference.period_s(); p && std::isfinite(*p) && *p > 0.0) return *p;
  return std::nullopt;
}

namespace {

// The first joint of (q, dq, ddq) at t outside the limits, if any.
std::optional<LimitBreach> breach_at(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                     const Eigen::VectorXd& ddq, const ReferenceLimits& l) {
  using Q = LimitBreach::Quantity;
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    const auto j_u = static_cast<std::size_t>(j);
    // NaN fails every comparison below; it is reported as the quantity that is not finite.
    if (!(q[j] >= l.position_lower_rad[j]))
      return LimitBreach{j_u, t, Q::kPosition, q[j], l.position_lower_rad[j]};
    if (!(q[j] <= l.position_upper_rad[j]))
      return LimitBreach{j_u, t, Q::kPosition, q[j], l.position_upper_rad[j]};
    if (!(std::abs(dq[j]) <= l.max_velocity_rad_s[j]))
      return LimitBreach{j_u, t, Q::kVelocity, dq[j], l.max_velocity_rad_s[j]};
    if (!(std::abs(ddq[j]) <= l.max_acceleration_rad_s2[j]))
      return LimitBreach{j_u, t, Q::kAcceleration, ddq[j], l.max_acceleration_rad_s2[j]};
  }
  return std::nullopt;
}

}  // namespace

std::optional<LimitBreach> first_limit_breach(const Reference& reference,
                                              const ReferenceLimits& limits, double step_s,
                                              double horizon_s) {
  const auto n = static_cast<Eigen::Index>(reference.dof());
  if (limits.position_lower_rad.size() != n || limits.position_upper_rad.size() != n ||
      limits.max_velocity_rad_s.size() != n || limits.max_acceleration_rad_s2.size() != n) {
    throw TrajectoryError("reference limits: one value per joint of the trajectory is needed");
  }
  if (!(std::isfinite(step_s) && step_s > 0.0) || !(std::isfinite(horizon_s) && horizon_s >= 0.0))
    throw TrajectoryError("reference limits: the step and the horizon must be finite and > 0");
  const double samples = std::floor(horizon_s / step_s);
  if (samples > 1e8) {
    throw TrajectoryError("reference limits: a horizon of " + std::to_string(horizon_s) +
                          " s at a step of " + std::to_string(step_s) +
                          " s is more than 10^8 samples");
  }
  Eigen::VectorXd q(n), dq(n), ddq(n);
  const auto count = static_cast<long>(samples);
  for (long k = 0; k <= count; ++k) {
    const double t = static_cast<double>(k) * step_s;  // no accumulated rounding
    reference.sample(t, q, dq, ddq);
    if (auto b = breach_at(t, q, dq, ddq, limits)) return b;
  }
  reference.sample(horizon_s, q, dq, ddq);
  return breach_at(horizon_s, q, dq, ddq, limits);
}

std::string describe(const LimitBreach& b, const std::string& joint_name) {
  static constexpr const char* kUnit[] = {"rad", "rad/s", "rad/s^2"};
  const char* unit = kUnit[static_cast<int>(b.quantity)];
  std::ostringstream s;
  s.precision(6);
  s << (joint_name.empty() ? "joint " + std::to_string(b.joint + 1) : joint_name)
    << " at t = " << b.t_s << " s: " << to_string(b.quantity) << ' ';
  if (!std::isfinite(b.value)) {
    s << "not finite";
  } else {
    s << b.value << ' ' << unit << " beyond the limit " << b.limit << ' ' << unit;
  }
  return s.str();
}

}  // namespace ctracc::traj
