#include "ctracc/control/lyapunov.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "ctracc/control/errors.hpp"

namespace ctracc::control {
namespace {

using ::testing::HasSubstr;

TEST(Lyapunov, ScalarClosedForm) {
  // a x + x a + c = 0  =>  x = -c / (2 a)
  Eigen::MatrixXd A(1, 1), C(1, 1);
  A << -3.0;
  C << 5.0;
  EXPECT_NEAR(solve_lyapunov(A, C)(0, 0), 5.0 / 6.0, 1e-15);
}

TEST(Lyapunov, RandomStableMatricesHaveSmallResidual) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int N = 1; N <= 12; ++N) {
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(N, N, [&] { return normal(rng); });
      // Shift to make A Hurwitz (the case the Riccati refinement meets), non-symmetric.
      Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
      const double shift = es.eigenvalues().real().maxCoeff() + 0.5;
      A -= shift * Eigen::MatrixXd::Identity(N, N);
      Eigen::MatrixXd C = Eigen::MatrixXd::NullaryExpr(N, N, [&] { return normal(rng); });
      C = (C + C.transpose()).eval();
      const Eigen::MatrixXd X = solve_lyapunov(A, C);
      const Eigen::MatrixXd residual = A.transpose() * X + X * A + C;
      const double scale = 2.0 * A.norm() * X.norm() + C.norm();
      EXPECT_LT(residual.norm() / scale, 1e-13) << "N=" << N << " trial " << trial;
      EXPECT_LT((X - X.transpose()).norm(), 1e-15 * X.norm() + 1e-300);
    }
  }
}

TEST(Lyapunov, NonSymmetricRightHandSide) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  const int N = 5;
  Eigen::MatrixXd A = -3.0 * Eigen::MatrixXd::Identity(N, N) +
                      0.5 * Eigen::MatrixXd::NullaryExpr(N, N, [&] { return normal(rng); });
  const Eigen::MatrixXd C = Eigen::MatrixXd::NullaryExpr(N, N, [&] { return normal(rng); });
  const Eigen::MatrixXd X = solve_lyapunov(A, C);
  EXPECT_LT((A.transpose() * X + X * A + C).norm(), 1e-12 * C.norm());
}

TEST(Lyapunov, RefusesEigenvaluesMirroredAcrossTheAxis) {
  Eigen::MatrixXd A(2, 2);
  A << 0.0, 1.0, -1.0, 0.0;  // eigenvalues ±i: λ + conj(λ) = 0
  EXPECT_THAT([&] { solve_lyapunov(A, Eigen::MatrixXd::Identity(2, 2)); },
              ::testing::ThrowsMessage<RiccatiError>(HasSubstr("no unique solution")))
      << "expected RiccatiError";
}

TEST(Lyapunov, RefusesMismatchedSizes) {
  EXPECT_THROW(solve_lyapunov(Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(3, 3)),
               RiccatiError);
}

}  // namespace
}  // namespace ctracc::control
