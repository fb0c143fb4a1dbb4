// MoveViaRest: a move from a running move's state. Where the direct quintic cannot keep within
// the limits at any duration (the start's acceleration), it stops first and moves from rest:
// checked by sampling (limits, continuity of q, q̇, q̈ at the junction, the target at rest), and
// against RestQuintic where the direct quintic does.

#include "ctracc/traj/move_via_rest.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"

namespace {

using ctracc::traj::MoveViaRest;
using ctracc::traj::RestQuintic;
using ctracc::traj::RestQuinticLimits;

RestQuinticLimits limits(double v_max, double a_max) {
  RestQuinticLimits l;
  l.max_velocity_rad_s = Eigen::VectorXd::Constant(2, v_max);
  l.max_acceleration_rad_s2 = Eigen::VectorXd::Constant(2, a_max);
  l.max_duration_s = 600.0;
  return l;
}

// A running move's state: 1.5 rad/s and still accelerating at 4 rad/s².
const Eigen::Vector2d kQ0(0.3, -0.2), kDq0(1.5, -1.0), kDdq0(4.0, -3.0), kTarget(0.1, 0.1);

TEST(MoveViaRest, WhereNoDirectQuinticKeepsTheLimitsItStopsFirstThenMoves) {
  const RestQuinticLimits slow = limits(0.2, 0.2);  // asked of the move
  const RestQuinticLimits stop = limits(3.2, 4.0);  // the motion limits a hold stops with
  RestQuintic direct(2);
  ASSERT_FALSE(direct.plan_to(kQ0, kDq0, kDdq0, kTarget, slow));  // what makes this case
  MoveViaRest m(2);
  EXPECT_FALSE(m.plan_to(kQ0, kDq0, kDdq0, kTarget, slow, nullptr));  // a fixed-duration move
  ASSERT_TRUE(m.plan_to(kQ0, kDq0, kDdq0, kTarget, slow, &stop));
  ASSERT_GT(m.stop_duration_s(), 0.0);
  // The stop is hold's: the same duration and rest position as RestQuintic::plan_stop.
  RestQuintic hold(2);
  hold.plan_stop(kQ0, kDq0, kDdq0, stop);
  EXPECT_DOUBLE_EQ(m.stop_duration_s(), hold.duration_s());
  Eigen::VectorXd q(2), dq(2), ddq(2), q_prev(2), dq_prev(2), ddq_prev(2);
  m.sample(0.0, q, dq, ddq);
  EXPECT_TRUE(q.isApprox(kQ0) && dq.isApprox(kDq0) && ddq.isApprox(kDdq0));  // no jump at 0
  // Sampled every 0.1 ms: the stop within the stop limits, the move within the slow ones, and no
  // step in q, q̇, q̈ larger than a 0.1 ms step allows.
  constexpr double h = 1e-4;
  m.sample(0.0, q_prev, dq_prev, ddq_prev);
  for (double t = h; t <= m.duration_s() + 0.01; t += h) {
    m.sample(t, q, dq, ddq);
    const RestQuinticLimits& l = t < m.stop_duration_s() ? stop : slow;
    for (Eigen::Index i = 0; i < 2; ++i) {
      const double v_max =
          std::max(l.max_velocity_rad_s[i], t < m.stop_duration_s() ? std::abs(kDq0[i]) : 0.0);
      ASSERT_LE(std::abs(dq[i]), v_max * (1 + 1e-9)) << "t = " << t << ", joint " << i;
      ASSERT_LE(std::abs(ddq[i]),
                std::max(l.max_acceleration_rad_s2[i], std::abs(kDdq0[i])) * (1 + 1e-9))
          << "t = " << t;
      ASSERT_LE(std::abs(q[i] - q_prev[i]), 3.2 * h * (1 + 1e-6)) << "t = " << t;
      ASSERT_LE(std::abs(dq[i] - dq_prev[i]), 4.0 * h * (1 + 1e-6)) << "t = " << t;
      ASSERT_LE(std::abs(ddq[i] - ddq_prev[i]), 1.0) << "t = " << t;  // jerk-bounded, no step
    }
    q_prev = q;
    dq_prev = dq;
    ddq_prev = ddq;
  }
  // At the junction: at rest with zero acceleration where the stop comes to rest.
  m.sample(m.stop_duration_s(), q, dq, ddq);
  EXPECT_TRUE(q.isApprox(hold.end_position(), 1e-12));
  EXPECT_LT(dq.norm(), 1e-12);
  EXPECT_LT(ddq.norm(), 1e-9);
  // The end: the target, at rest, and standing there after it.
  m.sample(m.duration_s() + 1.0, q, dq, ddq);
  EXPECT_TRUE(q.isApprox(kTarget, 1e-12));
  EXPECT_EQ(dq.norm(), 0.0);
}

TEST(MoveViaRest, WhereTheDirectQuinticDoesItIsThePlan) {
  const RestQuinticLimits l = limits(3.2, 4.0);
  RestQuintic direct(2);
  ASSERT_TRUE(direct.plan_to(kQ0, kDq0, kDdq0, kTarget, l));
  MoveViaRest m(2);
  ASSERT_TRUE(m.plan_to(kQ0, kDq0, kDdq0, kTarget, l, &l));
  EXPECT_EQ(m.stop_duration_s(), 0.0);
  EXPECT_EQ(m.duration_s(), direct.duration_s());
  Eigen::VectorXd a(2), b(2), da(2), db(2), dda(2), ddb(2);
  for (double t = 0.0; t <= direct.duration_s(); t += 0.01) {
    m.sample(t, a, da, dda);
    direct.sample(t, b, db, ddb);
    EXPECT_EQ(a, b);
    EXPECT_EQ(da, db);
  }
}

TEST(MoveViaRest, NonFiniteInputsArePlannedNeither) {
  const RestQuinticLimits l = limits(1.0, 1.0);
  MoveViaRest m(2);
  const Eigen::Vector2d bad(std::nan(""), 0.0);
  EXPECT_FALSE(m.plan_to(kQ0, bad, kDdq0, kTarget, l, &l));
  EXPECT_FALSE(m.plan_to(kQ0, kDq0, kDdq0, bad, l, &l));
}

TEST(MoveViaRest, PlanningDoesNotAllocate) {
  const RestQuinticLimits slow = limits(0.2, 0.2), stop = limits(3.2, 4.0);
  MoveViaRest m(2);
  const Eigen::VectorXd q0 = kQ0, dq0 = kDq0, ddq0 = kDdq0, target = kTarget;
  Eigen::VectorXd q(2), dq(2), ddq(2);
  ctracc::test::NoAllocationScope scope;
  const bool ok = m.plan_to(q0, dq0, ddq0, target, slow, &stop);
  m.sample(0.5, q, dq, ddq);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(ok);
}

}  // namespace
