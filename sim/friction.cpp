#include "ctracc/sim/friction.hpp"

#include <cmath>

namespace ctracc::sim {

namespace {

// tanh x = sgn x (1 − e^(−2|x|)) / (1 + e^(−2|x|)): exp is several times cheaper than glibc's
// tanh (which goes through expm1), and the simulated plant evaluates this four times per RK4
// sub-step. Near 0 the subtraction costs relative accuracy, but the absolute error stays at
// about 1e-16, i.e. 1e-14 N·m of a Coulomb friction of 80 N·m.
double smooth_sign(double x) noexcept {
  const double e = std::exp(-2.0 * std::abs(x));
  return std::copysign((1.0 - e) / (1.0 + e), x);
}

}  // namespace

void friction_torque(const FrictionOptions& options, const Eigen::Ref<const Eigen::VectorXd>& dq,
                     Eigen::Ref<Eigen::VectorXd> out) {
  for (Eigen::Index i = 0; i < dq.size(); ++i) {
    const double v = dq[i];
    const double sign = options.sign == SignModel::kSmooth
                            ? smooth_sign(v / options.smooth_velocity_rad_s)
                            : static_cast<double>((v > 0.0) - (v < 0.0));
    out[i] = options.coulomb_Nm[i] * sign + options.viscous_Nms[i] * v;
  }
}

}  // namespace ctracc::sim
