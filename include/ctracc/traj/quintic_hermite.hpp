#pragma once
// Piecewise quintic through knots where the value, first and second derivative are all given
// (a trajectory file with q, q̇ and q̈ columns, docs/OPERATIONS.md "play"): on each interval the
// quintic that meets the six values at its two ends, so the curve is C² and passes through every
// given velocity and acceleration exactly, where a cubic spline would compute its own.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace ctracc::traj {

class QuinticHermite {
 public:
  /// `knots`: strictly increasing times (at least 2); `q`, `dq`, `ddq`: knots × channels, finite.
  /// Throws TrajectoryError naming the first problem.
  QuinticHermite(std::vector<double> knots, Eigen::MatrixXd q, Eigen::MatrixXd dq,
                 Eigen::MatrixXd ddq);

  std::size_t channels() const noexcept { return static_cast<std::size_t>(q_.cols()); }
  double t_begin() const noexcept { return knots_.front(); }
  double t_end() const noexcept { return knots_.back(); }

  /// rt-safe: value, first and second derivative of every channel at t, t clamped into
  /// [t_begin, t_end] (the ends' given values).
  void evaluate(double t, Eigen::Ref<Eigen::VectorXd> value, Eigen::Ref<Eigen::VectorXd> first,
                Eigen::Ref<Eigen::VectorXd> second) const noexcept;

 private:
  std::vector<double> knots_;
  Eigen::MatrixXd q_, dq_, ddq_;
};

}  // namespace ctracc::traj
