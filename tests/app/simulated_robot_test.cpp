// The true robot of hal.sim, as the sim HAL, the offline runs and ctracc-plantd build it: its
// own URDF with the robot's gravity, its joints checked against the nominal robot's, and where
// it starts.

#include "ctracc/app/simulated_robot.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"

namespace {

using ::testing::HasSubstr;

using ctracc::app::load_simulated_robot;
using ctracc::app::simulated_start_position;

ctracc::config::Config paper() {
  return ctracc::config::load_config_file(CTRACC_SOURCE_DIR "/config/paper/two_link.yaml");
}

TEST(SimulatedRobot, IsTheTrueUrdfWithTheRobotsGravity) {
  ctracc::config::Config c = paper();
  c.robot.gravity = Eigen::Vector3d(0.0, 0.0, -1.62);
  const ctracc::model::Chain truth = load_simulated_robot(c);
  EXPECT_EQ(truth.joint_names(), c.nominal.joint_names());
  EXPECT_EQ(truth.gravity, c.robot.gravity);
  // The paper's true masses, not the nominal model's 20 % lower ones.
  double true_mass = 0.0, nominal_mass = 0.0;
  for (const auto& j : truth.joints) true_mass += j.body.mass;
  for (const auto& j : c.nominal.joints) nominal_mass += j.body.mass;
  EXPECT_NEAR(nominal_mass / true_mass, 0.8, 1e-3);
}

TEST(SimulatedRobot, RefusesAnotherRobotOrAFileItCannotUse) {
  ctracc::config::Config c = paper();
  c.hal.sim.urdf = CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf";
  using ctracc::config::ConfigError;
  EXPECT_THAT([&] { load_simulated_robot(c); },
              ::testing::Throws<ConfigError>(::testing::AllOf(
                  ::testing::Property("key_path", &ConfigError::key_path, "hal.sim.urdf"),
                  ::testing::Property("reason", &ConfigError::reason,
                                      "its joints differ from robot.urdf's"))))
      << "a six-joint plant for a two-joint robot was taken";
  c.hal.sim.urdf = "/nonexistent/robot.urdf";
  EXPECT_THAT([&] { load_simulated_robot(c); },
              ::testing::Throws<ConfigError>(::testing::AllOf(
                  ::testing::Property("key_path", &ConfigError::key_path, "hal.sim.urdf"),
                  ::testing::Property("reason", &ConfigError::reason,
                                      HasSubstr("/nonexistent/robot.urdf")))))
      << "a missing URDF was taken";
}

TEST(SimulatedRobot, StartsAtTheTrajectorysStartUnlessConfigured) {
  ctracc::config::Config c = paper();
  // The paper's qd1 = 0.5 cos t + 0.2 sin 3t, qd2 = -0.2 sin 2t - 0.5 cos t at t = 0.
  const Eigen::VectorXd q0 = simulated_start_position(c);
  ASSERT_EQ(q0.size(), 2);
  EXPECT_NEAR(q0[0], 0.5, 1e-15);
  EXPECT_NEAR(q0[1], -0.5, 1e-15);
  c.hal.sim.initial_position = Eigen::Vector2d(0.25, -0.5);
  EXPECT_EQ(simulated_start_position(c), Eigen::VectorXd(Eigen::Vector2d(0.25, -0.5)));
}

}  // namespace
