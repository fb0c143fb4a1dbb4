#include "ctracc/traj/approach_then_track.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "allocation_counter.hpp"
#include "ctracc/traj/csv_reference.hpp"
#include "ctracc/traj/hold_reference.hpp"
#include "ctracc/traj/sinusoid_reference.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {
namespace {

QuinticMoveOptions paper_limits() {
  QuinticMoveOptions options;
  options.max_velocity_rad_s = {1.0};
  options.max_acceleration_rad_s2 = {2.0};
  return options;
}

TEST(ApproachThenTrack, StartsAtRestAtTheMeasuredPosition) {
  const Eigen::Vector2d measured(0.1, -0.2);
  const ApproachThenTrack ref(std::make_unique<SinusoidReference>(), measured, paper_limits());
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  ref.sample(0.0, qd, dqd, ddqd);
  EXPECT_EQ(qd, Eigen::VectorXd(measured));
  EXPECT_EQ(dqd.norm(), 0.0);
  EXPECT_EQ(ddqd.norm(), 0.0);
  EXPECT_GT(ref.approach_duration_s(), 0.0);
  EXPECT_TRUE(std::isinf(ref.duration_s()));
  EXPECT_NEAR(*ref.period_s(), 2 * std::numbers::pi, 1e-15);
}

// After the approach the reference is the trajectory on its own clock, sample for sample; at the
// switch position, velocity and acceleration are continuous (the approach ends on the
// trajectory's start state; across ±ε they change only by O(ε) because the jerk is bounded).
TEST(ApproachThenTrack, SwitchIsContinuousAndTrackingTimeStartsAtZero) {
  const ApproachThenTrack ref(std::make_unique<SinusoidReference>(), Eigen::Vector2d(0.0, 0.0),
                              paper_limits());
  const SinusoidReference paper;
  const double Ta = ref.approach_duration_s();
  Eigen::VectorXd a(2), da(2), dda(2), b(2), db(2), ddb(2);

  ref.approach().sample(Ta, a, da, dda);
  paper.sample(0.0, b, db, ddb);
  EXPECT_NEAR((a - b).norm(), 0.0, 1e-12);
  EXPECT_NEAR((da - db).norm(), 0.0, 1e-12);
  EXPECT_NEAR((dda - ddb).norm(), 0.0, 1e-11);

  const double eps = 1e-7;
  ref.sample(Ta - eps, a, da, dda);
  ref.sample(Ta + eps, b, db, ddb);
  EXPECT_LT((a - b).norm(), 1e-6);
  EXPECT_LT((da - db).norm(), 1e-6);
  EXPECT_LT((dda - ddb).norm(), 1e-5);

  for (double t : {0.0, 0.5, 3.0, 10.0}) {
    ref.sample(Ta + t, a, da, dda);
    paper.sample(t, b, db, ddb);
    EXPECT_EQ(a, b) << t;
    EXPECT_EQ(da, db) << t;
    EXPECT_EQ(dda, ddb) << t;
    EXPECT_DOUBLE_EQ(ref.tracking_time_s(Ta + t), t);
  }
  EXPECT_FALSE(ref.tracking(Ta - eps));
  EXPECT_TRUE(ref.tracking(Ta));
}

TEST(ApproachThenTrack, ApproachRespectsTheLimits) {
  const ApproachThenTrack ref(std::make_unique<SinusoidReference>(), Eigen::Vector2d(-1.0, 1.2),
                              paper_limits());
  Eigen::VectorXd q(2), dq(2), ddq(2);
  const double Ta = ref.approach_duration_s();
  for (int k = 0; k <= 20000; ++k) {
    ref.sample(Ta * k / 20000.0, q, dq, ddq);
    EXPECT_LE(dq.cwiseAbs().maxCoeff(), 1.0 * (1 + 1e-9)) << k;
    EXPECT_LE(ddq.cwiseAbs().maxCoeff(), 2.0 * (1 + 1e-9)) << k;
  }
}

TEST(ApproachThenTrack, FiniteTrajectoryHoldsAfterItsEnd) {
  std::istringstream in("t,q1\n0,0.5\n1,0.7\n2,0.6\n");
  auto csv = std::make_unique<CsvReference>(in, "traj.csv", CsvReferenceOptions{});
  const ApproachThenTrack ref(std::move(csv), Eigen::VectorXd::Constant(1, 0.0), paper_limits());
  EXPECT_NEAR(ref.duration_s(), ref.approach_duration_s() + 2.0, 1e-12);
  Eigen::VectorXd q(1), dq(1), ddq(1);
  ref.sample(ref.duration_s() + 1.0, q, dq, ddq);
  EXPECT_EQ(q[0], 0.6);
  EXPECT_EQ(dq[0], 0.0);
  EXPECT_FALSE(ref.period_s().has_value());
}

TEST(ApproachThenTrack, AlreadyAtAHoldTakesTheMinimumDuration) {
  QuinticMoveOptions options = paper_limits();
  options.min_duration_s = 0.2;
  const Eigen::Vector3d p(0.1, 0.2, 0.3);
  const ApproachThenTrack ref(std::make_unique<HoldReference>(HoldReferenceOptions{p}), p, options);
  EXPECT_EQ(ref.approach_duration_s(), 0.2);
  Eigen::VectorXd q(3), dq(3), ddq(3);
  ref.sample(0.1, q, dq, ddq);
  EXPECT_NEAR((q - Eigen::VectorXd(p)).norm(), 0.0, 1e-15);
}

TEST(ApproachThenTrack, BadInputIsRefused) {
  EXPECT_THROW(ApproachThenTrack(nullptr, Eigen::Vector2d::Zero(), paper_limits()),
               TrajectoryError);
  EXPECT_THAT(
      [&] {
        ApproachThenTrack ref(std::make_unique<SinusoidReference>(), Eigen::Vector3d::Zero(),
                              paper_limits());
      },
      ::testing::ThrowsMessage<TrajectoryError>(
          ::testing::StrEq("approach: measured position has 3 joints, the trajectory 2")));
  EXPECT_THROW(ApproachThenTrack(std::make_unique<SinusoidReference>(),
                                 Eigen::Vector2d(0.0, std::nan("")), paper_limits()),
               TrajectoryError);
  QuinticMoveOptions slow;
  slow.max_velocity_rad_s = {0.5};  // the paper's q̇d1(0) = 0.6 rad/s is beyond it
  EXPECT_THROW(
      ApproachThenTrack(std::make_unique<SinusoidReference>(), Eigen::Vector2d::Zero(), slow),
      TrajectoryError);
}

TEST(ApproachThenTrack, SampleDoesNotAllocateAcrossTheSwitch) {
  const ApproachThenTrack ref(std::make_unique<SinusoidReference>(), Eigen::Vector2d(0.3, 0.0),
                              paper_limits());
  Eigen::VectorXd q(2), dq(2), ddq(2);
  ctracc::test::NoAllocationScope scope;
  for (int k = 0; k < 20000; ++k) {
    ref.sample(k * 1e-3, q, dq, ddq);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace ctracc::traj
