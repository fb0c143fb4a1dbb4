#pragma once
// A move from the reference's state now (a running move's velocity and acceleration included) to
// rest at a target, within the motion limits, whatever that state (docs/ARCHITECTURE.md,
// "Limits on every reference"). The direct quintic (RestQuintic::plan_to) when one keeps within
// the limits at some duration; else, when the start's acceleration makes every duration break
// them (short ones the acceleration limit, long ones the velocity limit, which the start's
// acceleration carries on growing), a stop to rest first, as `hold` plans it
// (RestQuintic::plan_stop), then the quintic from there. Both pieces end at rest with zero
// acceleration, so the reference is C² through the junction: no jump, ever.

#include "ctracc/traj/rest_quintic.hpp"

namespace ctracc::traj {

class MoveViaRest final : public Reference {
 public:
  explicit MoveViaRest(std::size_t dof);

  /// rt-safe: the move within `limits`; where the direct quintic cannot keep within them, a stop
  /// within `stop_limits` (the motion limits `hold` stops with, so that lower limits asked of a
  /// move do not make its stop longer and farther) and the move from there. `stop_limits` null
  /// (a move of a given duration): the direct quintic only. False when no plan keeps within the
  /// limits (then this object is not to be used), or an input is not finite.
  bool plan_to(const Eigen::Ref<const Eigen::VectorXd>& q0,
               const Eigen::Ref<const Eigen::VectorXd>& dq0,
               const Eigen::Ref<const Eigen::VectorXd>& ddq0,
               const Eigen::Ref<const Eigen::VectorXd>& target, const RestQuinticLimits& limits,
               const RestQuinticLimits* stop_limits) noexcept;

  /// The last plan stops first (0 s when it goes directly).
  double stop_duration_s() const noexcept { return stop_s_; }

  std::size_t dof() const noexcept override { return move_.dof(); }
  void sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
              Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept override;
  double duration_s() const noexcept override { return stop_s_ + move_.duration_s(); }

 private:
  RestQuintic stop_, move_;
  Eigen::VectorXd zeros_;
  double stop_s_ = 0.0;
};

}  // namespace ctracc::traj
