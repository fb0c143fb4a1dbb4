#pragma once
// A quintic per joint from a moving state (q, q̇, q̈) to rest, every joint arriving together,
// planned inside the tick: preallocated at construction, plan() allocates nothing and throws
// nothing. Two uses: the deceleration of a stop (disable, SIGTERM, hold, a stream that stalls),
// whose end position is left free, and the blend that carries the difference between one
// reference and the next down to zero, whose end is given.
//
// With a free end the rest position is q_f = q0 + q̇0 T/2 + q̈0 T²/12, which makes the quintic a
// quartic (its t⁵ term vanishes); from q̈0 = 0 the velocity is then the smoothstep
// q̇0 (1 − 3 s² + 2 s³), s = t/T: monotone, its peak deceleration 3/2 |q̇0|/T at s = 1/2. T starts
// at the largest of min_duration_s and that closed form over the joints and grows by 10 % until
// every joint's exact peaks (quintic_peaks) are within its limits; a start velocity or
// acceleration already above a limit raises that joint's limit to it (it cannot be undone at
// t = 0, and the plan must not go beyond it).

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "ctracc/traj/reference.hpp"

namespace ctracc::traj {

struct RestQuinticLimits {
  Eigen::VectorXd max_velocity_rad_s;       ///< > 0 per joint (may be +inf)
  Eigen::VectorXd max_acceleration_rad_s2;  ///< > 0 per joint, finite
  double min_duration_s = 0.05;
  double max_duration_s = 60.0;
};

class RestQuintic final : public Reference {
 public:
  using Limits = RestQuinticLimits;

  /// Preallocates for `dof` joints; stands still at 0 until planned.
  explicit RestQuintic(std::size_t dof);

  /// rt-safe: from (q0, dq0, ddq0) to rest at a free position (a stop). False when no duration up
  /// to max_duration_s keeps the peaks within the limits (a start that accelerates beyond the
  /// velocity limit: it is then the shortest plan within the acceleration limit), or when an
  /// input is not finite (it then stands still at q0 where q0 is finite, else at 0).
  bool plan_stop(const Eigen::Ref<const Eigen::VectorXd>& q0,
                 const Eigen::Ref<const Eigen::VectorXd>& dq0,
                 const Eigen::Ref<const Eigen::VectorXd>& ddq0, const Limits& limits) noexcept;
  /// rt-safe: from (q0, dq0, ddq0) to rest at q1. False when no duration up to max_duration_s
  /// keeps within the limits (it is then planned at max_duration_s, the gentlest) or an input is
  /// not finite (as plan_stop).
  bool plan_to(const Eigen::Ref<const Eigen::VectorXd>& q0,
               const Eigen::Ref<const Eigen::VectorXd>& dq0,
               const Eigen::Ref<const Eigen::VectorXd>& ddq0,
               const Eigen::Ref<const Eigen::VectorXd>& q1, const Limits& limits) noexcept;

  std::size_t dof() const noexcept override { return n_; }
  /// rt-safe; before 0 the start state, after duration_s() the end position at rest.
  void sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
              Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept override;
  double duration_s() const noexcept override { return duration_s_; }
  /// The position it comes to rest at.
  const Eigen::VectorXd& end_position() const noexcept { return end_; }

 private:
  bool plan(const Eigen::Ref<const Eigen::VectorXd>& q0,
            const Eigen::Ref<const Eigen::VectorXd>& dq0,
            const Eigen::Ref<const Eigen::VectorXd>& ddq0, const Eigen::VectorXd* q1,
            const Limits& limits) noexcept;
  void fit(double T, const Eigen::VectorXd* q1) noexcept;
  bool within(const Limits& limits, bool velocity_too) const noexcept;

  std::size_t n_;
  Eigen::VectorXd start_q_, start_dq_, start_ddq_, end_;
  std::vector<double> coefficients_;  // 6 per joint, powers of t
  double duration_s_ = 0.0;
};

}  // namespace ctracc::traj
