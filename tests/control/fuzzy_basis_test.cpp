#include "ctracc/control/fuzzy_basis.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/control/errors.hpp"

namespace ctracc::control {
namespace {

using ::testing::HasSubstr;

// Literal (7): numerator Π_i μ(z_i) of rule l, denominator the sum of the numerators of all
// rules, with μ = exp(−(z − c)² / (2σ²)) and the rule index of fuzzy_basis.hpp. Numerator and
// denominator are both divided by the largest numerator (a common factor, so (7) is unchanged)
// so that the products of many small memberships do not underflow.
Eigen::VectorXd brute_force_basis(const std::vector<MembershipOptions>& inputs,
                                  const Eigen::VectorXd& z) {
  std::size_t rules = 1;
  for (const auto& in : inputs) rules *= in.centres.size();
  Eigen::VectorXd log_numerator(static_cast<Eigen::Index>(rules));
  for (std::size_t l = 0; l < rules; ++l) {
    std::size_t rest = l;
    double log_product = 0.0;
    for (std::size_t i = inputs.size(); i-- > 0;) {
      const std::size_t K = inputs[i].centres.size();
      const std::size_t k = rest % K;
      rest /= K;
      const double sigma = inputs[i].sigmas.size() == 1 ? inputs[i].sigmas[0] : inputs[i].sigmas[k];
      const double d = z[static_cast<Eigen::Index>(i)] - inputs[i].centres[k];
      log_product += -d * d / (2.0 * sigma * sigma);  // log μ
    }
    log_numerator[static_cast<Eigen::Index>(l)] = log_product;
  }
  const Eigen::VectorXd numerator =
      (log_numerator.array() - log_numerator.maxCoeff()).exp().matrix();
  return numerator / numerator.sum();
}

std::vector<MembershipOptions> paper_inputs() {
  return std::vector<MembershipOptions>(4);
}

TEST(FuzzyBasis, PaperDefaults) {
  const MembershipOptions m;
  EXPECT_EQ(m.centres, (std::vector<double>{-1.0, -0.5, 0.0, 0.5, 1.0}));
  EXPECT_EQ(m.sigmas, (std::vector<double>{0.2124}));
  FuzzyBasis basis({paper_inputs()});
  EXPECT_EQ(basis.rule_count(), 625u);
  EXPECT_EQ(basis.input_count(), 4u);
}

TEST(FuzzyBasis, FactorisedBasisEqualsLiteralEquation7) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  // The paper's rule base, and irregular ones with per-label sigmas.
  std::vector<std::vector<MembershipOptions>> bases{paper_inputs()};
  {
    MembershipOptions a{{-2.0, 0.1, 0.3, 1.7}, {0.5, 0.2, 0.3, 0.8}};
    MembershipOptions b{{0.0, 1.0, 2.0}, {0.6}};
    MembershipOptions c{{0.5}, {1.0}};
    bases.push_back({a, b, c});
    bases.push_back({b});
    bases.push_back({a, a, b, b, c});
  }
  for (const auto& inputs : bases) {
    FuzzyBasis basis({inputs});
    Eigen::VectorXd xi(static_cast<Eigen::Index>(basis.rule_count()));
    for (int trial = 0; trial < 100; ++trial) {
      Eigen::VectorXd z(static_cast<Eigen::Index>(inputs.size()));
      for (Eigen::Index i = 0; i < z.size(); ++i) z[i] = u(rng);
      ASSERT_TRUE(basis.evaluate(z));
      basis.basis(xi);
      const Eigen::VectorXd expected = brute_force_basis(inputs, z);
      for (Eigen::Index l = 0; l < xi.size(); ++l) {
        ASSERT_NEAR(xi[l], expected[l], 1e-15 + 1e-13 * expected[l]) << "rule " << l;
      }
      EXPECT_NEAR(xi.sum(), 1.0, 1e-14);
    }
  }
}

// ρ = Θᵀ ξ over the kept rules against the brute-force full product: the truncation error is
// below 1e-12 ρ, also for a Θ concentrated on rules far from z (the guard then sums all rules).
TEST(FuzzyBasis, TruncatedSumWithinOneTrillionthOfBruteForce) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto inputs = paper_inputs();
  FuzzyBasis basis({inputs});
  std::size_t truncated = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Eigen::VectorXd z(4);
    for (Eigen::Index i = 0; i < 4; ++i) z[i] = -1.2 + 2.4 * u(rng);
    if (trial % 4 == 0) z[trial % 3] = (trial % 8 == 0 ? 1.0 : -1.0);  // at the edge labels
    ASSERT_TRUE(basis.evaluate(z));
    const Eigen::VectorXd exact_xi = brute_force_basis(inputs, z);
    Eigen::VectorXd theta(625);
    for (Eigen::Index l = 0; l < 625; ++l) theta[l] = 100.0 * u(rng);
    double kept_sum = 0.0;
    const std::size_t active = basis.materialise_active();
    for (std::size_t j = 0; j < active; ++j) {
      kept_sum += theta[static_cast<Eigen::Index>(basis.active_rules()[j])] * basis.active_xi()[j];
    }
    const double exact = theta.dot(exact_xi);
    EXPECT_LE(std::abs(kept_sum - exact), 1e-12 * exact) << "trial " << trial;
    // The a-priori bound of the header holds.
    EXPECT_LE(exact - kept_sum, theta.maxCoeff() * basis.dropped_mass() + 1e-14 * exact);
    if (!basis.all_active()) ++truncated;
  }
  EXPECT_GT(truncated, 50u);  // the truncation is exercised
}

