// Drive units to SI per joint: closed forms for counts, gear, direction, offset and per-mille
// torque of the rated torque; saturation and non-finite input.
#include "ctracc/hal/protocol/joint_units.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ctracc::hal::protocol {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

TEST(JointScaling, Cia402ClosedForms) {
  JointUnits u;
  u.counts_per_rev = 4096;
  u.gear_ratio = 100;
  u.direction = -1;
  u.offset_rad = 0.25;
  const JointScaling s(u, 2.5);  // rated 2.5 N·m at the motor
  // One motor revolution = 1/100 joint revolution, reversed, plus the offset.
  EXPECT_DOUBLE_EQ(s.position_rad(4096), -2 * kPi / 100 + 0.25);
  EXPECT_DOUBLE_EQ(s.position_rad(0), 0.25);
  EXPECT_DOUBLE_EQ(s.position_rad(-409600), 2 * kPi + 0.25);
  // Velocity in counts/s (velocity_counts_per_rev = 0 -> counts_per_rev).
  EXPECT_DOUBLE_EQ(s.velocity_rad_s(4096), -2 * kPi / 100);
  // 1000 per mille = rated motor torque; times the gear at the joint; reversed.
  EXPECT_DOUBLE_EQ(s.torque_Nm(1000), -250.0);
  EXPECT_DOUBLE_EQ(s.torque_Nm(-40), 10.0);
  EXPECT_EQ(s.torque_per_mille(-250.0), 1000);
  EXPECT_EQ(s.torque_per_mille(10.0), -40);
  EXPECT_EQ(s.torque_per_mille(0.126), -1);  // 0.504 per mille rounds to 1
  EXPECT_EQ(s.torque_per_mille(1e9), -32767);
  EXPECT_EQ(s.torque_per_mille(-1e9), 32767);
  EXPECT_EQ(s.torque_per_mille(NAN), 0);
  EXPECT_EQ(s.torque_per_mille(INFINITY), 0);
  EXPECT_DOUBLE_EQ(s.rated_torque_Nm(), 2.5);
}

TEST(JointScaling, SeparateVelocityUnits) {
  JointUnits u;
  u.counts_per_rev = 65536;
  u.velocity_counts_per_rev = 60;  // velocity in rpm: 60 units per rev/s
  const JointScaling s(u, 1.0);
  EXPECT_DOUBLE_EQ(s.velocity_rad_s(60), 2 * kPi);
}

TEST(JointScaling, MitOutputSide) {
  JointUnits u;
  u.gear_ratio = 2;
  u.direction = -1;
  u.offset_rad = -0.5;
  const JointScaling s(u, 0.0);
  EXPECT_DOUBLE_EQ(s.mit_position_rad(1.0), -0.5 - 0.5);
  EXPECT_DOUBLE_EQ(s.mit_velocity_rad_s(4.0), -2.0);
  EXPECT_DOUBLE_EQ(s.mit_torque_Nm(3.0), -6.0);
  EXPECT_DOUBLE_EQ(s.mit_actuator_torque_Nm(-6.0), 3.0);
  EXPECT_DOUBLE_EQ(s.mit_actuator_torque_Nm(NAN), 0.0);
}

TEST(JointUnits, ValidationNamesTheField) {
  const auto refuses = [](JointUnits u, const char* field) {
    EXPECT_THAT([&] { validate(u); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(field)))
        << "accepted bad " << field;
  };
  JointUnits u;
  EXPECT_NO_THROW(validate(u));
  u.counts_per_rev = 0;
  refuses(u, "counts_per_rev");
  u = {};
  u.gear_ratio = -1;
  refuses(u, "gear_ratio");
  u = {};
  u.direction = 0;
  refuses(u, "direction");
  u = {};
  u.offset_rad = NAN;
  refuses(u, "offset_rad");
  u = {};
  u.rated_torque_Nm = -1;
  refuses(u, "rated_torque_Nm");
  u = {};
  u.velocity_counts_per_rev = -5;
  refuses(u, "velocity_counts_per_rev");
}

}  // namespace
}  // namespace ctracc::hal::protocol
