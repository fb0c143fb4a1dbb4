#include "ctracc/traj/quintic_move.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {

namespace {

double velocity_at(const double c[6], double t) noexcept {
  return c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5])));
}
double acceleration_at(const double c[6], double t) noexcept {
  return 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5]));
}

// Real roots of A x² + B x + C in (0, T), numerically stable; a vanishing A degrades to linear.
int roots_in(double A, double B, double C, double T, double out[2]) noexcept {
  int n = 0;
  auto keep = [&](double x) {
    if (x > 0.0 && x < T) {
      out[n++] = x;
    }
  };
  const double scale = std::abs(B) * T + std::abs(C);
  if (std::abs(A) * T * T <= 1e-14 * scale) {
    if (std::abs(B) * T > 1e-14 * std::abs(C)) {
      keep(-C / B);
    }
    return n;
  }
  const double disc = B * B - 4 * A * C;
  if (disc < 0.0) {
    return 0;
  }
  const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  keep(q / A);
  if (q != 0.0) {
    keep(C / q);
  }
  return n;
}

}  // namespace

void quintic_coefficients(double q0, double v0, double a0, double q1, double v1, double a1,
                          double T, double c[6]) noexcept {
  // Solving q(T) = q1, q'(T) = v1, q''(T) = a1 for c3..c5 with c0..c2 fixed by the start.
  const double d = q1 - q0;
  const double T2 = T * T, T3 = T2 * T;
  c[0] = q0;
  c[1] = v0;
  c[2] = 0.5 * a0;
  c[3] = (20 * d - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T3);
  c[4] = (-30 * d + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T3 * T);
  c[5] = (12 * d - 6 * (v1 + v0) * T + (a1 - a0) * T2) / (2 * T3 * T2);
}

void quintic_state(const double c[6], double t, double& q, double& v, double& a) noexcept {
  q = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
  v = velocity_at(c, t);
  a = acceleration_at(c, t);
}

QuinticPeaks quintic_peaks(const double c[6], double T) noexcept {
  QuinticPeaks peaks;
  auto see = [&](double t) {
    peaks.velocity = std::max(peaks.velocity, std::abs(velocity_at(c, t)));
    peaks.acceleration = std::max(peaks.acceleration, std::abs(acceleration_at(c, t)));
  };
  see(0.0);
  see(T);
  // |q''| peaks where the jerk 6 c3 + 24 c4 t + 60 c5 t² vanishes.
  double jerk_roots[2];
  const int nj = roots_in(60 * c[5], 24 * c[4], 6 * c[3], T, jerk_roots);
  if (nj == 2 && jerk_roots[1] < jerk_roots[0]) {
    std::swap(jerk_roots[0], jerk_roots[1]);
  }
  for (int i = 0; i < nj; ++i) {
    see(jerk_roots[i]);
  }
  // |q'| peaks where q'' vanishes. q'' is monotone between consecutive jerk roots, so each such
  // piece holds at most one root, found by bisection when q'' changes sign across it.
  double breaks[4] = {0.0, 0.0, 0.0, 0.0};
  int nb = 0;
  breaks[nb++] = 0.0;
  for (int i = 0; i < nj; ++i) {
    breaks[nb++] = jerk_roots[i];
  }
  breaks[nb++] = T;
  for (int i = 0; i + 1 < nb; ++i) {
    double lo = breaks[i], hi = breaks[i + 1];
    double a_lo = acceleration_at(c, lo);
    const double a_hi = acceleration_at(c, hi);
    if ((a_lo > 0.0) == (a_hi > 0.0) && a_lo != 0.0 && a_hi != 0.0) {
      continue;
    }
    for (int k = 0; k < 200 && hi - lo > 1e-15 * T; ++k) {
      const double mid = 0.5 * (lo + hi);
      const double a_mid = acceleration_at(c, mid);
      if ((a_mid > 0.0) == (a_lo > 0.0)) {
        lo = mid;
        a_lo = a_mid;
      } else {
        hi = mid;
      }
    }
    see(0.5 * (lo + hi));
  }
  return peaks;
}

