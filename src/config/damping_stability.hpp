#pragma once
// Whether a joint damper τ = −diag(d) q̇, computed from one tick's feedback and held over the
// tick, is stable on the arm's inertia: the check of safety.damping_Nms (the fault reaction)
// and teach.damping_Nms (hand guiding) (docs/CONFIG.md).

#include <Eigen/Dense>
#include <string>

#include "ctracc/config/config.hpp"
#include "ctracc/model/chain.hpp"

namespace ctracc::config::detail {

/// The damper's fastest mode at q = 0 of `nominal`: a = λ_max(D(0)⁻¹ diag(d)) · dt, and the
/// joint that moves most in it.
struct DampingMode {
  double a = 0.0;
  Eigen::Index joint = 0;
};
DampingMode fastest_damping_mode(const model::Chain& nominal, const Eigen::VectorXd& d,
                                 double rate_hz);

/// The largest stable a: 2 where the torque acts in the tick whose feedback it came from
/// (hal.sim), 1 where it acts a tick later (hal.socketcan).
double stable_damping_mode_limit(HalType hal);

/// `preferred` N·m·s/rad per joint, lowered where the nominal arm at `rate_hz` with `hal` needs
/// it: joint j to at most 0.5 / (dt (D(0)⁻¹)_jj) (its own a at most 0.5), then all together
/// until the fastest mode has a at most half of stable_damping_mode_limit (a margin of 2 for
/// the inertia away from q = 0).
Eigen::VectorXd stable_default_damping(const model::Chain& nominal, double preferred,
                                       double rate_hz, HalType hal);

/// "" when stable; else what is wrong, for `key` (e.g. "safety.damping_Nms"), starting with
/// "joint J: d N m s/rad would make WHAT unstable at R Hz".
std::string damping_stability_problem(const model::Chain& nominal, const Eigen::VectorXd& d,
                                      double rate_hz, HalType hal, const char* what);

}  // namespace ctracc::config::detail
