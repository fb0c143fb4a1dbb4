#pragma once
// Interpolating cubic spline through (t_i, y_i) for several channels sharing the knots: C² (value,
// slope and curvature continuous at every knot). Used by CsvReference to derive velocity and
// acceleration from sampled positions. Fitting (construction) solves the sparse linear system of
// the knot slopes; evaluation is a binary search and a Horner step, rt-safe.
//
// End conditions:
// - kNotAKnot: the third derivative is continuous at the second and the second-to-last knot, so
//   the first two and the last two segments are one cubic each; reproduces every cubic polynomial
//   exactly (with 3 knots: the parabola through them; with 2: the line).
// - kNatural: zero second derivative at both ends; reproduces lines.
// - kClampedAtRest: zero slope at both ends (starts and ends at rest).
// - kPeriodic: the last value equals the first (required), and slope and curvature at the last
//   knot equal those at the first, so that the spline repeated with period t_end − t_begin is C²
//   across the wrap too (at least 3 knots).

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace ctracc::traj {

enum class SplineEnd { kNotAKnot, kNatural, kClampedAtRest, kPeriodic };

/// C² cubic spline of several channels over shared knots.
class CubicSpline {
 public:
  /// `knots`: strictly increasing times (at least 2); `values`: knots × channels. Throws
  /// TrajectoryError when the knots are too few or not strictly increasing, or sizes differ;
  /// kPeriodic also when there are fewer than 3 knots or a last value differs from its first.
  CubicSpline(std::vector<double> knots, const Eigen::MatrixXd& values, SplineEnd end);

  std::size_t channels() const noexcept { return channels_; }
  std::size_t knot_count() const noexcept { return knots_.size(); }
  double t_begin() const noexcept { return knots_.front(); }
  double t_end() const noexcept { return knots_.back(); }

  /// rt-safe: value, first and second derivative of every channel at t. Outside [t_begin, t_end]
  /// the end segments' cubics are extrapolated (callers decide what happens beyond the ends).
  void evaluate(double t, Eigen::Ref<Eigen::VectorXd> value, Eigen::Ref<Eigen::VectorXd> first,
                Eigen::Ref<Eigen::VectorXd> second) const noexcept;

  /// The knot slopes of one channel (dy/dt at each knot), for tests and diagnostics.
  Eigen::VectorXd knot_slopes(std::size_t channel) const;

 private:
  std::size_t segment(double t) const noexcept;

  std::vector<double> knots_;
  std::size_t channels_;
  // Per segment i and channel c, p(τ) = c0 + c1 τ + c2 τ² + c3 τ³ with τ = t − t_i, stored at
  // coefficients_[(i * channels_ + c) * 4 + k].
  std::vector<double> coefficients_;
};

}  // namespace ctracc::traj
