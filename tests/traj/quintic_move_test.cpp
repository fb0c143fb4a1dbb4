#include "ctracc/traj/quintic_move.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "allocation_counter.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {
namespace {

using ::testing::HasSubstr;

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) {
    v[i++] = x;
  }
  return v;
}

// Dense sampling of the move: largest |q̇| and |q̈| per joint (independent of quintic_peaks).
struct SampledPeaks {
  Eigen::VectorXd velocity, acceleration;
};
SampledPeaks sample_peaks(const QuinticMove& move, int samples = 20000) {
  const auto n = static_cast<Eigen::Index>(move.dof());
  SampledPeaks p{Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
  Eigen::VectorXd q(n), dq(n), ddq(n);
  for (int k = 0; k <= samples; ++k) {
    move.sample(move.duration_s() * k / samples, q, dq, ddq);
    p.velocity = p.velocity.cwiseMax(dq.cwiseAbs());
    p.acceleration = p.acceleration.cwiseMax(ddq.cwiseAbs());
  }
  return p;
}

TEST(QuinticCoefficients, MeetEveryBoundaryCondition) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 100; ++trial) {
    const double q0 = u(rng), v0 = u(rng), a0 = u(rng), q1 = u(rng), v1 = u(rng), a1 = u(rng);
    const double T = 0.2 + std::abs(u(rng));
    double c[6];
    quintic_coefficients(q0, v0, a0, q1, v1, a1, T, c);
    QuinticMove move(MoveBoundary{vec({q0}), vec({v0}), vec({a0})},
                     MoveBoundary{vec({q1}), vec({v1}), vec({a1})}, T);
    Eigen::VectorXd q(1), dq(1), ddq(1);
    move.sample(0.0, q, dq, ddq);
    EXPECT_NEAR(q[0], q0, 1e-12);
    EXPECT_NEAR(dq[0], v0, 1e-12);
    EXPECT_NEAR(ddq[0], a0, 1e-12);
    move.sample(T, q, dq, ddq);
    EXPECT_NEAR(q[0], q1, 1e-10);
    EXPECT_NEAR(dq[0], v1, 1e-10);
    EXPECT_NEAR(ddq[0], a1, 1e-9);
  }
}

// Minimum jerk: q(s) = q0 + Δ (10 s³ − 15 s⁴ + 6 s⁵), written out independently.
TEST(QuinticMove, RestToRestIsTheMinimumJerkProfile) {
  const QuinticMove move(MoveBoundary::at_rest(vec({0.2})), MoveBoundary::at_rest(vec({1.0})), 2.0);
  Eigen::VectorXd q(1), dq(1), ddq(1);
  for (double t = 0.0; t <= 2.0; t += 0.05) {
    const double s = t / 2.0;
    move.sample(t, q, dq, ddq);
    EXPECT_NEAR(q[0], 0.2 + 0.8 * (10 * s * s * s - 15 * s * s * s * s + 6 * std::pow(s, 5)),
                1e-14);
    EXPECT_NEAR(dq[0], 0.8 / 2.0 * (30 * s * s - 60 * s * s * s + 30 * s * s * s * s), 1e-14);
  }
  // Peaks of the closed form: 15/8 Δ/T and 10/√3 Δ/T².
  EXPECT_NEAR(move.peaks(0).velocity, 15.0 / 8.0 * 0.8 / 2.0, 1e-14);
  EXPECT_NEAR(move.peaks(0).acceleration, 10.0 / std::sqrt(3.0) * 0.8 / 4.0, 1e-13);
}

// Rest to rest, the planned T is the closed-form minimum: the velocity limit binds for a long
// slow move, the acceleration limit for a short one, and the limiting joint sits on its limit.
TEST(QuinticMove, RestToRestDurationIsTheClosedFormMinimum) {
  QuinticMoveOptions options;
  options.max_velocity_rad_s = {0.5, 2.0};
  options.max_acceleration_rad_s2 = {10.0, 1.0};
  const QuinticMove move(MoveBoundary::at_rest(vec({0.0, 0.0})),
                         MoveBoundary::at_rest(vec({2.0, -0.5})), options);
  const double T_v = 15.0 * 2.0 / (8.0 * 0.5);                  // joint 1, velocity: 7.5 s
  const double T_a = std::sqrt(10.0 * 0.5 / (std::sqrt(3.0)));  // joint 2, acceleration: 1.7 s
  EXPECT_NEAR(move.duration_s(), std::max(T_v, T_a), 1e-12);
  EXPECT_NEAR(move.peaks(0).velocity, 0.5, 1e-12);
  const SampledPeaks sampled = sample_peaks(move);
  EXPECT_LE(sampled.velocity[0], 0.5 * (1 + 1e-12));
  EXPECT_LE(sampled.velocity[1], 2.0);
  EXPECT_LE(sampled.acceleration[0], 10.0);
  EXPECT_LE(sampled.acceleration[1], 1.0);

  options.max_velocity_rad_s = {10.0};
  options.max_acceleration_rad_s2 = {0.1};
  const QuinticMove short_move(MoveBoundary::at_rest(vec({0.0})), MoveBoundary::at_rest(vec({0.3})),
                               options);
  EXPECT_NEAR(short_move.duration_s(), std::sqrt(10.0 * 0.3 / (std::sqrt(3.0) * 0.1)), 1e-12);
  EXPECT_NEAR(short_move.peaks(0).acceleration, 0.1, 1e-12);
}

