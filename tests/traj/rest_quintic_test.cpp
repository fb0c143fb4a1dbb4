// RestQuintic: a stop from a moving state within the limits, to a free or a given rest position,
// planned without allocation; checked against the closed form and by sampling.

#include "ctracc/traj/rest_quintic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "allocation_counter.hpp"

namespace {

using ctracc::traj::RestQuintic;

RestQuintic::Limits limits(double v_max, double a_max, std::size_t n = 2) {
  RestQuintic::Limits l;
  l.max_velocity_rad_s = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), v_max);
  l.max_acceleration_rad_s2 = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), a_max);
  return l;
}

struct Peaks {
  double v = 0, a = 0, max_dv_step = 0;
  bool monotone_toward_rest = true;
};

// Samples every 0.1 ms: peaks, and whether |q̇| only decreases (a stop that never speeds up).
Peaks sampled(const RestQuintic& r, std::size_t joint) {
  Eigen::VectorXd q(2), dq(2), ddq(2);
  Peaks p;
  double last_speed = std::numeric_limits<double>::infinity();
  for (double t = 0.0; t <= r.duration_s() + 1e-4; t += 1e-4) {
    r.sample(t, q, dq, ddq);
    const auto i = static_cast<Eigen::Index>(joint);
    p.v = std::max(p.v, std::abs(dq[i]));
    p.a = std::max(p.a, std::abs(ddq[i]));
    if (std::abs(dq[i]) > last_speed + 1e-12) p.monotone_toward_rest = false;
    last_speed = std::abs(dq[i]);
  }
  return p;
}

TEST(RestQuintic, AStopFromConstantVelocityIsTheSmoothstepInVelocity) {
  RestQuintic r(2);
  const Eigen::Vector2d q0(0.3, -0.1), dq0(1.0, -0.5), ddq0(0.0, 0.0);
  ASSERT_TRUE(r.plan_stop(q0, dq0, ddq0, limits(3.0, 2.0)));
  // T = 3/2 |q̇0| / a_max for the faster joint.
  EXPECT_NEAR(r.duration_s(), 1.5 * 1.0 / 2.0, 1e-12);
  // Rest at q0 + q̇0 T / 2.
  EXPECT_NEAR(r.end_position()[0], 0.3 + 1.0 * r.duration_s() / 2, 1e-12);
  EXPECT_NEAR(r.end_position()[1], -0.1 - 0.5 * r.duration_s() / 2, 1e-12);
  const Peaks p = sampled(r, 0);
  EXPECT_NEAR(p.a, 2.0, 1e-3);  // the limit, reached at s = 1/2
  // q̇(s) = q̇0 (1 − 3 s² + 2 s³) at s = 1/4.
  Eigen::VectorXd qs(2), dqs(2), ddqs(2);
  r.sample(r.duration_s() / 4, qs, dqs, ddqs);
  EXPECT_NEAR(dqs[0], 1.0 * (1 - 3.0 / 16 + 2.0 / 64), 1e-12);
  EXPECT_LE(p.v, 1.0 + 1e-12);
  EXPECT_TRUE(p.monotone_toward_rest);
  // Continuous with the start, at rest at the end.
  Eigen::VectorXd q(2), dq(2), ddq(2);
  r.sample(0.0, q, dq, ddq);
  EXPECT_EQ(q, Eigen::VectorXd(q0));
  EXPECT_EQ(dq, Eigen::VectorXd(dq0));
  r.sample(r.duration_s() - 1e-9, q, dq, ddq);
  EXPECT_NEAR(dq.norm(), 0.0, 1e-6);
  r.sample(r.duration_s() + 1.0, q, dq, ddq);
  EXPECT_EQ(q, r.end_position());
  EXPECT_EQ(dq.norm() + ddq.norm(), 0.0);
}

TEST(RestQuintic, AStopThatStartsAcceleratingStaysWithinTheLimits) {
  RestQuintic r(2);
  const Eigen::Vector2d q0(0.0, 0.0), dq0(0.8, 0.2), ddq0(1.5, -1.9);
  ASSERT_TRUE(r.plan_stop(q0, dq0, ddq0, limits(1.0, 2.0)));
  for (std::size_t j = 0; j < 2; ++j) {
    const Peaks p = sampled(r, j);
    EXPECT_LE(p.v, 1.0 + 1e-6) << j;
    EXPECT_LE(p.a, 2.0 + 1e-6) << j;
  }
}

