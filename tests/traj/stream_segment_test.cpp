// The stream's interval (docs/STREAMING.md): the quintic meets the six boundary conditions at
// both ends (checked by evaluation, not by its formula), continues at constant velocity past h,
// samples without allocating, and its limit check finds a breach between the ends.

#include "ctracc/traj/stream_segment.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "allocation_counter.hpp"

namespace {

using ctracc::traj::LimitBreach;
using ctracc::traj::ReferenceLimits;
using ctracc::traj::StreamSegment;
using Eigen::VectorXd;

ReferenceLimits wide(Eigen::Index n) {
  const double inf = std::numeric_limits<double>::infinity();
  return {VectorXd::Constant(n, -inf), VectorXd::Constant(n, inf), VectorXd::Constant(n, inf),
          VectorXd::Constant(n, inf)};
}

TEST(StreamSegment, MeetsPositionVelocityAndAccelerationAtBothEnds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    VectorXd q0(3), dq0(3), ddq0(3), q1(3), dq1(3), ddq1(3);
    for (VectorXd* v : {&q0, &dq0, &ddq0, &q1, &dq1, &ddq1})
      for (Eigen::Index i = 0; i < 3; ++i) (*v)[i] = u(rng);
    const double h = 0.001 + 0.05 * (u(rng) + 2.0);
    StreamSegment s(3);
    s.plan(q0, dq0, ddq0, q1, dq1, ddq1, h);
    VectorXd q(3), dq(3), ddq(3);
    s.sample(0.0, q, dq, ddq);
    EXPECT_LT((q - q0).norm(), 1e-12);
    EXPECT_LT((dq - dq0).norm(), 1e-9);
    EXPECT_LT((ddq - ddq0).norm(), 1e-6);
    s.sample(h, q, dq, ddq);
    EXPECT_LT((q - q1).norm(), 1e-9) << "trial " << trial;
    EXPECT_LT((dq - dq1).norm(), 1e-6) << "trial " << trial;
    EXPECT_LT((ddq - ddq1).norm(), 1e-3 / h) << "trial " << trial;
  }
}

TEST(StreamSegment, VelocityIsTheDerivativeOfPosition) {
  StreamSegment s(1);
  s.plan(VectorXd::Constant(1, 0.1), VectorXd::Constant(1, -0.3), VectorXd::Constant(1, 2.0),
         VectorXd::Constant(1, 0.2), VectorXd::Constant(1, 0.5), VectorXd::Constant(1, -1.0), 0.01);
  VectorXd a(1), b(1), v(1), acc(1), unused(1);
  const double e = 1e-7;
  for (double t = 0.001; t < 0.0095; t += 0.001) {
    s.sample(t - e, a, unused, unused);
    s.sample(t + e, b, unused, unused);
    s.sample(t, unused, v, acc);
    EXPECT_NEAR((b[0] - a[0]) / (2 * e), v[0], 1e-6) << t;
  }
}

TEST(StreamSegment, PastTheIntervalItGoesOnAtTheEndVelocity) {
  StreamSegment s(1);
  s.plan(VectorXd::Zero(1), VectorXd::Zero(1), VectorXd::Zero(1), VectorXd::Constant(1, 0.01),
         VectorXd::Constant(1, 0.5), VectorXd::Constant(1, 3.0), 0.01);
  VectorXd q(1), dq(1), ddq(1);
  s.sample(0.03, q, dq, ddq);  // 20 ms late
  EXPECT_NEAR(q[0], 0.01 + 0.5 * 0.02, 1e-12);
  EXPECT_NEAR(dq[0], 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(ddq[0], 0.0);
  EXPECT_TRUE(std::isinf(s.duration_s()));
}

TEST(StreamSegment, LimitCheckFindsTheAccelerationOfAShortStep) {
  // A rest-to-rest step of d over h peaks at 5.7735 d / h² in acceleration, 1.875 d / h in
  // velocity: 1 mrad over 10 ms gives 57.7 rad/s² and 0.1875 rad/s.
  StreamSegment s(2);
  s.plan(VectorXd::Zero(2), VectorXd::Zero(2), VectorXd::Zero(2), VectorXd::Constant(2, 0.001),
         VectorXd::Zero(2), VectorXd::Zero(2), 0.01);
  ReferenceLimits l = wide(2);
  EXPECT_FALSE(s.first_breach(l).has_value());
  l.max_acceleration_rad_s2[1] = 50.0;
  auto breach = s.first_breach(l);
  ASSERT_TRUE(breach.has_value());
  EXPECT_EQ(breach->joint, 1U);
  EXPECT_EQ(breach->quantity, LimitBreach::Quantity::kAcceleration);
  EXPECT_NEAR(std::abs(breach->value), 57.7, 2.0);  // at the first instant checked past 0
  l.max_acceleration_rad_s2[1] = 60.0;
  EXPECT_FALSE(s.first_breach(l).has_value());
  l.max_velocity_rad_s[0] = 0.18;
  breach = s.first_breach(l);
  ASSERT_TRUE(breach.has_value());
  EXPECT_EQ(breach->quantity, LimitBreach::Quantity::kVelocity);
  EXPECT_NEAR(breach->t_s, 0.005, 0.0015);  // the peak is mid-interval
  l.max_velocity_rad_s[0] = 0.19;
  l.position_upper_rad[1] = 0.0009;
  breach = s.first_breach(l);
  ASSERT_TRUE(breach.has_value());
  EXPECT_EQ(breach->quantity, LimitBreach::Quantity::kPosition);
  EXPECT_GT(breach->t_s, 0.005);
}

TEST(StreamSegment, PlanSampleAndCheckDoNotAllocate) {
  StreamSegment s(6);
  const VectorXd z = VectorXd::Zero(6), one = VectorXd::Constant(6, 0.01);
  VectorXd q(6), dq(6), ddq(6);
  const ReferenceLimits l = wide(6);
  ASSERT_TRUE(ctracc::test::allocation_counting_available());
  ctracc::test::NoAllocationScope counter;
  for (int i = 0; i < 1000; ++i) {
    s.plan(z, z, z, one, z, z, 0.01);
    s.sample(0.001 * i, q, dq, ddq);
    [[maybe_unused]] auto b = s.first_breach(l);
  }
  EXPECT_EQ(counter.allocations(), 0U);
}

}  // namespace