// The one-exponential evaluation of uniform grids against the per-label one: the same grid once
// as given (uniform) and once with a per-label σ list of equal values... which is still uniform,
// so the reference perturbs one centre by 1e-9 (generic path, ν changes by ~1e-8 at most).
TEST(FuzzyBasis, UniformGridPathMatchesGenericPath) {
  MembershipOptions uniform{{-1.0, -0.5, 0.0, 0.5, 1.0}, {0.2124}};
  MembershipOptions wide{{-3.0, -1.0, 1.0, 3.0}, {1.5}};
  MembershipOptions narrow{{0.0, 1.0, 2.0}, {0.05}};      // a² (K − 1) = 400: still uniform
  MembershipOptions too_narrow{{0.0, 1.0, 2.0}, {0.02}};  // a² (K − 1) = 2500: generic
  FuzzyBasis basis({{uniform, wide, narrow, too_narrow}});
  EXPECT_TRUE(basis.uniform_grid(0));
  EXPECT_TRUE(basis.uniform_grid(1));
  EXPECT_TRUE(basis.uniform_grid(2));
  EXPECT_FALSE(basis.uniform_grid(3));
  FuzzyBasis irregular(
      {{MembershipOptions{{-1.0, -0.5, 0.0, 0.5, 1.0}, {0.2124, 0.2124, 0.2125, 0.2124, 0.2124}}}});
  EXPECT_FALSE(irregular.uniform_grid(0));
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::VectorXd z(4);
    for (Eigen::Index i = 0; i < 4; ++i) z[i] = u(rng);
    if (trial % 10 == 0) z[0] = 0.25 * (trial % 9) - 1.0;  // on and between centres exactly
    ASSERT_TRUE(basis.evaluate(z));
    const Eigen::VectorXd expected = brute_force_basis({uniform, wide, narrow, too_narrow}, z);
    Eigen::VectorXd xi(basis.rule_count());
    basis.basis(xi);
    // The exponents reach a² (K − 1) = 400 for `narrow`: a relative rounding of 400 eps per
    // factor is the conditioning of (7) itself, for either evaluation (the paper's grid, with
    // a² = 2.8, is held to 1e-13 in FactorisedBasisEqualsLiteralEquation7).
    for (Eigen::Index l = 0; l < xi.size(); ++l) {
      ASSERT_NEAR(xi[l], expected[l], 1e-15 + 1e-11 * expected[l]) << "trial " << trial;
    }
    EXPECT_NEAR(xi.sum(), 1.0, 1e-14);
  }
  // Far beyond both ends of a uniform grid.
  for (double far : {-1e300, -1e20, 1e20, 1e300}) {
    Eigen::VectorXd z = Eigen::VectorXd::Constant(4, far);
    ASSERT_TRUE(basis.evaluate(z));
    const std::size_t end = far < 0 ? 0 : 4;
    EXPECT_EQ(basis.normalised_membership(0, end), 1.0);
    EXPECT_EQ(basis.normalised_membership(0, 2), 0.0);
  }
}

