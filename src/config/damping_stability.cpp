// A damper τ = −diag(d) q̇ on the arm q̈ = D⁻¹ τ, sampled every dt with the torque held over a
// tick, is a discrete loop per mode of D⁻¹ diag(d). With λ a mode's eigenvalue and a = λ dt:
//  - the torque acts in the tick whose velocity it came from (hal.sim): v⁺ = (1 − a) v,
//    stable for a < 2;
//  - it acts one tick later (hal.socketcan: a CiA 402 drive takes its RPDO's target torque at
//    the next SYNC; an MIT actuator's reply, the feedback, was sampled before the command):
//    v⁺⁺ = v⁺ − a v, whose characteristic z² − z + a has |z|² = a for a > 1/4: stable for a < 1.
// The modes couple the joints: the fastest is set by the smallest effective inertia, which for a
// two-link arm is that of the outer joint with the inner one free (det D / D₁₁), well below D₂₂.
// D⁻¹ diag(d) is similar to S = R D⁻¹ R with R = diag(√d), symmetric positive semidefinite, so
// its eigenvalues are real and S's solver gives them; a mode's velocities are D⁻¹ R w for the
// eigenvector w of S.

#include "damping_stability.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "ctracc/model/dynamics.hpp"

namespace ctracc::config::detail {

namespace {

// D(0)⁻¹ of the nominal arm.
Eigen::MatrixXd inverse_inertia_at_zero(const model::Chain& nominal) {
  const auto n = static_cast<Eigen::Index>(nominal.dof());
  model::Dynamics dynamics(nominal);
  Eigen::MatrixXd D(n, n);
  dynamics.mass_matrix(Eigen::VectorXd::Zero(n), D);
  return D.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
}

}  // namespace

DampingMode fastest_damping_mode(const model::Chain& nominal, const Eigen::VectorXd& d,
                                 double rate_hz) {
  const Eigen::MatrixXd D_inv = inverse_inertia_at_zero(nominal);
  const Eigen::VectorXd r = d.cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd S = r.asDiagonal() * D_inv * r.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
  DampingMode m;
  if (eig.info() != Eigen::Success) {
    m.a = std::numeric_limits<double>::infinity();
    return m;
  }
  Eigen::Index k = 0;
  const double lambda = eig.eigenvalues().maxCoeff(&k);
  m.a = lambda / rate_hz;
  const Eigen::VectorXd velocities = D_inv * (r.asDiagonal() * eig.eigenvectors().col(k));
  velocities.cwiseAbs().maxCoeff(&m.joint);
  return m;
}

double stable_damping_mode_limit(HalType hal) {
  return hal == HalType::kSocketCan ? 1.0 : 2.0;
}

Eigen::VectorXd stable_default_damping(const model::Chain& nominal, double preferred,
                                       double rate_hz, HalType hal) {
  const Eigen::MatrixXd D_inv = inverse_inertia_at_zero(nominal);
  Eigen::VectorXd d(D_inv.rows());
  for (Eigen::Index j = 0; j < d.size(); ++j)
    d[j] = std::min(preferred, 0.5 * rate_hz / D_inv(j, j));
  const double target = 0.5 * stable_damping_mode_limit(hal);
  const double a = fastest_damping_mode(nominal, d, rate_hz).a;
  if (a > target) d *= target / a;
  return d;
}

std::string damping_stability_problem(const model::Chain& nominal, const Eigen::VectorXd& d,
                                      double rate_hz, HalType hal, const char* what) {
  const DampingMode m = fastest_damping_mode(nominal, d, rate_hz);
  const double limit = stable_damping_mode_limit(hal);
  if (m.a < limit) return "";
  return fmt::format(
      "joint {}: {:g} N m s/rad would make {} unstable at {:g} Hz (its fastest mode, mostly "
      "this joint, has λ dt = {:.3g}, λ the largest eigenvalue of D(0)⁻¹ diag(d) of the "
      "nominal model; it must stay below {:g} with {}: every damping below {:.3g} times these "
      "is stable)",
      m.joint + 1, d[m.joint], what, rate_hz, m.a, limit,
      hal == HalType::kSocketCan ? "hal.socketcan, whose drives apply a torque a tick later"
                                 : "hal.sim, which applies a torque in its own tick",
      limit / m.a);
}

}  // namespace ctracc::config::detail
