#pragma once
// The "true" robot of `hal.sim` (not rt: loads a URDF): what the in-process sim HAL, the
// offline runs and ctracc-plantd integrate, built the same way in all three.

#include <Eigen/Core>

#include "ctracc/config/config.hpp"
#include "ctracc/model/chain.hpp"

namespace ctracc::app {

/// hal.sim.urdf as a chain between robot.base and robot.tip, with robot.gravity. Throws
/// config::ConfigError naming `hal.sim.urdf` when the file cannot be used or its joints are not
/// the nominal robot's (same names, same order).
model::Chain load_simulated_robot(const config::Config& c);

/// Where the simulated robot is at start: hal.sim.initial_position, else the trajectory's start
/// (like a robot switched on where it was left; the paper's q(0) = qd(0)).
Eigen::VectorXd simulated_start_position(const config::Config& c);

}  // namespace ctracc::app