MoveBoundary MoveBoundary::at_rest(const Eigen::VectorXd& q) {
  return MoveBoundary{q, Eigen::VectorXd::Zero(q.size()), Eigen::VectorXd::Zero(q.size())};
}

namespace {

void check_boundary(const MoveBoundary& b, const char* which, std::size_t dof) {
  const auto n = static_cast<Eigen::Index>(dof);
  if (b.q.size() != n || b.dq.size() != n || b.ddq.size() != n) {
    throw TrajectoryError(std::string("approach move: ") + which + " state has " +
                          std::to_string(b.q.size()) + "/" + std::to_string(b.dq.size()) + "/" +
                          std::to_string(b.ddq.size()) + " entries (q/dq/ddq), expected " +
                          std::to_string(dof));
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!std::isfinite(b.q[j]) || !std::isfinite(b.dq[j]) || !std::isfinite(b.ddq[j])) {
      throw TrajectoryError(std::string("approach move: ") + which + " state of joint " +
                            std::to_string(j + 1) + " is not finite");
    }
  }
}

std::vector<double> per_joint(const std::vector<double>& values, const char* name,
                              std::size_t dof) {
  if (values.size() != 1 && values.size() != dof) {
    throw TrajectoryError(std::string("approach ") + name + ": " + std::to_string(values.size()) +
                          " values for " + std::to_string(dof) +
                          " joints (give one, or one per joint)");
  }
  std::vector<double> out(dof, values.front());
  for (std::size_t j = 0; j < values.size(); ++j) {
    if (!std::isfinite(values[j]) || values[j] <= 0.0) {
      std::ostringstream msg;
      msg << "approach " << name << "[" << j + 1 << "] = " << values[j] << ": must be > 0";
      throw TrajectoryError(msg.str());
    }
    out[j] = values[j];
  }
  return out;
}

}  // namespace

QuinticMove::QuinticMove(const MoveBoundary& start, const MoveBoundary& goal, double duration_s)
    : dof_(static_cast<std::size_t>(start.q.size())), start_(start), goal_(goal) {
  if (dof_ == 0) {
    throw TrajectoryError("approach move: no joints");
  }
  check_boundary(start, "start", dof_);
  check_boundary(goal, "goal", dof_);
  if (!std::isfinite(duration_s) || duration_s <= 0.0) {
    throw TrajectoryError("approach move: duration must be > 0");
  }
  fit(duration_s);
}

