#pragma once
// The torque of teach (hand guiding, docs/OPERATIONS.md "Teach"): no reference, no law, the arm
// goes where a hand pushes it and stays where it is let go.
//
//   τ = G₀(q) − D q̇ + Σ walls
//
// G₀ is the nominal model's gravity torque (the caller computes it: model::Dynamics::gravity),
// D the joint damping. Beyond a soft limit (a wall) a spring and a damper push back:
// for d = q − upper > 0 (and likewise below lower),
//
//   τ_wall = −K d − B min(d / w, 1) q̇
//
// The spring is zero at the wall and the damper's share grows from zero over the depth w: τ is
// continuous in q and q̇ everywhere (never a jump, whichever way the arm crosses the wall). The
// damper acts both ways: let go inside the wall, the arm is not thrown back out by the spring. The
// guard's position limits stand behind the walls and latch a fault as ever.

#include <Eigen/Core>

namespace ctracc::control {

struct TeachTorqueOptions {
  Eigen::VectorXd damping_Nms;            ///< D, N·m·s/rad per joint (≥ 0)
  Eigen::VectorXd wall_lower_rad;         ///< per joint; −∞ = no wall
  Eigen::VectorXd wall_upper_rad;         ///< per joint; +∞ = no wall
  Eigen::VectorXd wall_stiffness_Nm_rad;  ///< K per joint (> 0)
  Eigen::VectorXd wall_damping_Nms;       ///< B per joint (≥ 0)
  double wall_damping_depth_rad = 0.002;  ///< w (> 0)
};

/// Why `options` cannot be used for `dof` joints ("" when they can): sizes, signs, walls in
/// order (lower < upper).
const char* teach_torque_options_problem(const TeachTorqueOptions& options, std::size_t dof,
                                         int* joint = nullptr);

/// rt-safe (no allocation): τ of teach for measured q, q̇ and the gravity torque g = G₀(q).
void teach_torque(const TeachTorqueOptions& options, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& dq,
                  const Eigen::Ref<const Eigen::VectorXd>& gravity,
                  Eigen::Ref<Eigen::VectorXd> tau) noexcept;

}  // namespace ctracc::control
