// The teach torque (control/teach_torque.hpp) against its closed form, term by term, with
// numbers worked out here; its continuity across the walls in q and q̇; and the option checks.

#include "ctracc/control/teach_torque.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace {

using ctracc::control::teach_torque;
using ctracc::control::teach_torque_options_problem;
using ctracc::control::TeachTorqueOptions;

constexpr double kInf = std::numeric_limits<double>::infinity();

TeachTorqueOptions two_joints() {
  TeachTorqueOptions o;
  o.damping_Nms = Eigen::Vector2d(2.0, 0.5);
  o.wall_lower_rad = Eigen::Vector2d(-1.0, -kInf);  // joint 2: continuous, no wall below
  o.wall_upper_rad = Eigen::Vector2d(1.5, 2.0);
  o.wall_stiffness_Nm_rad = Eigen::Vector2d(1000.0, 400.0);
  o.wall_damping_Nms = Eigen::Vector2d(20.0, 8.0);
  o.wall_damping_depth_rad = 0.01;
  return o;
}

Eigen::Vector2d tau_at(const TeachTorqueOptions& o, double q1, double dq1, double q2 = 0.0,
                       double dq2 = 0.0, Eigen::Vector2d g = Eigen::Vector2d(3.0, -1.0)) {
  Eigen::Vector2d tau;
  teach_torque(o, Eigen::Vector2d(q1, q2), Eigen::Vector2d(dq1, dq2), g, tau);
  return tau;
}

TEST(TeachTorque, BetweenTheWallsGravityLessDamping) {
  const TeachTorqueOptions o = two_joints();
  const Eigen::Vector2d tau = tau_at(o, 0.3, 0.4, -5.0, -2.0);
  EXPECT_DOUBLE_EQ(tau[0], 3.0 - 2.0 * 0.4);   // 2.2 N·m
  EXPECT_DOUBLE_EQ(tau[1], -1.0 + 0.5 * 2.0);  // 0: no lower wall on joint 2 at -5 rad
  // At rest: gravity alone, whatever the position between the walls.
  EXPECT_DOUBLE_EQ(tau_at(o, 1.49, 0.0)[0], 3.0);
}

TEST(TeachTorque, BeyondTheUpperWallASpringAndADamperPushBack) {
  const TeachTorqueOptions o = two_joints();
  // 2 mrad beyond at 0.5 rad/s into the wall: the damper has 0.002 / 0.01 = 20 % of B.
  Eigen::Vector2d tau = tau_at(o, 1.502, 0.5);
  EXPECT_NEAR(tau[0], 3.0 - 2.0 * 0.5 - 1000.0 * 0.002 - 20.0 * 0.2 * 0.5, 1e-12);  // -2 N·m
  // 30 mrad beyond: the whole B.
  tau = tau_at(o, 1.53, 0.5);
  EXPECT_NEAR(tau[0], 3.0 - 1.0 - 30.0 - 10.0, 1e-12);
  // Moving back out of the wall: the spring still pushes, the wall's damper brakes the way out.
  tau = tau_at(o, 1.53, -0.5);
  EXPECT_NEAR(tau[0], 3.0 + 1.0 - 30.0 + 10.0, 1e-12);
}

TEST(TeachTorque, BelowTheLowerWallThePushIsPositive) {
  const TeachTorqueOptions o = two_joints();
  const Eigen::Vector2d tau = tau_at(o, -1.004, -0.25);
  // d = 4 mrad, 40 % of B, moving further down (q̇ < 0): both push up.
  EXPECT_NEAR(tau[0], 3.0 + 2.0 * 0.25 + 1000.0 * 0.004 + 20.0 * 0.4 * 0.25, 1e-12);
  EXPECT_GT(tau[0] - (3.0 + 0.5), 0.0);
  // Moving up, out of it: the spring, and the damper against the motion.
  EXPECT_NEAR(tau_at(o, -1.004, 0.25)[0], 3.0 - 0.5 + 4.0 - 2.0, 1e-12);
}

TEST(TeachTorque, ContinuousAcrossTheWallInPositionAndVelocity) {
  const TeachTorqueOptions o = two_joints();
  // A hand pushing through the wall at 1 rad/s: τ changes by O(step), never by a jump.
  double previous = tau_at(o, 1.5 - 1e-3, 1.0)[0];
  double largest = 0.0;
  for (int k = -999; k <= 2000; ++k) {
    const double q = 1.5 + 1e-6 * k;
    const double t = tau_at(o, q, 1.0)[0];
    largest = std::max(largest, std::abs(t - previous));
    previous = t;
  }
  // Per µm: K·1e-6 + B/w·1e-6 = 1e-3 + 2e-3 N·m at most.
  EXPECT_LT(largest, 3.1e-3);
  // Through q̇ = 0 inside the wall: continuous too.
  EXPECT_NEAR(tau_at(o, 1.52, 1e-9)[0], tau_at(o, 1.52, -1e-9)[0], 1e-7);
}

TEST(TeachTorque, TheOptionsAreChecked) {
  TeachTorqueOptions o = two_joints();
  EXPECT_EQ(std::string(teach_torque_options_problem(o, 2)), "");
  EXPECT_EQ(std::string(teach_torque_options_problem(o, 3)),
            "a vector has the wrong number of joints");
  int joint = -2;
  o.wall_lower_rad[1] = 2.0;  // on the upper wall
  EXPECT_EQ(std::string(teach_torque_options_problem(o, 2, &joint)),
            "the lower wall must be below the upper wall");
  EXPECT_EQ(joint, 1);
  o = two_joints();
  o.damping_Nms[0] = -1.0;
  EXPECT_EQ(std::string(teach_torque_options_problem(o, 2, &joint)),
            "the damping must be finite and not negative");
  EXPECT_EQ(joint, 0);
  o = two_joints();
  o.wall_stiffness_Nm_rad[1] = 0.0;
  EXPECT_EQ(std::string(teach_torque_options_problem(o, 2)),
            "the wall stiffness must be finite and positive");
  o = two_joints();
  o.wall_damping_depth_rad = 0.0;
  EXPECT_EQ(std::string(teach_torque_options_problem(o, 2)),
            "the wall damping depth must be positive");
}

}  // namespace