QuinticMove::QuinticMove(const MoveBoundary& start, const MoveBoundary& goal,
                         const Options& options)
    : dof_(static_cast<std::size_t>(start.q.size())), start_(start), goal_(goal) {
  if (dof_ == 0) {
    throw TrajectoryError("approach move: no joints");
  }
  check_boundary(start, "start", dof_);
  check_boundary(goal, "goal", dof_);
  const std::vector<double> v_max =
      per_joint(options.max_velocity_rad_s, "max_velocity_rad_s", dof_);
  const std::vector<double> a_max =
      per_joint(options.max_acceleration_rad_s2, "max_acceleration_rad_s2", dof_);
  if (!std::isfinite(options.min_duration_s) || options.min_duration_s <= 0.0 ||
      !std::isfinite(options.max_duration_s) || options.max_duration_s < options.min_duration_s) {
    std::ostringstream msg;
    msg << "approach min_duration_s " << options.min_duration_s << ", max_duration_s "
        << options.max_duration_s << ": need 0 < min <= max";
    throw TrajectoryError(msg.str());
  }
  bool at_rest = true;
  for (std::size_t j = 0; j < dof_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    for (const MoveBoundary* b : {&start, &goal}) {
      const char* which = b == &start ? "the measured" : "the trajectory's start";
      if (std::abs(b->dq[i]) > v_max[j] || std::abs(b->ddq[i]) > a_max[j]) {
        std::ostringstream msg;
        msg << "approach: joint " << j + 1 << " must move at " << which << " velocity " << b->dq[i]
            << " rad/s and acceleration " << b->ddq[i] << " rad/s², beyond its limits " << v_max[j]
            << " rad/s, " << a_max[j] << " rad/s²";
        throw TrajectoryError(msg.str());
      }
      at_rest = at_rest && b->dq[i] == 0.0 && b->ddq[i] == 0.0;
    }
  }
  // Relative slack for rounding when a peak sits exactly on its limit (closed-form T).
  constexpr double kSlack = 1e-9;
  auto worst_joint = [&](double T) -> std::size_t {  // dof_ when every joint is within limits
    double c[6];
    for (std::size_t j = 0; j < dof_; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      quintic_coefficients(start.q[i], start.dq[i], start.ddq[i], goal.q[i], goal.dq[i],
                           goal.ddq[i], T, c);
      const QuinticPeaks p = quintic_peaks(c, T);
      if (p.velocity > v_max[j] * (1 + kSlack) || p.acceleration > a_max[j] * (1 + kSlack)) {
        return j;
      }
    }
    return dof_;
  };

  double closed_form = 0.0;  // the rest-to-rest minimum (a lower bound guess otherwise)
  for (std::size_t j = 0; j < dof_; ++j) {
    const double delta =
        std::abs(goal.q[static_cast<Eigen::Index>(j)] - start.q[static_cast<Eigen::Index>(j)]);
    closed_form = std::max({closed_form, 15.0 * delta / (8.0 * v_max[j]),
                            std::sqrt(10.0 * delta / (std::sqrt(3.0) * a_max[j]))});
  }
  double T = std::max(options.min_duration_s, closed_form);
  if (!at_rest && worst_joint(options.min_duration_s) != dof_) {
    // Doubling to a feasible duration, then bisection between an infeasible and a feasible one;
    // the result is always a duration that was checked feasible.
    double lo = options.min_duration_s;
    double hi = T;
    while (worst_joint(hi) != dof_) {
      lo = hi;
      if (hi >= options.max_duration_s) {
        const std::size_t j = worst_joint(options.max_duration_s);
        const auto i = static_cast<Eigen::Index>(j);
        std::ostringstream msg;
        msg << "approach: no duration up to max_duration_s " << options.max_duration_s
            << " s keeps joint " << j + 1 << " within " << v_max[j] << " rad/s and " << a_max[j]
            << " rad/s² while reaching the trajectory's start (q " << goal.q[i] << " rad, dq "
            << goal.dq[i] << " rad/s, ddq " << goal.ddq[i] << " rad/s²)";
        throw TrajectoryError(msg.str());
      }
      hi = std::min(2.0 * hi, options.max_duration_s);
    }
    for (int k = 0; k < 200 && hi - lo > 1e-9 * hi; ++k) {
      const double mid = 0.5 * (lo + hi);
      (worst_joint(mid) == dof_ ? hi : lo) = mid;
    }
    T = hi;
  } else if (!at_rest) {
    T = options.min_duration_s;
  }
  if (T > options.max_duration_s) {
    std::ostringstream msg;
    msg << "approach: the move needs " << T << " s within its limits, beyond max_duration_s "
        << options.max_duration_s << " s";
    throw TrajectoryError(msg.str());
  }
  fit(T);
}

void QuinticMove::fit(double duration_s) {
  duration_s_ = duration_s;
  coefficients_.assign(6 * dof_, 0.0);
  peaks_.assign(dof_, QuinticPeaks{});
  for (std::size_t j = 0; j < dof_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    double* c = &coefficients_[6 * j];
    quintic_coefficients(start_.q[i], start_.dq[i], start_.ddq[i], goal_.q[i], goal_.dq[i],
                         goal_.ddq[i], duration_s, c);
    peaks_[j] = quintic_peaks(c, duration_s);
  }
}

void QuinticMove::sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd,
                         Eigen::Ref<Eigen::VectorXd> dqd,
                         Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  if (t_s < 0.0) {
    qd = start_.q;
    dqd = start_.dq;
    ddqd = start_.ddq;
    return;
  }
  if (t_s > duration_s_) {
    qd = goal_.q;
    dqd.setZero();
    ddqd.setZero();
    return;
  }
  for (std::size_t j = 0; j < dof_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    quintic_state(&coefficients_[6 * j], t_s, qd[i], dqd[i], ddqd[i]);
  }
}

}  // namespace ctracc::traj