TEST(RestQuintic, AStartBeyondTheLimitsStopsWithoutGoingFurtherBeyondThem) {
  // A trajectory decelerating at 3 rad/s² against a limit of 2: the stop starts there and does
  // not exceed 3.
  RestQuintic r(2);
  ASSERT_TRUE(r.plan_stop(Eigen::Vector2d(0, 0), Eigen::Vector2d(1.2, 0), Eigen::Vector2d(-3, 0),
                          limits(1.0, 2.0)));
  Peaks p = sampled(r, 0);
  EXPECT_LE(p.v, 1.2 + 1e-6);
  EXPECT_LE(p.a, 3.0 + 1e-6);
  // Accelerating at 3 rad/s² at 1.2 rad/s against 1 rad/s: the velocity must rise before it can
  // fall (reported), but the stop stays short and near, not the longest plan.
  EXPECT_FALSE(r.plan_stop(Eigen::Vector2d(0, 0), Eigen::Vector2d(1.2, 0), Eigen::Vector2d(3, 0),
                           limits(1.0, 2.0)));
  p = sampled(r, 0);
  EXPECT_LE(p.a, 3.0 + 1e-6);
  EXPECT_LT(r.duration_s(), 3.0);
  EXPECT_LT(std::abs(r.end_position()[0]), 2.5);
}

TEST(RestQuintic, ToAGivenPositionFromMotion) {
  RestQuintic r(2);
  const Eigen::Vector2d q0(0.0, 1.0), dq0(0.5, 0.0), ddq0(0.0, 0.0), q1(1.0, 0.0);
  ASSERT_TRUE(r.plan_to(q0, dq0, ddq0, q1, limits(1.0, 2.0)));
  EXPECT_EQ(r.end_position(), Eigen::VectorXd(q1));
  for (std::size_t j = 0; j < 2; ++j) {
    const Peaks p = sampled(r, j);
    EXPECT_LE(p.v, 1.0 + 1e-6);
    EXPECT_LE(p.a, 2.0 + 1e-6);
  }
  Eigen::VectorXd q(2), dq(2), ddq(2);
  r.sample(r.duration_s(), q, dq, ddq);
  EXPECT_EQ(q, Eigen::VectorXd(q1));
}

TEST(RestQuintic, NoDurationWithinTheBoundIsReportedAndTheGentlestIsPlanned) {
  RestQuintic r(2);
  auto l = limits(10.0, 0.01);
  l.max_duration_s = 2.0;
  EXPECT_FALSE(r.plan_to(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0),
                         Eigen::Vector2d(5, 0), l));
  EXPECT_DOUBLE_EQ(r.duration_s(), 2.0);
}

TEST(RestQuintic, NonFiniteInputStandsStill) {
  RestQuintic r(2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(r.plan_stop(Eigen::Vector2d(0.5, nan), Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 0),
                           limits(1, 1)));
  Eigen::VectorXd q(2), dq(2), ddq(2);
  r.sample(0.3, q, dq, ddq);
  EXPECT_EQ(q, Eigen::Vector2d(0.5, 0.0));
  EXPECT_EQ(dq.norm(), 0.0);
}

TEST(RestQuintic, PlanningAndSamplingAllocateNothing) {
  RestQuintic r(6);
  const auto l = limits(2.0, 4.0, 6);
  const Eigen::VectorXd q0 = Eigen::VectorXd::LinSpaced(6, -1, 1), dq0 = Eigen::VectorXd::Ones(6),
                        ddq0 = Eigen::VectorXd::Zero(6);
  const Eigen::VectorXd target = q0 + dq0;
  Eigen::VectorXd q(6), dq(6), ddq(6);
  ctracc::test::NoAllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    r.plan_stop(q0, dq0, ddq0, l);
    r.plan_to(q0, dq0, ddq0, target, l);
    r.sample(0.1 * k, q, dq, ddq);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
