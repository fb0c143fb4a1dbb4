#pragma once
// The smooth approach move (docs/ARCHITECTURE.md, "Limits on every reference"): per joint a quintic
// polynomial from a start state (position, velocity, acceleration) to a goal state in a common
// duration T, so that all joints arrive together. Rest to rest it is the minimum-jerk profile
//   q(s) = q0 + Δ (10 s³ − 15 s⁴ + 6 s⁵),  s = t / T,
// whose peak velocity is 15/8 · Δ/T (at s = 1/2) and peak acceleration 10/√3 · Δ/T²
// (at s = 1/2 ∓ √3/6); T is then the closed-form minimum over the joints
//   T = max_j max(15 |Δ_j| / (8 v_max,j), sqrt(10 |Δ_j| / (√3 a_max,j))).
// When the goal has a velocity or acceleration (a trajectory that starts moving), the quintic also
// matches them; there is no closed form for its peaks, so T is the shortest duration found by
// doubling then bisection whose exact peaks (from the roots of the polynomial's derivatives)
// respect every limit. Either way T >= min_duration_s.

#include <cstddef>
#include <vector>

#include "ctracc/traj/reference.hpp"

namespace ctracc::traj {

/// Position, velocity and acceleration of every joint at one end of a move.
struct MoveBoundary {
  Eigen::VectorXd q;    ///< rad (m)
  Eigen::VectorXd dq;   ///< rad/s (m/s)
  Eigen::VectorXd ddq;  ///< rad/s² (m/s²)
  /// The state of a robot standing still at q.
  static MoveBoundary at_rest(const Eigen::VectorXd& q);
};

/// Options of the approach move: limits per joint (one value = the same for every joint).
struct QuinticMoveOptions {
  std::vector<double> max_velocity_rad_s{0.5};       ///< > 0, rad/s (m/s)
  std::vector<double> max_acceleration_rad_s2{1.0};  ///< > 0, rad/s² (m/s²)
  double min_duration_s = 0.1;                       ///< shortest move, even for a tiny step
  double max_duration_s = 600.0;                     ///< refuse a move that would take longer
};

/// Peak |q̇| and |q̈| of one joint's quintic over [0, T].
struct QuinticPeaks {
  double velocity = 0.0;
  double acceleration = 0.0;
};

/// Quintic from `start` to `goal` over duration_s(); before 0 it reports the start state, after
/// duration_s() the goal position at rest.
class QuinticMove final : public Reference {
 public:
  using Options = QuinticMoveOptions;

  /// Plans the shortest duration that respects the limits (see the file comment). Throws
  /// TrajectoryError naming the joint: sizes that differ, non-finite values, non-positive limits,
  /// a boundary velocity or acceleration above its limit, or no duration up to max_duration_s.
  QuinticMove(const MoveBoundary& start, const MoveBoundary& goal, const Options& options);
  /// A move of a given duration (> 0), limits not checked.
  QuinticMove(const MoveBoundary& start, const MoveBoundary& goal, double duration_s);

  std::size_t dof() const noexcept override { return dof_; }
  void sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
              Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept override;  // rt-safe
  double duration_s() const noexcept override { return duration_s_; }

  /// Exact peaks of joint j over the move.
  QuinticPeaks peaks(std::size_t joint) const noexcept { return peaks_[joint]; }

 private:
  void fit(double duration_s);

  std::size_t dof_;
  MoveBoundary start_;
  MoveBoundary goal_;
  double duration_s_ = 0.0;
  std::vector<double> coefficients_;  // 6 per joint, in powers of t: q = Σ c_k t^k
  std::vector<QuinticPeaks> peaks_;
};

/// Coefficients c0..c5 (powers of t) of the quintic with the given boundary values at 0 and T.
void quintic_coefficients(double q0, double v0, double a0, double q1, double v1, double a1,
                          double T, double c[6]) noexcept;

/// rt-safe: position, velocity and acceleration of the quintic c (powers of t) at t.
void quintic_state(const double c[6], double t, double& q, double& v, double& a) noexcept;

/// Exact peak |velocity| and |acceleration| of the quintic c over [0, T].
QuinticPeaks quintic_peaks(const double c[6], double T) noexcept;

}  // namespace ctracc::traj
