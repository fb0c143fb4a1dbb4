#include "ctracc/control/adaptive_fuzzy_bound.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "allocation_counter.hpp"
#include "ctracc/control/errors.hpp"

namespace ctracc::control {
namespace {

using ::testing::HasSubstr;

AdaptiveFuzzyBound::Options paper_options() {
  AdaptiveFuzzyBound::Options o;
  o.basis.inputs = std::vector<MembershipOptions>(4);
  return o;  // λ = 0.03, L = 20 (Step 4)
}

// Brute-force ξ(z) over all rules (a second FuzzyBasis instance, basis() never truncates; the
// basis itself is checked against literal (7) in fuzzy_basis_test.cpp).
Eigen::VectorXd full_xi(const AdaptiveFuzzyBound::Options& o, const Eigen::VectorXd& z) {
  FuzzyBasis basis(o.basis);
  basis.evaluate(z);
  Eigen::VectorXd xi(static_cast<Eigen::Index>(basis.rule_count()));
  basis.basis(xi);
  return xi;
}

TEST(AdaptiveFuzzyBound, RhoIsThetaTransposeXi) {
  AdaptiveFuzzyBound::Options o = paper_options();
  AdaptiveFuzzyBound bound(o);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd theta(625);
  for (Eigen::Index l = 0; l < 625; ++l) theta[l] = 100.0 * u(rng);
  bound.set_theta(theta);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::VectorXd z(4);
    for (Eigen::Index i = 0; i < 4; ++i) z[i] = -1.1 + 2.2 * u(rng);
    ASSERT_TRUE(bound.evaluate(z));
    const double exact = theta.dot(full_xi(o, z));
    EXPECT_LE(std::abs(bound.rho() - exact), 1e-12 * exact);
  }
}

// Θ concentrated on the one rule whose labels are all dropped at z: the truncated sum alone
// would return ~0; the guard detects that the bound is not met and sums all rules.
TEST(AdaptiveFuzzyBound, TruncationGuardKeepsRhoExactForAdversarialTheta) {
  AdaptiveFuzzyBound::Options o = paper_options();
  o.theta_max = 1e6;
  AdaptiveFuzzyBound bound(o);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(625);
  theta[0] = 1e6;  // rule (NB, NB, NB, NB)
  bound.set_theta(theta);
  const Eigen::VectorXd z = Eigen::VectorXd::Constant(4, 1.0);  // at PB: NB is negligible
  const std::uint64_t before = bound.full_evaluations();
  ASSERT_TRUE(bound.evaluate(z));
  EXPECT_GT(bound.full_evaluations(), before);
  const double exact = theta.dot(full_xi(o, z));
  EXPECT_GT(exact, 0.0);
  EXPECT_LE(std::abs(bound.rho() - exact), 1e-12 * exact);
  // A benign Θ at the same z needs no full sum.
  bound.set_theta(Eigen::VectorXd::Constant(625, 3.0));
  const std::uint64_t benign = bound.full_evaluations();
  ASSERT_TRUE(bound.evaluate(z));
  EXPECT_EQ(bound.full_evaluations(), benign);
  EXPECT_NEAR(bound.rho(), 3.0, 3e-15);
}

// The lazy, truncated update against an eager reference over all 625 rules:
// Θ ← clip(e^{−λ dt} Θ + (1 − e^{−λ dt})/λ · L ξ drive, 0, theta_max).
TEST(AdaptiveFuzzyBound, LazyUpdateMatchesEagerExactIntegration) {
  AdaptiveFuzzyBound::Options o = paper_options();
  o.lambda = 0.5;
  o.theta_initial = 2.0;
  o.theta_max = 2.5;  // reached by the most excited rules (they would pass 2.7 uncapped)
  AdaptiveFuzzyBound bound(o);
  Eigen::VectorXd reference = Eigen::VectorXd::Constant(625, 2.0);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd theta(625);
  for (int tick = 0; tick < 3000; ++tick) {
    Eigen::VectorXd z(4);
    for (Eigen::Index i = 0; i < 4; ++i) z[i] = std::sin(0.01 * tick * (i + 1)) * 1.2;
    const double drive = 2.0 * u(rng);
    const double dt = 0.001 + 0.01 * u(rng);
    ASSERT_TRUE(bound.evaluate(z));
    ASSERT_TRUE(bound.adapt(drive, dt));
    const Eigen::VectorXd xi = full_xi(o, z);
    const double decay = std::exp(-o.lambda * dt);
    reference = decay * reference + (1.0 - decay) / o.lambda * o.L * drive * xi;
    reference = reference.cwiseMin(o.theta_max);
  }
  bound.theta(theta);
  EXPECT_LE((theta - reference).cwiseAbs().maxCoeff(), 1e-11 * reference.cwiseAbs().maxCoeff());
  EXPECT_GE(theta.minCoeff(), 0.0);
  EXPECT_GT(bound.cap_hits(), 0u);  // the cap was reached and enforced
  EXPECT_LE(theta.maxCoeff(), o.theta_max);
}

// step() (fused, the controller's tick) against evaluate() + adapt() on a second instance, over
// dense and truncated ticks, with the cap active and through renormalisations of the scale.
TEST(AdaptiveFuzzyBound, FusedStepEqualsEvaluateThenAdapt) {
  AdaptiveFuzzyBound::Options o = paper_options();
  o.lambda = 40.0;  // scale passes 1e-100 every ~6 s
  o.theta_initial = 1.0;
  o.theta_max = 1.2;  // the most excited rules would settle near L ξ drive / λ ≈ 2
  AdaptiveFuzzyBound fused(o), reference(o);
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int tick = 0; tick < 4000; ++tick) {
    Eigen::VectorXd z(4);
    for (Eigen::Index i = 0; i < 4; ++i) z[i] = -1.3 + 2.6 * u(rng);
    if (tick % 3 == 0) z[tick % 4] = 1.0;  // truncated ticks
    const double drive = 20.0 * u(rng);
    const double dt = tick % 97 == 0 ? -1.0 : 0.002 + 0.002 * u(rng);  // some refused ticks
    ASSERT_TRUE(fused.step(z, drive, dt));
    ASSERT_TRUE(reference.evaluate(z));
    const bool adapted = reference.adapt(drive, dt);
    EXPECT_EQ(fused.adapted(), adapted);
    ASSERT_NEAR(fused.rho(), reference.rho(), 1e-13 * reference.rho()) << "tick " << tick;
  }
  Eigen::VectorXd a(625), b(625);
  fused.theta(a);
  reference.theta(b);
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-13 * b.maxCoeff());
  EXPECT_GT(fused.cap_hits(), 0u);
  EXPECT_EQ(fused.cap_hits(), reference.cap_hits());
}