TEST(FuzzyBasis, TruncationDropsFarLabelsOnly) {
  FuzzyBasis basis({paper_inputs()});
  Eigen::VectorXd z = Eigen::VectorXd::Constant(4, 1.0);
  ASSERT_TRUE(basis.evaluate(z));
  // At z = 1 only the label at −1 (distance 2, four spacings, ν ≈ 5.6e-20) is negligible.
  EXPECT_EQ(basis.materialise_active(), 256u);
  EXPECT_FALSE(basis.all_active());
  EXPECT_EQ(basis.head_count(), 4u);
  EXPECT_EQ(basis.tail_size(), 64u);
  // The active rules are exactly those with no label 0, ascending, with their basis values.
  Eigen::VectorXd xi(625);
  basis.basis(xi);
  std::size_t j = 0;
  for (std::size_t l = 0; l < 625; ++l) {
    const bool has_nb = l / 125 == 0 || (l / 25) % 5 == 0 || (l / 5) % 5 == 0 || l % 5 == 0;
    if (has_nb) continue;
    ASSERT_LT(j, 256u);
    EXPECT_EQ(basis.active_rules()[j], l);
    EXPECT_EQ(basis.active_xi()[j], xi[static_cast<Eigen::Index>(l)]);
    ++j;
  }
  EXPECT_EQ(j, 256u);
  EXPECT_LT(basis.dropped_mass(), 4 * 1e-19);
  EXPECT_GT(basis.normalised_membership(0, 0), 0.0);
  z.setZero();
  ASSERT_TRUE(basis.evaluate(z));
  EXPECT_EQ(basis.materialise_active(), 625u);
  EXPECT_TRUE(basis.all_active());
  EXPECT_EQ(basis.tail_size(), 125u);
  for (std::size_t l = 0; l < 625; ++l) EXPECT_EQ(basis.active_rules()[l], l);
  EXPECT_EQ(basis.dropped_mass(), 0.0);
}

TEST(FuzzyBasis, FarFromAllCentresStaysDefined) {
  FuzzyBasis basis({paper_inputs()});
  Eigen::VectorXd z(4);
  z << 1e6, -50.0, 30.0, -1e10;
  ASSERT_TRUE(basis.evaluate(z));
  Eigen::VectorXd xi(625);
  basis.basis(xi);
  EXPECT_TRUE(xi.allFinite());
  EXPECT_NEAR(xi.sum(), 1.0, 1e-14);
  // The nearest labels: PB, NB, PB, NB -> (4, 0, 4, 0).
  EXPECT_NEAR(xi[4 * 125 + 0 * 25 + 4 * 5 + 0], 1.0, 1e-14);
  // So far out that all distances round to the same double: still a partition of unity.
  z << 1e300, -1e300, 0.0, 0.0;
  ASSERT_TRUE(basis.evaluate(z));
  basis.basis(xi);
  EXPECT_TRUE(xi.allFinite());
  EXPECT_NEAR(xi.sum(), 1.0, 1e-14);
}

