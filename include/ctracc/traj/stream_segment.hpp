#pragma once
// One interval of a setpoint stream (docs/STREAMING.md, "What the daemon does with the samples"):
// a quintic from the reference's state at the tick a sample arrives (position, velocity,
// acceleration) to the sample's (q, q̇, q̈) one client interval h later, so that the desired
// position, velocity and acceleration stay continuous whatever the client sends. Past h (the
// next sample is late) it goes on at the sample's velocity, with zero acceleration, until the
// loop plans the next interval or the stream times out.
//
// Planned and sampled in the tick: every method is rt-safe (preallocated, no throw).

#include <Eigen/Core>
#include <cstddef>
#include <optional>

#include "ctracc/traj/reference.hpp"
#include "ctracc/traj/reference_limits.hpp"

namespace ctracc::traj {

class StreamSegment final : public Reference {
 public:
  /// Preallocates for `dof` joints; stands still at 0 until planned.
  explicit StreamSegment(std::size_t dof);

  /// rt-safe: the quintic from (q0, dq0, ddq0) at t = 0 to (q1, dq1, ddq1) at t = h_s (> 0).
  void plan(const Eigen::Ref<const Eigen::VectorXd>& q0,
            const Eigen::Ref<const Eigen::VectorXd>& dq0,
            const Eigen::Ref<const Eigen::VectorXd>& ddq0,
            const Eigen::Ref<const Eigen::VectorXd>& q1,
            const Eigen::Ref<const Eigen::VectorXd>& dq1,
            const Eigen::Ref<const Eigen::VectorXd>& ddq1, double h_s) noexcept;

  /// rt-safe: the first place in [0, h] where the planned quintic leaves `limits` (checked at
  /// both ends and kChecks - 1 instants between them), or nullopt. `limits` must have dof()
  /// entries.
  std::optional<LimitBreach> first_breach(const ReferenceLimits& limits) const noexcept;
  static constexpr int kChecks = 16;

  std::size_t dof() const noexcept override { return static_cast<std::size_t>(c_.rows()); }
  void sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
              Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept override;
  /// +inf: past h it goes on at constant velocity (the stream's timeout ends it).
  double duration_s() const noexcept override;
  double interval_s() const noexcept { return h_s_; }

 private:
  Eigen::MatrixXd c_;  // dof x 6: the quintic's coefficients c0 … c5 in powers of t
  double h_s_ = 1.0;
};

}  // namespace ctracc::traj