TEST(AdaptiveFuzzyBound, PureDecayFollowsTheExponential) {
  AdaptiveFuzzyBound::Options o = paper_options();
  o.theta_initial = 10.0;
  AdaptiveFuzzyBound bound(o);
  for (int tick = 0; tick < 1000; ++tick) ASSERT_TRUE(bound.adapt(0.0, 0.01));
  // Θ(10 s) = 10 e^{−0.3}
  EXPECT_NEAR(bound.theta(17), 10.0 * std::exp(-0.3), 1e-12);
}

TEST(AdaptiveFuzzyBound, ConstantDriveApproachesTheEquilibriumOfTheSigmaModification) {
  // With Θ uniform and z fixed, ρ̇ = −λ ρ + L ‖s‖ Σ ξ² ... per rule: Θ_l → L ξ_l drive / λ.
  AdaptiveFuzzyBound::Options o = paper_options();
  o.lambda = 2.0;
  o.theta_max = 1e9;
  AdaptiveFuzzyBound bound(o);
  const Eigen::VectorXd z = Eigen::VectorXd::Constant(4, 0.1);
  for (int tick = 0; tick < 20000; ++tick) {
    ASSERT_TRUE(bound.evaluate(z));
    ASSERT_TRUE(bound.adapt(1.5, 0.001));
  }
  const Eigen::VectorXd xi = full_xi(o, z);
  for (Eigen::Index l = 0; l < 625; l += 31) {
    EXPECT_NEAR(bound.theta(static_cast<std::size_t>(l)), o.L * xi[l] * 1.5 / o.lambda,
                1e-12 + 1e-9 * o.L * xi[l] * 1.5 / o.lambda);
  }
}