TEST(FuzzyBasis, RefusesNonFiniteOrWrongSizeInput) {
  FuzzyBasis basis({paper_inputs()});
  Eigen::VectorXd z = Eigen::VectorXd::Constant(4, 0.3);
  ASSERT_TRUE(basis.evaluate(z));
  const double before = basis.normalised_membership(2, 3);
  z[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(basis.evaluate(z));
  z[2] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(basis.evaluate(z));
  EXPECT_FALSE(basis.evaluate(Eigen::VectorXd::Zero(3)));
  EXPECT_EQ(basis.normalised_membership(2, 3), before);
}

TEST(FuzzyBasis, EvaluateAndSumAllocateNothing) {
  FuzzyBasis basis({paper_inputs()});
  Eigen::VectorXd z = Eigen::VectorXd::Constant(4, 0.7);
  Eigen::VectorXd xi(625);
  double sum = 0.0;
  {
    test::NoAllocationScope scope;
    for (int k = 0; k < 10; ++k) {
      z[0] = -0.1 * k;
      z[1] = k % 2 == 0 ? 1.0 : 0.0;  // truncated and full ticks
      basis.evaluate(z);
      const std::size_t active = basis.materialise_active();
      for (std::size_t j = 0; j < active; ++j) sum += basis.active_xi()[j];
      basis.basis(xi);
    }
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_NEAR(sum, 10.0, 1e-12);
}

// The smallest σ the constructor accepts is still evaluable over the whole documented state
// range, at the range's ends and at the centre itself.
TEST(FuzzyBasis, EveryAcceptedSigmaIsEvaluableOverTheStateRange) {
  const double range = FuzzyBasis::kEvaluableRange;
  for (const double centre : {0.0, 1e3, -1e10}) {
    // 2 (range + |c|) / (√2 σ) just below DBL_MAX (1.8e308).
    const double sigma = (range + std::abs(centre)) / (std::sqrt(2.0) * 0.8e308);
    FuzzyBasis basis({{MembershipOptions{{centre, centre + 1.0}, {sigma}}}});
    for (const double z : {-range, range, 0.0, centre}) {
      if (std::abs(z) > range) continue;
      Eigen::VectorXd state(1);
      state[0] = z;
      ASSERT_TRUE(basis.evaluate(state)) << "centre " << centre << ", z " << z;
      // The nearer label takes it all (the other is 1e300 σ farther).
      const double near = std::abs(z - centre) <= std::abs(z - centre - 1.0) ? 0 : 1;
      EXPECT_EQ(basis.normalised_membership(0, near == 0 ? 0 : 1), 1.0) << centre << " " << z;
      EXPECT_EQ(basis.normalised_membership(0, near == 0 ? 1 : 0), 0.0) << centre << " " << z;
    }
  }
}

std::string options_error(const FuzzyBasis::Options& options) {
  try {
    FuzzyBasis basis(options);
  } catch (const ControlOptionsError& e) {
    return e.what();
  }
  return "(no ControlOptionsError thrown)";
}

TEST(FuzzyBasis, RefusesInadmissibleOptions) {
  EXPECT_THAT(options_error({}), HasSubstr("no inputs"));
  EXPECT_THAT(options_error({{MembershipOptions{{}, {0.2}}}}), HasSubstr("input 0 has no labels"));
  EXPECT_THAT(options_error({{MembershipOptions{}, MembershipOptions{{0.0, 1.0}, {0.2, 0.0}}}}),
              HasSubstr("input 1: sigma 0 of label 1 is not positive"));
  EXPECT_THAT(options_error({{MembershipOptions{{0.0, 1.0, 2.0}, {0.2, 0.3}}}}),
              HasSubstr("3 centres and 2 sigmas"));
  EXPECT_THAT(options_error({{MembershipOptions{{0.0, std::nan("")}, {0.2}}}}),
              HasSubstr("centre 1 is not finite"));
  // A subnormal σ (1/(√2 σ) = inf) and a σ tiny against the centres' distance from the states
  // (|z - c| / (√2 σ) overflows): evaluate() would fail at every z, and the basis used to be
  // returned without a tail.
  EXPECT_EQ(options_error({{MembershipOptions{{0.0}, {1.0e-320}}}}),
            "fuzzy basis: input 0: sigma 9.9998886718268301e-321 of label 0 (centre 0) is too "
            "small: (z - c) / (sqrt(2) sigma) overflows for |z| <= 1000000");
  EXPECT_EQ(options_error({{MembershipOptions{}, MembershipOptions{{1e10}, {1e-300}}}}),
            "fuzzy basis: input 1: sigma 1e-300 of label 0 (centre 10000000000) "
            "is too small: (z - c) / (sqrt(2) sigma) overflows for |z| <= 1000000");
  // Six joints with the paper's labels: 5^12 rules.
  const std::string too_many = options_error({std::vector<MembershipOptions>(12)});
  EXPECT_THAT(too_many, HasSubstr("more than 1048576 rules"));
  EXPECT_THAT(too_many, HasSubstr("one rule base per joint"));
}

}  // namespace
}  // namespace ctracc::control
