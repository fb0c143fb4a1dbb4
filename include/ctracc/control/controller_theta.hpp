#pragma once
// Θ of every rule base of a controller at once (eq. (10): one vector per rule base), to save it,
// restore it, or carry it over to the controller a reload prepares. Not rt-safe (allocates):
// before the loop starts, after it stopped, or off the loop on a controller it does not run.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "ctracc/control/ctracc.hpp"

namespace ctracc::control {

/// The controller's Θ, one vector per rule base.
std::vector<Eigen::VectorXd> controller_theta(const Ctracc& controller);

/// Sets every rule base's Θ, all or nothing, capping values above the rule base's theta_max;
/// returns how many were capped (0: Θ as given). Θ is meaningful only for a controller with the
/// same controller_fingerprint() as the one it was learned by. Throws ControlOptionsError (and
/// leaves Θ unchanged) for a wrong count or size, or a value that is negative or not finite.
std::size_t set_controller_theta(Ctracc& controller, std::vector<Eigen::VectorXd> theta);

}  // namespace ctracc::control
