#include "ctracc/control/controller_theta.hpp"

#include <fmt/format.h>

#include <cmath>
#include <utility>

#include "ctracc/control/errors.hpp"

namespace ctracc::control {

std::vector<Eigen::VectorXd> controller_theta(const Ctracc& controller) {
  std::vector<Eigen::VectorXd> theta;
  for (std::size_t i = 0; i < controller.rule_base_count(); ++i) {
    const AdaptiveFuzzyBound& base = controller.rule_base(i);
    Eigen::VectorXd t(static_cast<Eigen::Index>(base.rule_count()));
    base.theta(t);
    theta.push_back(std::move(t));
  }
  return theta;
}

std::size_t set_controller_theta(Ctracc& controller, std::vector<Eigen::VectorXd> theta) {
  if (theta.size() != controller.rule_base_count()) {
    throw ControlOptionsError(fmt::format("Theta of {} rule bases for a controller with {}",
                                          theta.size(), controller.rule_base_count()));
  }
  // Validate everything before changing anything: all rule bases or none.
  std::size_t clipped = 0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    const AdaptiveFuzzyBound& base = controller.rule_base(i);
    if (static_cast<std::size_t>(theta[i].size()) != base.rule_count()) {
      throw ControlOptionsError(
          fmt::format("Theta of rule base {} has {} values, the rule base {} rules", i,
                      theta[i].size(), base.rule_count()));
    }
    const double cap = base.options().theta_max;
    for (Eigen::Index l = 0; l < theta[i].size(); ++l) {
      double& v = theta[i][l];
      if (!std::isfinite(v) || v < 0.0) {
        throw ControlOptionsError(fmt::format("Theta of rule base {}, value {} is {}", i, l, v));
      }
      if (v > cap) {
        v = cap;
        ++clipped;
      }
    }
  }
  for (std::size_t i = 0; i < theta.size(); ++i) controller.set_theta(i, theta[i]);
  return clipped;
}

}  // namespace ctracc::control
