#include "ctracc/traj/sinusoid_reference.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "allocation_counter.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {
namespace {

constexpr double kPi = std::numbers::pi;

// The paper's qd written out by hand, with its derivatives differentiated by hand.
TEST(SinusoidReference, DefaultIsThePapersTrajectory) {
  const SinusoidReference ref;
  ASSERT_EQ(ref.dof(), 2u);
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  for (double t : {0.0, 0.3, 1.0, 2.5, 7.7, 100.0}) {
    ref.sample(t, qd, dqd, ddqd);
    EXPECT_NEAR(qd[0], 0.5 * std::cos(t) + 0.2 * std::sin(3 * t), 1e-14);
    EXPECT_NEAR(dqd[0], -0.5 * std::sin(t) + 0.6 * std::cos(3 * t), 1e-14);
    EXPECT_NEAR(ddqd[0], -0.5 * std::cos(t) - 1.8 * std::sin(3 * t), 1e-13);
    EXPECT_NEAR(qd[1], -0.2 * std::sin(2 * t) - 0.5 * std::cos(t), 1e-14);
    EXPECT_NEAR(dqd[1], -0.4 * std::cos(2 * t) + 0.5 * std::sin(t), 1e-14);
    EXPECT_NEAR(ddqd[1], 0.8 * std::sin(2 * t) + 0.5 * std::cos(t), 1e-13);
  }
  ASSERT_TRUE(ref.period_s().has_value());
  EXPECT_NEAR(*ref.period_s(), 2 * kPi, 1e-15);
  EXPECT_TRUE(std::isinf(ref.duration_s()));
}

// Central differences: |(f(t+h) − f(t−h)) / 2h − f'(t)| <= h²/6 max|f'''| + eps max|f| / h. With
// the amplitudes (<= 0.7 per joint in total) and ω <= 4 below, max|f'''| <= 0.7 · 64 (for f = qd),
// 0.7 · 256 (for f = q̇d); h = 1e-4 gives a bound under 1e-6, used as the tolerance.
TEST(SinusoidReference, DerivativesMatchFiniteDifferences) {
  SinusoidReferenceOptions options;
  options.joints = {SinusoidJoint{0.1, {{0.7, 0.2, -0.1}, {4.0, 0.05, 0.1}}},
                    SinusoidJoint{-0.3, {{2.5, -0.3, 0.2}}}, SinusoidJoint{1.0, {}}};
  const SinusoidReference ref(options);
  Eigen::VectorXd q(3), dq(3), ddq(3), qp(3), dqp(3), ddqp(3), qm(3), dqm(3), ddqm(3);
  const double h = 1e-4;
  for (double t = -3.0; t < 10.0; t += 0.37) {
    ref.sample(t, q, dq, ddq);
    ref.sample(t + h, qp, dqp, ddqp);
    ref.sample(t - h, qm, dqm, ddqm);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR((qp[j] - qm[j]) / (2 * h), dq[j], 1e-6) << "t " << t << " joint " << j;
      EXPECT_NEAR((dqp[j] - dqm[j]) / (2 * h), ddq[j], 1e-6) << "t " << t << " joint " << j;
    }
  }
  EXPECT_EQ(q[2], 1.0);  // offset only
  EXPECT_EQ(dq[2], 0.0);
}

TEST(SinusoidReference, PeriodIsDerivedFromCommensurateFrequencies) {
  auto period = [](std::vector<double> omegas) {
    SinusoidJoint joint;
    for (double w : omegas) {
      joint.terms.push_back({w, 1.0, 0.0});
    }
    return fundamental_period_s({joint});
  };
  EXPECT_NEAR(*period({2.0, 3.0}), 2 * kPi, 1e-12);
  EXPECT_NEAR(*period({1.5, 2.5}), 4 * kPi, 1e-12);  // ω0 = 0.5
  EXPECT_NEAR(*period({4.0}), kPi / 2, 1e-12);
  EXPECT_FALSE(period({1.0, std::sqrt(2.0)}).has_value());
  EXPECT_FALSE(period({}).has_value());
  // A term with zero amplitude does not count.
  EXPECT_NEAR(*fundamental_period_s({SinusoidJoint{0.0, {{1.0, 1.0, 0.0}, {0.1, 0.0, 0.0}}}}),
              2 * kPi, 1e-12);

  SinusoidReferenceOptions options;
  options.period_s = 3.0;
  EXPECT_EQ(*SinusoidReference(options).period_s(), 3.0);
}

TEST(SinusoidReference, InvalidTermsNameJointAndTerm) {
  SinusoidReferenceOptions options;
  options.joints[1].terms[1].omega_rad_s = -1.0;
  EXPECT_THAT([&] { SinusoidReference ref(options); },
              ::testing::ThrowsMessage<TrajectoryError>(::testing::StrEq(
                  "sinusoid trajectory joint 2 term 2: omega_rad_s -1: must be finite and >= 0")));
  options = {};
  options.joints[0].terms[0].b_sin = std::nan("");
  EXPECT_THROW(SinusoidReference{options}, TrajectoryError);
  options = {};
  options.joints.clear();
  EXPECT_THROW(SinusoidReference{options}, TrajectoryError);
  options = {};
  options.period_s = -1.0;
  EXPECT_THROW(SinusoidReference{options}, TrajectoryError);
}

TEST(SinusoidReference, SampleDoesNotAllocate) {
  const SinusoidReference ref;
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  ctracc::test::NoAllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    ref.sample(k * 1e-3, qd, dqd, ddqd);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace ctracc::traj
