#include "ctracc/sim/disturbance.hpp"

#include <cmath>

namespace ctracc::sim {

void disturbance_torque(const DisturbanceOptions& options, double t_s,
                        Eigen::Ref<Eigen::VectorXd> out) {
  out.setZero();
  for (const DisturbanceTerm& term : options.terms) {
    out[static_cast<Eigen::Index>(term.joint)] +=
        term.amplitude_Nm * std::sin(term.angular_frequency_rad_s * t_s + term.phase_rad);
  }
  for (const ExternalTorque& push : options.pushes) {
    if (t_s >= push.start_s && t_s < push.end_s)
      out[static_cast<Eigen::Index>(push.joint)] -= push.torque_Nm;
  }
}

DisturbanceOptions paper_payload_disturbance() {
  // δ(t) = [10 sin t, 10 cos t]ᵀ, with cos t = sin(t + π/2).
  return DisturbanceOptions{{{0, 10.0, 1.0, 0.0}, {1, 10.0, 1.0, M_PI / 2}}, {}};
}

}  // namespace ctracc::sim
