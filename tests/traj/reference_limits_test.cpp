// The check every reference passes before the loop follows it, against closed forms: joint 2
// follows q = c + A sin(ω t), whose extremes are c ± A (at t = π/2ω), |q̇| ≤ Aω (at t = 0) and
// |q̈| ≤ Aω² (at t = π/2ω). Each limit is set just inside and just outside its extreme; the
// breach must name that joint, that quantity, and a time where the extreme is.

#include "ctracc/traj/reference_limits.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "ctracc/traj/csv_reference.hpp"
#include "ctracc/traj/sinusoid_reference.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kA = 0.4, kOmega = 2.0, kC = 0.3;

SinusoidReference joint2_sinusoid() {
  SinusoidReferenceOptions o;
  o.joints = {SinusoidJoint{0.1, {}}, SinusoidJoint{kC, {SinusoidTerm{kOmega, 0.0, kA}}}};
  return SinusoidReference(o);
}

ReferenceLimits no_limits() {
  ReferenceLimits l;
  l.position_lower_rad = Eigen::Vector2d::Constant(-kInf);
  l.position_upper_rad = Eigen::Vector2d::Constant(kInf);
  l.max_velocity_rad_s = Eigen::Vector2d::Constant(kInf);
  l.max_acceleration_rad_s2 = Eigen::Vector2d::Constant(kInf);
  return l;
}

constexpr double kStep = 0.001;

TEST(ReferenceLimits, APeriodicReferenceIsCheckedOverOnePeriod) {
  const SinusoidReference r = joint2_sinusoid();
  ASSERT_TRUE(check_horizon_s(r).has_value());
  EXPECT_NEAR(*check_horizon_s(r), kPi, 1e-12);  // 2π / ω
  EXPECT_FALSE(first_limit_breach(r, no_limits(), kStep, kPi).has_value());
}

TEST(ReferenceLimits, EachLimitIsFoundAtItsExtremeOnItsJoint) {
  const SinusoidReference r = joint2_sinusoid();
  using Q = LimitBreach::Quantity;
  struct Case {
    Q quantity;
    double extreme;     // the closed-form extreme of joint 2
    double first_at_s;  // where the reference first reaches it
  } cases[] = {
      {Q::kPosition, kC + kA, kPi / (2 * kOmega)},
      {Q::kVelocity, kA * kOmega, 0.0},
      {Q::kAcceleration, kA * kOmega * kOmega, kPi / (2 * kOmega)},
  };
  for (const Case& c : cases) {
    for (const double margin : {+1e-6, -1e-3}) {
      ReferenceLimits l = no_limits();
      const double limit = c.extreme * (1.0 + margin);
      if (c.quantity == Q::kPosition) l.position_upper_rad[1] = limit;
      if (c.quantity == Q::kVelocity) l.max_velocity_rad_s[1] = limit;
      if (c.quantity == Q::kAcceleration) l.max_acceleration_rad_s2[1] = limit;
      const auto b = first_limit_breach(r, l, kStep, kPi);
      if (margin > 0) {
        EXPECT_FALSE(b.has_value()) << to_string(c.quantity) << " limit just outside";
        continue;
      }
      ASSERT_TRUE(b.has_value()) << to_string(c.quantity) << " limit just inside";
      EXPECT_EQ(b->joint, 1u);
      EXPECT_EQ(b->quantity, c.quantity);
      EXPECT_DOUBLE_EQ(b->limit, limit);
      EXPECT_GT(std::abs(b->value), limit);
      EXPECT_LE(std::abs(b->value), c.extreme + 1e-12);
      // 0.1 % under the extreme is reached within acos(0.999)/ω ≈ 22 ms of it.
      EXPECT_NEAR(b->t_s, c.first_at_s, 0.03) << to_string(c.quantity);
    }
  }
}

TEST(ReferenceLimits, TheLowerPositionBoundCountsToo) {
  ReferenceLimits l = no_limits();
  l.position_lower_rad[1] = kC - kA + 1e-3;
  const auto b = first_limit_breach(joint2_sinusoid(), l, kStep, kPi);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->quantity, LimitBreach::Quantity::kPosition);
  // The minimum is at 3π/2ω; c - A + 1e-3 is first crossed acos(1 - 1e-3/A)/ω before it.
  const double lead_s = std::acos(1.0 - 1e-3 / kA) / kOmega;
  EXPECT_NEAR(b->t_s, 3 * kPi / (2 * kOmega) - lead_s, kStep);
  EXPECT_LT(b->value, l.position_lower_rad[1]);
}

TEST(ReferenceLimits, TheLastRowOfAFileIsChecked) {
  // A file whose only breach is its last row (t = 0.35 is not a multiple of the step 0.1).
  std::istringstream csv("t,q1,q2\n0,0,0\n0.1,0,0\n0.2,0,0\n0.35,0,0.5\n");
  CsvReferenceOptions o;
  o.end_condition = SplineEnd::kClampedAtRest;
  const CsvReference r(csv, "f.csv", o);
  ReferenceLimits l = no_limits();
  l.position_upper_rad[1] = 0.45;
  const auto b = first_limit_breach(r, l, 0.1, *check_horizon_s(r));
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->t_s, 0.35);
  EXPECT_DOUBLE_EQ(b->value, 0.5);
}

TEST(ReferenceLimits, TheSentenceNamesJointQuantityValueAndLimit) {
  LimitBreach b;
  b.joint = 1;
  b.t_s = 1.25;
  b.quantity = LimitBreach::Quantity::kVelocity;
  b.value = -1.75;
  b.limit = 1.0;
  EXPECT_EQ(describe(b, "elbow"),
            "elbow at t = 1.25 s: velocity -1.75 rad/s beyond the limit 1 rad/s");
  EXPECT_EQ(describe(b, ""),
            "joint 2 at t = 1.25 s: velocity -1.75 rad/s beyond the limit 1 rad/s");
  b.value = std::nan("");
  EXPECT_EQ(describe(b, "elbow"), "elbow at t = 1.25 s: velocity not finite");
}

TEST(ReferenceLimits, BadArgumentsAreRefused) {
  const SinusoidReference r = joint2_sinusoid();
  ReferenceLimits l = no_limits();
  EXPECT_THROW(first_limit_breach(r, l, 0.0, 1.0), TrajectoryError);
  EXPECT_THROW(first_limit_breach(r, l, kStep, std::nan("")), TrajectoryError);
  EXPECT_THROW(first_limit_breach(r, l, 1e-9, 1e3), TrajectoryError);  // 10^12 samples
  l.max_velocity_rad_s = Eigen::Vector3d::Ones();
  EXPECT_THROW(first_limit_breach(r, l, kStep, 1.0), TrajectoryError);
}

}  // namespace
}  // namespace ctracc::traj