TEST(QuinticMove, TinyStepTakesTheMinimumDuration) {
  QuinticMoveOptions options;
  options.min_duration_s = 0.25;
  const QuinticMove move(MoveBoundary::at_rest(vec({0.0})), MoveBoundary::at_rest(vec({1e-6})),
                         options);
  EXPECT_EQ(move.duration_s(), 0.25);
}

// Approaching the paper's start state (qd(0) = (0.5, −0.5), q̇d(0) = (0.6, −0.4),
// q̈d(0) = (−0.5, 0.5)) from rest at the origin: the quintic matches the moving goal, every limit
// holds (checked by dense sampling, not by the planner's own peaks), and the duration is close to
// minimal: 1 % shorter breaks a limit.
TEST(QuinticMove, MovingGoalRespectsLimitsWithANearMinimalDuration) {
  QuinticMoveOptions options;
  options.max_velocity_rad_s = {0.8};
  options.max_acceleration_rad_s2 = {1.0};
  const MoveBoundary start = MoveBoundary::at_rest(vec({0.0, 0.0}));
  const MoveBoundary goal{vec({0.5, -0.5}), vec({0.6, -0.4}), vec({-0.5, 0.5})};
  const QuinticMove move(start, goal, options);
  const SampledPeaks sampled = sample_peaks(move);
  for (int j = 0; j < 2; ++j) {
    EXPECT_LE(sampled.velocity[j], 0.8 * (1 + 1e-9)) << j;
    EXPECT_LE(sampled.acceleration[j], 1.0 * (1 + 1e-9)) << j;
    EXPECT_LE(move.peaks(static_cast<std::size_t>(j)).velocity, 0.8 * (1 + 1e-9));
    // The planner's exact peaks agree with dense sampling (to the sampling resolution).
    EXPECT_NEAR(move.peaks(static_cast<std::size_t>(j)).velocity, sampled.velocity[j], 1e-6);
    EXPECT_NEAR(move.peaks(static_cast<std::size_t>(j)).acceleration, sampled.acceleration[j],
                1e-6);
  }
  Eigen::VectorXd q(2), dq(2), ddq(2);
  move.sample(move.duration_s(), q, dq, ddq);
  EXPECT_NEAR((q - goal.q).norm(), 0.0, 1e-12);
  EXPECT_NEAR((dq - goal.dq).norm(), 0.0, 1e-12);
  EXPECT_NEAR((ddq - goal.ddq).norm(), 0.0, 1e-11);

  const QuinticMove shorter(start, goal, 0.99 * move.duration_s());
  const SampledPeaks too_fast = sample_peaks(shorter);
  const bool breaks_a_limit =
      (too_fast.velocity.array() > 0.8).any() || (too_fast.acceleration.array() > 1.0).any();
  EXPECT_TRUE(breaks_a_limit);
}

TEST(QuinticMove, DerivativesMatchFiniteDifferences) {
  const QuinticMove move(MoveBoundary{vec({0.1, -1.0}), vec({0.2, 0.0}), vec({0.0, 0.3})},
                         MoveBoundary{vec({1.0, 0.5}), vec({-0.1, 0.4}), vec({0.2, -0.2})}, 3.0);
  Eigen::VectorXd q(2), dq(2), ddq(2), qp(2), dqp(2), ddqp(2), qm(2), dqm(2), ddqm(2);
  const double h = 1e-5;
  for (double t = 0.01; t < 2.99; t += 0.1) {
    move.sample(t, q, dq, ddq);
    move.sample(t + h, qp, dqp, ddqp);
    move.sample(t - h, qm, dqm, ddqm);
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR((qp[j] - qm[j]) / (2 * h), dq[j], 1e-8);
      EXPECT_NEAR((dqp[j] - dqm[j]) / (2 * h), ddq[j], 1e-8);
    }
  }
}

