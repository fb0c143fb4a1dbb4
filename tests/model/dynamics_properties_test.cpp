// Structural properties every rigid-body model must have: D symmetric positive definite,
// the Christoffel-symbol C reproduces h − G, Ḋ − 2C skew-symmetric, forward dynamics inverts
// inverse dynamics. Ḋ and the Christoffel symbols come from central differences of D.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <limits>
#include <random>

#include "allocation_counter.hpp"
#include "ctracc/model/dynamics.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "random_chain_urdf.hpp"

namespace {

using ctracc::model::Dynamics;

// Christoffel C(q, q̇): C_ij = Σ_k ½ (∂D_ij/∂q_k + ∂D_ik/∂q_j − ∂D_jk/∂q_i) q̇_k; and Ḋ.
void christoffel_and_ddot(Dynamics& dyn, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                          Eigen::MatrixXd& C, Eigen::MatrixXd& Ddot) {
  const Eigen::Index n = q.size();
  const double step = 1e-6;
  std::vector<Eigen::MatrixXd> dD(n, Eigen::MatrixXd(n, n));
  Eigen::MatrixXd Dp(n, n), Dm(n, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::VectorXd qp = q, qm = q;
    qp[k] += step;
    qm[k] -= step;
    dyn.mass_matrix(qp, Dp);
    dyn.mass_matrix(qm, Dm);
    dD[k] = (Dp - Dm) / (2 * step);
  }
  C.setZero(n, n);
  Ddot.setZero(n, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    Ddot += dD[k] * dq[k];
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j)
        C(i, j) += 0.5 * (dD[k](i, j) + dD[j](i, k) - dD[i](j, k)) * dq[k];
  }
}

void check_properties(Dynamics& dyn, std::mt19937_64& rng, const std::string& what) {
  const auto n = static_cast<Eigen::Index>(dyn.dof());
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-2, 2);
  Eigen::VectorXd q(n), dq(n), tau(n), h(n), g(n), ddq(n), ddq_back(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    q[i] = angle(rng);
    dq[i] = rate(rng);
    ddq[i] = rate(rng);
  }
  Eigen::MatrixXd D(n, n), C, Ddot;
  dyn.mass_matrix(q, D);
  const double scale = D.cwiseAbs().maxCoeff();
  EXPECT_LT((D - D.transpose()).cwiseAbs().maxCoeff(), 1e-14 * scale) << what;
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(D).eigenvalues().minCoeff(), 0.0)
      << what;

  christoffel_and_ddot(dyn, q, dq, C, Ddot);
  dyn.nonlinear_effects(q, dq, h);
  dyn.gravity(q, g);
  const double cscale = std::max((h - g).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT((C * dq - (h - g)).cwiseAbs().maxCoeff(), 1e-6 * cscale) << what;
  const Eigen::MatrixXd N = Ddot - 2 * C;
  EXPECT_LT((N + N.transpose()).cwiseAbs().maxCoeff(),
            1e-6 * std::max(Ddot.cwiseAbs().maxCoeff(), 1.0))
      << what;

  dyn.inverse_dynamics(q, dq, ddq, tau);
  ASSERT_TRUE(dyn.forward(q, dq, tau, ddq_back)) << what;
  EXPECT_LT((ddq_back - ddq).cwiseAbs().maxCoeff(), 1e-8 * std::max(ddq.cwiseAbs().maxCoeff(), 1.0))
      << what;
}

TEST(DynamicsProperties, Puma560) {
  Dynamics dyn(ctracc::model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf"));
  std::mt19937_64 rng(1);
  for (int k = 0; k < 100; ++k) check_properties(dyn, rng, "puma560 #" + std::to_string(k));
}

TEST(DynamicsProperties, RandomChains) {
  std::mt19937_64 rng(7);
  for (int c = 0; c < 60; ++c) {
    const auto urdf = ctracc::test::make_random_chain_urdf(rng, 1 + c % 7);
    Dynamics dyn(ctracc::model::load_urdf_string(urdf.xml, "random.urdf"));
    for (int k = 0; k < 5; ++k) check_properties(dyn, rng, "random chain " + std::to_string(c));
  }
}

TEST(DynamicsProperties, ForwardDynamicsRefusesANonFiniteState) {
  // The plant relies on it to keep its last good state: a NaN reaches the Cholesky pivots.
  Dynamics dyn(ctracc::model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf"));
  Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.3), dq = Eigen::VectorXd::Zero(6),
                  tau = Eigen::VectorXd::Zero(6), ddq(6);
  EXPECT_TRUE(dyn.forward(q, dq, tau, ddq));
  q[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(dyn.forward(q, dq, tau, ddq));
}

TEST(DynamicsProperties, TheAlgorithmsAllocateNothing) {
  Dynamics dyn(ctracc::model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf"));
  Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.3), dq = Eigen::VectorXd::Constant(6, -0.2),
                  ddq = Eigen::VectorXd::Constant(6, 1.0), out(6);
  Eigen::MatrixXd D(6, 6);
  ctracc::test::NoAllocationScope scope;
  dyn.mass_matrix(q, D);
  dyn.nonlinear_effects(q, dq, out);
  dyn.gravity(q, out);
  dyn.inverse_dynamics(q, dq, ddq, out);
  EXPECT_TRUE(dyn.forward(q, dq, out, ddq));
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
