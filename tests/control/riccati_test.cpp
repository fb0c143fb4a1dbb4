#include "ctracc/control/riccati.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "ctracc/control/care.hpp"
#include "ctracc/control/errors.hpp"

namespace ctracc::control {
namespace {

using ::testing::HasSubstr;

// The paper's Step 1 and Step 2 numbers (Section 4).
RiccatiProblem paper_problem() {
  RiccatiProblem p;
  p.Kp = 100.0 * Eigen::MatrixXd::Identity(2, 2);
  p.Kv = 20.0 * Eigen::MatrixXd::Identity(2, 2);
  p.Q = 30.0 * Eigen::MatrixXd::Identity(4, 4);
  p.R_inv = 20.0 * Eigen::MatrixXd::Identity(2, 2);
  p.xi = 0.3;
  return p;
}

// Closed form of (12) for one joint (n = 1). With P = [p1 p2; p2 p3], s = r⁻¹ − 1/ξ and
// Q = [q11 q12; q12 q22], the entries of Aᵀ P + P A + Q − s P e2 e2ᵀ P = 0 are
//   (1,1): −2 kp p2 + q11 − s p2²                   = 0
//   (2,2): 2 p2 − 2 kv p3 + q22 − s p3²             = 0
//   (1,2): −kp p3 + p1 − kv p2 + q12 − s p2 p3      = 0
// The closed loop A − s e2 e2ᵀ P = [0 1; −(kp + s p2) −(kv + s p3)] is Hurwitz iff
// kp + s p2 > 0 and kv + s p3 > 0, which selects the + roots of the two quadratics:
//   p2 = (−kp + sqrt(kp² + s q11)) / s,   p3 = (−kv + sqrt(kv² + s (2 p2 + q22))) / s,
//   p1 = kp p3 + kv p2 + s p2 p3 − q12.
Eigen::Matrix2d scalar_closed_form(double kp, double kv, double q11, double q12, double q22,
                                   double r_inv, double xi) {
  const double s = r_inv - 1.0 / xi;
  const double p2 = (-kp + std::sqrt(kp * kp + s * q11)) / s;
  const double p3 = (-kv + std::sqrt(kv * kv + s * (2.0 * p2 + q22))) / s;
  const double p1 = kp * p3 + kv * p2 + s * p2 * p3 - q12;
  Eigen::Matrix2d P;
  P << p1, p2, p2, p3;
  return P;
}

Eigen::MatrixXd random_spd(int n, std::mt19937& rng, double min_eigenvalue, double scale) {
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd G = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
  return scale * G * G.transpose() / n + min_eigenvalue * Eigen::MatrixXd::Identity(n, n);
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const RiccatiError& e) {
    return e.what();
  }
  return "(no RiccatiError thrown)";
}

TEST(Riccati, PaperStep2MatchesTheClosedFormAndHasTinyResidual) {
  const RiccatiSolution sol = solve_riccati(paper_problem());
  EXPECT_LT(sol.relative_residual, 1e-10);
  EXPECT_LT(riccati_relative_residual(paper_problem(), sol.P), 1e-10);
  // The paper's gains are equal and diagonal: each joint is the scalar problem.
  const Eigen::Matrix2d joint = scalar_closed_form(100, 20, 30, 0, 30, 20, 0.3);
  for (int i = 0; i < 2; ++i) {
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        EXPECT_NEAR(sol.P(2 * r + i, 2 * c + i), joint(r, c), 1e-12 * joint.norm());
        EXPECT_NEAR(sol.P(2 * r + i, 2 * c + (1 - i)), 0.0, 1e-12 * joint.norm());
      }
    }
  }
  EXPECT_GT(sol.P_eigenvalues(0), 0.0);
  EXPECT_LT(sol.closed_loop_eigenvalues.real().maxCoeff(), 0.0);
}

