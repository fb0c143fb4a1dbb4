#include "ctracc/app/simulated_robot.hpp"

#include <memory>

#include "ctracc/app/reference_factory.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace ctracc::app {

model::Chain load_simulated_robot(const config::Config& c) {
  model::Chain truth;
  try {
    truth = model::load_urdf_file(c.hal.sim.urdf, c.robot.chain);
  } catch (const model::UrdfError& e) {
    throw config::ConfigError(c.file, "hal.sim.urdf", e.what());
  }
  truth.gravity = c.robot.gravity;
  if (truth.joint_names() != c.nominal.joint_names())
    throw config::ConfigError(c.file, "hal.sim.urdf", "its joints differ from robot.urdf's");
  return truth;
}

Eigen::VectorXd simulated_start_position(const config::Config& c) {
  if (c.hal.sim.initial_position.size() > 0) return c.hal.sim.initial_position;
  const auto n = static_cast<Eigen::Index>(c.dof());
  const std::unique_ptr<traj::Reference> trajectory =
      make_trajectory(c.trajectory, c.dof(), Eigen::VectorXd::Zero(n));
  Eigen::VectorXd q0(n), dqd(n), ddqd(n);
  trajectory->sample(0.0, q0, dqd, ddqd);
  return q0;
}

}  // namespace ctracc::app
