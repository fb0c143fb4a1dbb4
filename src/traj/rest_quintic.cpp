#include "ctracc/traj/rest_quintic.hpp"

#include <algorithm>
#include <cmath>

#include "ctracc/traj/quintic_move.hpp"

namespace ctracc::traj {

RestQuintic::RestQuintic(std::size_t dof)
    : n_(dof),
      start_q_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))),
      start_dq_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))),
      start_ddq_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))),
      end_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))),
      coefficients_(6 * dof, 0.0) {}

void RestQuintic::fit(double T, const Eigen::VectorXd* q1) noexcept {
  duration_s_ = T;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double q0 = start_q_[i], v0 = start_dq_[i], a0 = start_ddq_[i];
    end_[i] = q1 != nullptr ? (*q1)[i] : q0 + v0 * T / 2.0 + a0 * T * T / 12.0;
    quintic_coefficients(q0, v0, a0, end_[i], 0.0, 0.0, T, &coefficients_[6 * j]);
  }
}

bool RestQuintic::within(const Limits& limits, bool velocity_too) const noexcept {
  constexpr double kSlack = 1e-9;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const QuinticPeaks p = quintic_peaks(&coefficients_[6 * j], duration_s_);
    // A start already beyond a limit cannot be undone at t = 0: the plan may not exceed it
    // further (without this, no duration would do, and the longest one would carry a free end
    // far away).
    const double v_max = std::max(limits.max_velocity_rad_s[i], std::abs(start_dq_[i]));
    const double a_max = std::max(limits.max_acceleration_rad_s2[i], std::abs(start_ddq_[i]));
    if ((velocity_too && p.velocity > v_max * (1 + kSlack)) ||
        p.acceleration > a_max * (1 + kSlack))
      return false;
  }
  return true;
}

bool RestQuintic::plan(const Eigen::Ref<const Eigen::VectorXd>& q0,
                       const Eigen::Ref<const Eigen::VectorXd>& dq0,
                       const Eigen::Ref<const Eigen::VectorXd>& ddq0, const Eigen::VectorXd* q1,
                       const Limits& limits) noexcept {
  bool finite = true;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    finite = finite && std::isfinite(q0[i]) && std::isfinite(dq0[i]) && std::isfinite(ddq0[i]) &&
             (q1 == nullptr || std::isfinite((*q1)[i])) && limits.max_velocity_rad_s[i] > 0.0 &&
             limits.max_acceleration_rad_s2[i] > 0.0 &&
             std::isfinite(limits.max_acceleration_rad_s2[i]);
  }
  const double T_max = std::max(limits.max_duration_s, limits.min_duration_s);
  if (!finite) {
    // Stand still where it is, as well as it can be said where that is.
    for (std::size_t j = 0; j < n_; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      start_q_[i] = std::isfinite(q0[i]) ? q0[i] : 0.0;
    }
    start_dq_.setZero();
    start_ddq_.setZero();
    fit(std::max(limits.min_duration_s, 1e-3), nullptr);
    return false;
  }
  start_q_ = q0;
  start_dq_ = dq0;
  start_ddq_ = ddq0;
  // Closed-form start (exact for a free end from q̈0 = 0): 3/2 |q̇0| / a_max; and the time the
  // start acceleration needs to come down, |q̈0| / a_max.
  double T = std::max(limits.min_duration_s, 1e-3);
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double a_max = limits.max_acceleration_rad_s2[i];
    T = std::max({T, 1.5 * std::abs(dq0[i]) / a_max, std::abs(ddq0[i]) / a_max});
  }
  const double T0 = std::min(T, T_max);
  for (T = T0;; T = std::min(1.1 * T, T_max)) {
    fit(T, q1);
    if (within(limits, true)) return true;
    if (T >= T_max) break;
  }
  if (q1 == nullptr) {
    // A stop that starts accelerating overshoots the velocity limit whatever its length (and a
    // longer one only carries its free end further): the shortest within the acceleration limit.
    for (T = T0;; T = std::min(1.1 * T, T_max)) {
      fit(T, q1);
      if (within(limits, false) || T >= T_max) return false;
    }
  }
  return false;  // planned at max_duration_s: the gentlest move to the given end
}

bool RestQuintic::plan_stop(const Eigen::Ref<const Eigen::VectorXd>& q0,
                            const Eigen::Ref<const Eigen::VectorXd>& dq0,
                            const Eigen::Ref<const Eigen::VectorXd>& ddq0,
                            const Limits& limits) noexcept {
  return plan(q0, dq0, ddq0, nullptr, limits);
}

bool RestQuintic::plan_to(const Eigen::Ref<const Eigen::VectorXd>& q0,
                          const Eigen::Ref<const Eigen::VectorXd>& dq0,
                          const Eigen::Ref<const Eigen::VectorXd>& ddq0,
                          const Eigen::Ref<const Eigen::VectorXd>& q1,
                          const Limits& limits) noexcept {
  // The end is copied into end_ first: q1 may be a view of anything, even of end_ itself.
  Eigen::VectorXd& target = end_;
  for (std::size_t j = 0; j < n_; ++j)
    target[static_cast<Eigen::Index>(j)] = q1[static_cast<Eigen::Index>(j)];
  return plan(q0, dq0, ddq0, &target, limits);
}

void RestQuintic::sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd,
                         Eigen::Ref<Eigen::VectorXd> dqd,
                         Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  if (t_s <= 0.0) {
    qd = start_q_;
    dqd = start_dq_;
    ddqd = start_ddq_;
    return;
  }
  if (t_s >= duration_s_) {
    qd = end_;
    dqd.setZero();
    ddqd.setZero();
    return;
  }
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    quintic_state(&coefficients_[6 * j], t_s, qd[i], dqd[i], ddqd[i]);
  }
}

}  // namespace ctracc::traj
