#pragma once
// External disturbance torque of the "true" plant, the other part of F in (1): a sum of
// sinusoids per joint. Section 4's payload is δ(t) = [10 sin t, 10 cos t]ᵀ N·m, i.e. joint 1:
// 10 sin(t), joint 2: 10 sin(t + π/2).

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace ctracc::sim {

struct DisturbanceTerm {
  std::size_t joint = 0;
  double amplitude_Nm = 0.0;
  double angular_frequency_rad_s = 0.0;
  double phase_rad = 0.0;  ///< term = amplitude sin(ω t + phase)
};

/// A torque from outside on one joint over a time window, e.g. a hand pushing the arm in teach:
/// it acts with τ (towards positive q for a positive torque_Nm), on [start_s, end_s) of plant
/// time.
struct ExternalTorque {
  std::size_t joint = 0;
  double torque_Nm = 0.0;
  double start_s = 0.0;
  double end_s = 0.0;
};

struct DisturbanceOptions {
  std::vector<DisturbanceTerm> terms;
  std::vector<ExternalTorque> pushes;
};

/// rt-safe: Σ amplitude sin(ω t + phase) per joint, less the external torques acting at t (F
/// opposes τ in (1)), into `out` (zeroed first). No allocation.
void disturbance_torque(const DisturbanceOptions& options, double t_s,
                        Eigen::Ref<Eigen::VectorXd> out);

/// The payload disturbance of the paper's Section 4 for a two-joint arm.
DisturbanceOptions paper_payload_disturbance();

}  // namespace ctracc::sim