TEST(QuinticMove, OutsideTheMoveItHoldsItsEnds) {
  const MoveBoundary start = MoveBoundary::at_rest(vec({0.3}));
  const MoveBoundary goal{vec({1.0}), vec({0.2}), vec({0.1})};
  const QuinticMove move(start, goal, 2.0);
  Eigen::VectorXd q(1), dq(1), ddq(1);
  move.sample(-1.0, q, dq, ddq);
  EXPECT_EQ(q[0], 0.3);
  EXPECT_EQ(dq[0], 0.0);
  move.sample(2.5, q, dq, ddq);
  EXPECT_EQ(q[0], 1.0);
  EXPECT_EQ(dq[0], 0.0);
  EXPECT_EQ(ddq[0], 0.0);
}

TEST(QuinticMove, InvalidRequestsAreRefusedNamingTheJoint) {
  const MoveBoundary start = MoveBoundary::at_rest(vec({0.0, 0.0}));
  QuinticMoveOptions options;
  options.max_velocity_rad_s = {0.5};
  options.max_acceleration_rad_s2 = {1.0};
  const MoveBoundary too_fast{vec({0.5, -0.5}), vec({0.1, -0.6}), vec({0.0, 0.0})};
  EXPECT_THAT([&] { QuinticMove move(start, too_fast, options); },
              ::testing::ThrowsMessage<TrajectoryError>(::testing::StrEq(
                  "approach: joint 2 must move at the trajectory's start velocity -0.6 rad/s and "
                  "acceleration 0 rad/s², beyond its limits 0.5 rad/s, 1 rad/s²")));
  options.max_velocity_rad_s = {0.5, 0.5, 0.5};
  EXPECT_THAT(
      [&] {
        QuinticMove move(start, MoveBoundary::at_rest(vec({1.0, 1.0})), options);
      },
      ::testing::ThrowsMessage<TrajectoryError>(::testing::StrEq(
          "approach max_velocity_rad_s: 3 values for 2 joints (give one, or one per joint)")));
  options.max_velocity_rad_s = {0.5, 0.0};
  EXPECT_THROW(QuinticMove(start, MoveBoundary::at_rest(vec({1.0, 1.0})), options),
               TrajectoryError);
  options.max_velocity_rad_s = {0.5};
  options.max_duration_s = 1.0;
  // Rest to rest needs 15 · 10 / (8 · 0.5) = 37.5 s.
  EXPECT_THAT(
      [&] {
        QuinticMove move(start, MoveBoundary::at_rest(vec({10.0, 0.0})), options);
      },
      ::testing::ThrowsMessage<TrajectoryError>(HasSubstr("beyond max_duration_s 1 s")));
  // The same with a moving goal: the search finds 34.6 s, beyond the maximum.
  EXPECT_THAT(
      [&] {
        QuinticMove move(start, MoveBoundary{vec({10.0, 0.0}), vec({0.1, 0.0}), vec({0.0, 0.0})},
                         options);
      },
      ::testing::ThrowsMessage<TrajectoryError>(HasSubstr("beyond max_duration_s 1 s")));
  options.max_acceleration_rad_s2 = {0.2};
  // Already there but moving at 0.45 rad/s: accelerating to it at 0.2 rad/s² takes > 1 s.
  EXPECT_THAT(
      [&] {
        QuinticMove move(start, MoveBoundary{vec({0.0, 0.0}), vec({0.45, 0.0}), vec({0.0, 0.0})},
                         options);
      },
      ::testing::ThrowsMessage<TrajectoryError>(
          HasSubstr("no duration up to max_duration_s 1 s keeps joint 1")));
  EXPECT_THROW(QuinticMove(start, MoveBoundary::at_rest(vec({1.0})), 1.0), TrajectoryError);
  EXPECT_THROW(QuinticMove(MoveBoundary::at_rest(vec({std::nan(""), 0.0})),
                           MoveBoundary::at_rest(vec({1.0, 1.0})), 1.0),
               TrajectoryError);
}

TEST(QuinticMove, SampleDoesNotAllocate) {
  const QuinticMove move(MoveBoundary::at_rest(Eigen::VectorXd::Zero(6)),
                         MoveBoundary::at_rest(Eigen::VectorXd::Ones(6)), QuinticMoveOptions{});
  Eigen::VectorXd q(6), dq(6), ddq(6);
  ctracc::test::NoAllocationScope scope;
  for (int k = -5; k < 10000; ++k) {
    move.sample(k * 1e-3, q, dq, ddq);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace ctracc::traj
