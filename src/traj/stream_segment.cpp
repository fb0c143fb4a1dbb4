#include "ctracc/traj/stream_segment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ctracc::traj {

StreamSegment::StreamSegment(std::size_t dof)
    : c_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(dof), 6)) {}

void StreamSegment::plan(const Eigen::Ref<const Eigen::VectorXd>& q0,
                         const Eigen::Ref<const Eigen::VectorXd>& dq0,
                         const Eigen::Ref<const Eigen::VectorXd>& ddq0,
                         const Eigen::Ref<const Eigen::VectorXd>& q1,
                         const Eigen::Ref<const Eigen::VectorXd>& dq1,
                         const Eigen::Ref<const Eigen::VectorXd>& ddq1, double h_s) noexcept {
  h_s_ = h_s;
  const double h = h_s, h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
  for (Eigen::Index i = 0; i < c_.rows(); ++i) {
    // The quintic with p(0) = q0, p'(0) = dq0, p''(0) = ddq0, p(h) = q1, p'(h) = dq1,
    // p''(h) = ddq1: the six boundary conditions solved for c3, c4, c5 in closed form.
    const double d = q1[i] - q0[i];
    c_(i, 0) = q0[i];
    c_(i, 1) = dq0[i];
    c_(i, 2) = 0.5 * ddq0[i];
    c_(i, 3) = (20.0 * d - (8.0 * dq1[i] + 12.0 * dq0[i]) * h - (3.0 * ddq0[i] - ddq1[i]) * h2) /
               (2.0 * h3);
    c_(i, 4) =
        (-30.0 * d + (14.0 * dq1[i] + 16.0 * dq0[i]) * h + (3.0 * ddq0[i] - 2.0 * ddq1[i]) * h2) /
        (2.0 * h4);
    c_(i, 5) = (12.0 * d - 6.0 * (dq1[i] + dq0[i]) * h + (ddq1[i] - ddq0[i]) * h2) / (2.0 * h5);
  }
}

void StreamSegment::sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd,
                           Eigen::Ref<Eigen::VectorXd> dqd,
                           Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  const double t = std::max(t_s, 0.0);
  const double s = std::min(t, h_s_);  // past h: constant velocity from the end state
  const double past = t - s;
  for (Eigen::Index i = 0; i < c_.rows(); ++i) {
    const auto c = c_.row(i);
    const double p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    const double v = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
    const double a = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
    qd[i] = p + v * past;
    dqd[i] = v;
    ddqd[i] = past > 0.0 ? 0.0 : a;
  }
}

double StreamSegment::duration_s() const noexcept {
  return std::numeric_limits<double>::infinity();
}

std::optional<LimitBreach> StreamSegment::first_breach(
    const ReferenceLimits& limits) const noexcept {
  using Q = LimitBreach::Quantity;
  for (int k = 0; k <= kChecks; ++k) {
    const double s = h_s_ * static_cast<double>(k) / kChecks;
    for (Eigen::Index i = 0; i < c_.rows(); ++i) {
      const auto c = c_.row(i);
      const double p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
      const double v =
          c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
      const double a = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
      const auto joint = static_cast<std::size_t>(i);
      // NaN compares false both ways: !(within) catches it.
      if (!(p >= limits.position_lower_rad[i]))
        return LimitBreach{joint, s, Q::kPosition, p, limits.position_lower_rad[i]};
      if (!(p <= limits.position_upper_rad[i]))
        return LimitBreach{joint, s, Q::kPosition, p, limits.position_upper_rad[i]};
      if (!(std::abs(v) <= limits.max_velocity_rad_s[i]))
        return LimitBreach{joint, s, Q::kVelocity, v, limits.max_velocity_rad_s[i]};
      if (!(std::abs(a) <= limits.max_acceleration_rad_s2[i]))
        return LimitBreach{joint, s, Q::kAcceleration, a, limits.max_acceleration_rad_s2[i]};
    }
  }
  return std::nullopt;
}

}  // namespace ctracc::traj