// Step 3 prints P = [6.9505 I, 0.1482 I; 0.1482 I, 0.6049 I]. Solving (12) with Step 2's numbers:
//   P11 = 64.950519812909...   printed  6.9505  (differs)
//   P12 =  0.148170459575...   printed  0.1482  (agrees to the 4 printed digits)
//   P22 =  0.604932257772...   printed  0.6049  (agrees to the 4 printed digits)
// The printed P11 is the true value with its second digit dropped (64.9505 -> 6.9505): the
// printed P leaves a residual of -57.9976 in the (1,2) entries of (12) (the equation
// −kp p22 + p11 − kv p12 − s p12 p22 = 0 that determines p11), while 64.9505 with the other two
// printed entries leaves only the 4-digit rounding residual (|entries| < 0.007).
TEST(Riccati, PaperStep3PrintedPComparedEntryByEntry) {
  const RiccatiProblem problem = paper_problem();
  const RiccatiSolution sol = solve_riccati(problem);
  EXPECT_NEAR(sol.P(0, 0), 64.9505198129, 1e-9);
  EXPECT_NEAR(sol.P(0, 2), 0.1481704596, 1e-9);
  EXPECT_NEAR(sol.P(2, 2), 0.6049322578, 1e-9);

  const auto I2 = Eigen::MatrixXd::Identity(2, 2);
  auto printed = [&](double p11, double p12, double p22) {
    Eigen::MatrixXd P(4, 4);
    P << p11 * I2, p12 * I2, p12 * I2, p22 * I2;
    return P;
  };
  const Eigen::MatrixXd P_printed = printed(6.9505, 0.1482, 0.6049);
  EXPECT_NEAR(sol.P(0, 2), P_printed(0, 2), 5e-5);  // rounding to 4 decimals
  EXPECT_NEAR(sol.P(2, 2), P_printed(2, 2), 5e-5);
  EXPECT_GT(std::abs(sol.P(0, 0) - P_printed(0, 0)), 50.0);

  const Eigen::MatrixXd residual_printed = riccati_residual(problem, P_printed);
  EXPECT_NEAR(residual_printed(0, 2), -57.997603, 1e-6);
  EXPECT_NEAR(residual_printed(2, 0), -57.997603, 1e-6);
  EXPECT_GT(riccati_relative_residual(problem, P_printed), 0.1);

  const Eigen::MatrixXd residual_fixed =
      riccati_residual(problem, printed(64.9505, 0.1482, 0.6049));
  EXPECT_LT(residual_fixed.cwiseAbs().maxCoeff(), 7e-3);
}

TEST(Riccati, ScalarCaseMatchesClosedForm) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double kp = 0.1 + 200.0 * u(rng);
    const double kv = 0.1 + 50.0 * u(rng);
    const double xi = 0.01 + 2.0 * u(rng);
    const double r_inv = 1.0 / xi + 0.01 + 50.0 * u(rng);
    // Q > 0 with a random off-diagonal term.
    const double q11 = 0.1 + 50.0 * u(rng), q22 = 0.1 + 50.0 * u(rng);
    const double q12 = (2.0 * u(rng) - 1.0) * 0.99 * std::sqrt(q11 * q22);
    RiccatiProblem p;
    p.Kp = Eigen::MatrixXd::Constant(1, 1, kp);
    p.Kv = Eigen::MatrixXd::Constant(1, 1, kv);
    p.Q.resize(2, 2);
    p.Q << q11, q12, q12, q22;
    p.R_inv = Eigen::MatrixXd::Constant(1, 1, r_inv);
    p.xi = xi;
    const RiccatiSolution sol = solve_riccati(p);
    const Eigen::Matrix2d expected = scalar_closed_form(kp, kv, q11, q12, q22, r_inv, xi);
    EXPECT_LT((sol.P - expected).norm(), 1e-10 * expected.norm()) << "trial " << trial << "\n"
                                                                  << sol.P << "\nexpected\n"
                                                                  << expected;
    EXPECT_LT(sol.relative_residual, 1e-10);
  }
}

TEST(Riccati, RandomAdmissibleProblemsUpToSixJoints) {
  std::mt19937 rng(2014);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 1; n <= 6; ++n) {
    for (int trial = 0; trial < 40; ++trial) {
      RiccatiProblem p;
      // Full (non-diagonal) symmetric positive-definite gains over several decades.
      p.Kp = random_spd(n, rng, 0.5 + 10.0 * u(rng), std::pow(10.0, 3.0 * u(rng)));
      p.Kv = random_spd(n, rng, 0.5 + 5.0 * u(rng), std::pow(10.0, 2.0 * u(rng)));
      p.Q = random_spd(2 * n, rng, 0.1 + u(rng), std::pow(10.0, 2.0 * u(rng)));
      p.xi = std::pow(10.0, -2.0 + 2.5 * u(rng));
      p.R_inv = Eigen::MatrixXd::Identity(n, n) / p.xi +
                random_spd(n, rng, 0.01 + u(rng), std::pow(10.0, 2.0 * u(rng)));
      RiccatiSolution sol;
      ASSERT_NO_THROW(sol = solve_riccati(p)) << "n=" << n << " trial " << trial;
      EXPECT_LT(sol.relative_residual, 1e-10) << "n=" << n << " trial " << trial;
      // Recomputed independently of the solver's own bookkeeping.
      EXPECT_LT(riccati_relative_residual(p, sol.P), 1e-10);
      EXPECT_EQ(sol.P, sol.P.transpose());
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pe(sol.P);
      EXPECT_GT(pe.eigenvalues()(0), 0.0);
      const Eigen::MatrixXd B = error_dynamics_B(static_cast<std::size_t>(n));
      const Eigen::MatrixXd M = p.R_inv - Eigen::MatrixXd::Identity(n, n) / p.xi;
      const Eigen::MatrixXd closed = error_dynamics_A(p.Kp, p.Kv) - B * M * B.transpose() * sol.P;
      Eigen::EigenSolver<Eigen::MatrixXd> ce(closed, false);
      EXPECT_LT(ce.eigenvalues().real().maxCoeff(), 0.0);
    }
  }
}

