#pragma once
// The "true" robot of the simulations: its own URDF (not the controller's nominal one),
// friction and disturbance (F of (1)), integrated with classical RK4 at a fixed sub-step while
// the commanded torque is held constant over a control period (zero-order hold).

#include <Eigen/Core>
#include <limits>
#include <stdexcept>

#include "ctracc/model/dynamics.hpp"
#include "ctracc/sim/disturbance.hpp"
#include "ctracc/sim/encoder_model.hpp"
#include "ctracc/sim/friction.hpp"

namespace ctracc::sim {

struct PlantOptions {
  FrictionOptions friction;
  DisturbanceOptions disturbance;
  EncoderOptions encoder;
  int substeps = 10;  ///< RK4 steps per control period (≥ 1)
};

/// Thrown at construction for inconsistent options (sizes, negative coefficients, …).
class PlantError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The plant D(q) q̈ + C(q, q̇) q̇ + G(q) + F(q, q̇, t) = τ. After construction every method
/// is rt-safe (no allocation).
class Plant {
 public:
  Plant(model::Chain true_robot, PlantOptions options);

  std::size_t dof() const { return dynamics_.dof(); }
  const PlantOptions& options() const { return options_; }

  /// rt-safe: sets the state and the time.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& dq, double t_s = 0.0);

  /// rt-safe: advances by dt with τ held; returns false (state unchanged) if the dynamics became
  /// singular or the state non-finite.
  bool step(const Eigen::Ref<const Eigen::VectorXd>& tau, double dt_s);

  double time() const { return t_; }
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& dq() const { return dq_; }

  /// rt-safe: the encoder's view of the current state.
  void measure(Eigen::Ref<Eigen::VectorXd> q_measured, Eigen::Ref<Eigen::VectorXd> dq_measured);

 private:
  // rt-safe: q̈ = D⁻¹ (τ − h − F) at (q, q̇, t) into ddq.
  bool acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& dq, double t,
                    const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::VectorXd& ddq);

  model::Dynamics dynamics_;
  PlantOptions options_;
  EncoderModel encoder_;
  double t_ = 0.0;
  Eigen::VectorXd q_, dq_;
  // RK4 stages (velocities v2..v4, accelerations a1..a4) and scratch, preallocated.
  Eigen::VectorXd q_next_, dq_next_, stage_q_, v2_, v3_, v4_, a1_, a2_, a3_, a4_, net_, f_;
  // δ(t) of the last time asked for: RK4's stages 2 and 3 (and a step's last stage and the
  // next step's first) evaluate it at the same time.
  Eigen::VectorXd disturbance_;
  double disturbance_t_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace ctracc::sim