TEST(AdaptiveFuzzyBound, RenormalisationOfTheGlobalDecayIsInvisible) {
  AdaptiveFuzzyBound::Options o = paper_options();
  o.lambda = 50.0;  // scale passes 1e-100 after ~4.6 s
  o.theta_initial = 1.0;
  AdaptiveFuzzyBound bound(o);
  Eigen::VectorXd reference = Eigen::VectorXd::Constant(625, 1.0);
  const double dt = 0.01;
  for (int tick = 0; tick < 1000; ++tick) {
    Eigen::VectorXd z = Eigen::VectorXd::Constant(4, std::cos(0.05 * tick));
    ASSERT_TRUE(bound.evaluate(z));
    ASSERT_TRUE(bound.adapt(0.3, dt));
    const double decay = std::exp(-o.lambda * dt);
    reference = decay * reference + (1.0 - decay) / o.lambda * o.L * 0.3 * full_xi(o, z);
  }
  Eigen::VectorXd theta(625);
  bound.theta(theta);
  EXPECT_TRUE(theta.allFinite());
  EXPECT_LE((theta - reference).cwiseAbs().maxCoeff(), 1e-11 * reference.maxCoeff());
}

TEST(AdaptiveFuzzyBound, RefusesBadTickData) {
  AdaptiveFuzzyBound bound(paper_options());
  bound.set_theta(Eigen::VectorXd::Constant(625, 1.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(bound.adapt(nan, 0.001));
  EXPECT_FALSE(bound.adapt(-1.0, 0.001));
  EXPECT_FALSE(bound.adapt(1.0, 0.0));
  EXPECT_FALSE(bound.adapt(1.0, -0.001));
  EXPECT_FALSE(bound.adapt(1.0, std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(bound.evaluate(Eigen::VectorXd::Constant(4, nan)));
  Eigen::VectorXd theta(625);
  bound.theta(theta);
  EXPECT_EQ(theta, Eigen::VectorXd::Constant(625, 1.0));
  EXPECT_TRUE(std::isfinite(bound.rho()));
}

TEST(AdaptiveFuzzyBound, EvaluateAndAdaptAllocateNothing) {
  AdaptiveFuzzyBound bound(paper_options());
  Eigen::VectorXd z(4);
  Eigen::VectorXd theta(625);
  {
    test::NoAllocationScope scope;
    for (int tick = 0; tick < 100; ++tick) {
      z.setConstant(std::sin(0.1 * tick));
      bound.evaluate(z);
      bound.adapt(0.5, 0.001);
      z[1] = tick % 2 == 0 ? 1.0 : 0.2;  // truncated and dense ticks
      bound.step(z, 0.5, 0.001);
    }
    bound.theta(theta);
    bound.reset();
    EXPECT_EQ(scope.allocations(), 0u);
  }
}

std::string options_error(const AdaptiveFuzzyBound::Options& o) {
  try {
    AdaptiveFuzzyBound bound(o);
  } catch (const ControlOptionsError& e) {
    return e.what();
  }
  return "(no ControlOptionsError thrown)";
}

TEST(AdaptiveFuzzyBound, RefusesInadmissibleOptions) {
  auto o = paper_options();
  o.lambda = -0.1;
  EXPECT_THAT(options_error(o), HasSubstr("lambda must be >= 0"));
  o = paper_options();
  o.L = 0.0;
  EXPECT_THAT(options_error(o), HasSubstr("L must be > 0"));
  o = paper_options();
  o.theta_max = std::numeric_limits<double>::infinity();
  EXPECT_THAT(options_error(o), HasSubstr("theta_max must be > 0"));
  o = paper_options();
  o.theta_initial = 1000.0;
  EXPECT_THAT(options_error(o), HasSubstr("theta_initial must lie in [0, theta_max]"));
}

TEST(AdaptiveFuzzyBound, SetThetaValidates) {
  AdaptiveFuzzyBound bound(paper_options());
  EXPECT_THROW(bound.set_theta(Eigen::VectorXd::Zero(624)), ControlOptionsError);
  Eigen::VectorXd theta = Eigen::VectorXd::Constant(625, 1.0);
  theta[7] = -1e-9;
  EXPECT_THAT([&] { bound.set_theta(theta); },
              ::testing::ThrowsMessage<ControlOptionsError>(HasSubstr("Theta[7]")));
  theta[7] = 101.0;
  EXPECT_THROW(bound.set_theta(theta), ControlOptionsError);
  theta[7] = 5.0;
  bound.set_theta(theta);
  Eigen::VectorXd back(625);
  bound.theta(back);
  EXPECT_EQ(back, theta);
}

}  // namespace
}  // namespace ctracc::control