TEST(Riccati, AcceptsRInsteadOfRInverse) {
  RiccatiProblem p = paper_problem();
  p.R_inv = r_inverse_from_r(0.05 * Eigen::MatrixXd::Identity(2, 2));
  EXPECT_NEAR((p.R_inv - 20.0 * Eigen::MatrixXd::Identity(2, 2)).norm(), 0.0, 1e-12);
  EXPECT_THAT(error_of([] { r_inverse_from_r(-Eigen::MatrixXd::Identity(2, 2)); }),
              HasSubstr("R is not positive definite"));
}

TEST(Riccati, RefusesRInverseMinusIOverXiNotPositiveDefinite) {
  RiccatiProblem p = paper_problem();
  p.R_inv = 2.0 * Eigen::MatrixXd::Identity(2, 2);  // 2 < 1/0.3
  const std::string what = error_of([&] { solve_riccati(p); });
  EXPECT_THAT(what, HasSubstr("R_inv - I/xi is not positive definite"));
  // Boundary: R⁻¹ = ξ⁻¹ I exactly.
  p.R_inv = Eigen::MatrixXd::Identity(2, 2) / p.xi;
  EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("R_inv - I/xi"));
  // Indefinite in one direction only.
  p.R_inv << 20.0, 0.0, 0.0, 3.0;
  EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("R_inv - I/xi"));
}

TEST(Riccati, RefusesInadmissibleData) {
  {
    RiccatiProblem p = paper_problem();
    p.Kp(0, 0) = -1.0;
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("Kp is not positive definite"));
  }
  {
    RiccatiProblem p = paper_problem();
    p.Kv(0, 1) = 3.0;  // not symmetric
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("Kv is not symmetric"));
  }
  {
    RiccatiProblem p = paper_problem();
    p.Q(3, 3) = 0.0;  // only semidefinite
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("Q is not positive definite"));
  }
  {
    RiccatiProblem p = paper_problem();
    p.Q = Eigen::MatrixXd::Identity(3, 3);
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("Q is 3x3, expected 4x4"));
  }
  {
    RiccatiProblem p = paper_problem();
    p.xi = 0.0;
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("xi = 0 is not positive"));
    p.xi = std::nan("");
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("not positive"));
  }
  {
    RiccatiProblem p = paper_problem();
    p.R_inv(1, 1) = std::numeric_limits<double>::infinity();
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("R_inv has a non-finite entry"));
  }
  {
    RiccatiProblem p;
    EXPECT_THAT(error_of([&] { solve_riccati(p); }), HasSubstr("no joints"));
  }
}

TEST(Care, RefusesHamiltonianEigenvaluesOnTheImaginaryAxis) {
  // a = 0, s = −1, q = 1: H = [0 1; −1 0], eigenvalues ±i; x² + 1 = 0 has no real solution.
  const Eigen::MatrixXd A = Eigen::MatrixXd::Zero(1, 1);
  const Eigen::MatrixXd S = -Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(1, 1);
  const std::string what = error_of([&] { solve_care(A, S, Q); });
  EXPECT_THAT(what, HasSubstr("eigenvalue on the imaginary axis"));
  // An undamped oscillator with no state weight: H has ±i twice.
  Eigen::MatrixXd A2(2, 2);
  A2 << 0, 1, -1, 0;
  const std::string what2 = error_of(
      [&] { solve_care(A2, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Zero(2, 2)); });
  EXPECT_THAT(what2, HasSubstr("imaginary axis"));
}

TEST(Care, RefusesAStabilizingSolutionThatIsNotPositiveDefinite) {
  // a = −1, s = 1, q = −1/2: x² + 2x + 1/2 = 0; the stabilizing root x = −1 + sqrt(1/2) < 0.
  const Eigen::MatrixXd A = -Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd Q = -0.5 * Eigen::MatrixXd::Identity(1, 1);
  const std::string what = error_of([&] { solve_care(A, S, Q); });
  EXPECT_THAT(what, HasSubstr("not positive definite"));
  CareOptions relaxed;
  relaxed.require_positive_definite = false;
  const CareSolution sol = solve_care(A, S, Q, relaxed);
  EXPECT_NEAR(sol.X(0, 0), -1.0 + std::sqrt(0.5), 1e-14);
}

TEST(Care, RefusesAsymmetricQuadraticTerm) {
  Eigen::MatrixXd S(2, 2);
  S << 1, 1, 0, 1;
  EXPECT_THAT(error_of([&] {
                solve_care(-Eigen::MatrixXd::Identity(2, 2), S, Eigen::MatrixXd::Identity(2, 2));
              }),
              HasSubstr("S is not symmetric"));
}

TEST(Care, ResidualThresholdIsEnforced) {
  CareOptions strict;
  strict.max_relative_residual = 1e-30;  // far below double rounding of the terms
  strict.max_newton_steps = 0;
  const RiccatiProblem p = paper_problem();
  const std::string what = error_of([&] { solve_riccati(p, strict); });
  EXPECT_THAT(what, HasSubstr("relative residual"));
}

}  // namespace
}  // namespace ctracc::control
