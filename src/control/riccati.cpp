#include "ctracc/control/riccati.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>
#include <string>

#include "ctracc/control/errors.hpp"
#include "matrix_size_text.hpp"

namespace ctracc::control {
namespace {

void require_size(const Eigen::MatrixXd& M, Eigen::Index rows, Eigen::Index cols,
                  const char* name) {
  if (M.rows() != rows || M.cols() != cols) {
    throw RiccatiError(std::string("Riccati (12): ") + name + " is " + matrix_size_text(M) +
                       ", expected " + std::to_string(rows) + "x" + std::to_string(cols));
  }
  if (!M.allFinite()) {
    throw RiccatiError(std::string("Riccati (12): ") + name + " has a non-finite entry");
  }
}

// Symmetric (to rounding) and positive definite; the message names the matrix and says why not.
void require_spd(const Eigen::MatrixXd& M, const std::string& name) {
  const double scale = std::max(M.norm(), 1e-300);
  if ((M - M.transpose()).norm() > 1e-12 * scale) {
    throw RiccatiError("Riccati (12): " + name + " is not symmetric");
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (M + M.transpose()),
                                                       Eigen::EigenvaluesOnly);
  const double smallest = eigen.eigenvalues()(0);
  if (!(smallest > 1e-12 * eigen.eigenvalues().cwiseAbs().maxCoeff())) {
    std::ostringstream out;
    out << "Riccati (12): " << name << " is not positive definite (smallest eigenvalue " << smallest
        << ")";
    throw RiccatiError(out.str());
  }
}

Eigen::MatrixXd quadratic_term(const RiccatiProblem& problem) {
  const std::size_t n = problem.dof();
  const Eigen::MatrixXd B = error_dynamics_B(n);
  const Eigen::MatrixXd M =
      problem.R_inv -
      Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n)) /
          problem.xi;
  return B * (0.5 * (M + M.transpose())) * B.transpose();
}

}  // namespace

Eigen::MatrixXd error_dynamics_A(const Eigen::MatrixXd& Kp, const Eigen::MatrixXd& Kv) {
  const Eigen::Index n = Kp.rows();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -Kp;
  A.bottomRightCorner(n, n) = -Kv;
  return A;
}

Eigen::MatrixXd error_dynamics_B(std::size_t n) {
  const auto m = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(2 * m, m);
  B.bottomRows(m).setIdentity();
  return B;
}

void validate(const RiccatiProblem& problem) {
  const auto n = static_cast<Eigen::Index>(problem.dof());
  if (n == 0) throw RiccatiError("Riccati (12): Kp is empty (no joints)");
  require_size(problem.Kp, n, n, "Kp");
  require_size(problem.Kv, n, n, "Kv");
  require_size(problem.Q, 2 * n, 2 * n, "Q");
  require_size(problem.R_inv, n, n, "R_inv");
  if (!std::isfinite(problem.xi) || !(problem.xi > 0.0)) {
    std::ostringstream out;
    out << "Riccati (12): the attenuation level xi = " << problem.xi << " is not positive";
    throw RiccatiError(out.str());
  }
  require_spd(problem.Kp, "Kp");
  require_spd(problem.Kv, "Kv");
  require_spd(problem.Q, "Q");
  if ((problem.R_inv - problem.R_inv.transpose()).norm() >
      1e-12 * std::max(problem.R_inv.norm(), 1e-300)) {
    throw RiccatiError("Riccati (12): R_inv is not symmetric");
  }
  const Eigen::MatrixXd M = problem.R_inv - Eigen::MatrixXd::Identity(n, n) / problem.xi;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (M + M.transpose()),
                                                       Eigen::EigenvaluesOnly);
  if (!(eigen.eigenvalues()(0) > 1e-12 * std::max(1.0 / problem.xi, M.norm()))) {
    std::ostringstream out;
    out << "Riccati (12): R_inv - I/xi is not positive definite (smallest eigenvalue "
        << eigen.eigenvalues()(0) << "; with xi = " << problem.xi
        << " every eigenvalue of R_inv must exceed 1/xi = " << 1.0 / problem.xi
        << "), so the quadratic term of (12) is not negative semidefinite and no stabilizing "
           "solution is guaranteed";
    throw RiccatiError(out.str());
  }
}

RiccatiSolution solve_riccati(const RiccatiProblem& problem, const CareOptions& options) {
  validate(problem);
  const Eigen::MatrixXd A = error_dynamics_A(problem.Kp, problem.Kv);
  // Symmetrise Q: validate() accepted rounding-level asymmetry.
  const Eigen::MatrixXd Q = 0.5 * (problem.Q + problem.Q.transpose());
  CareSolution care = solve_care(A, quadratic_term(problem), Q, options);
  RiccatiSolution solution;
  solution.P = std::move(care.X);
  solution.P_eigenvalues = std::move(care.X_eigenvalues);
  solution.closed_loop_eigenvalues = std::move(care.closed_loop_eigenvalues);
  solution.hamiltonian_eigenvalues = std::move(care.hamiltonian_eigenvalues);
  solution.residual_norm = care.residual_norm;
  solution.relative_residual = care.relative_residual;
  solution.sign_iterations = care.sign_iterations;
  solution.newton_steps = care.newton_steps;
  return solution;
}

Eigen::MatrixXd riccati_residual(const RiccatiProblem& problem, const Eigen::MatrixXd& P) {
  validate(problem);
  const auto n = static_cast<Eigen::Index>(problem.dof());
  require_size(P, 2 * n, 2 * n, "P");
  return care_residual(error_dynamics_A(problem.Kp, problem.Kv), quadratic_term(problem), problem.Q,
                       P);
}

double riccati_relative_residual(const RiccatiProblem& problem, const Eigen::MatrixXd& P) {
  validate(problem);
  const auto n = static_cast<Eigen::Index>(problem.dof());
  require_size(P, 2 * n, 2 * n, "P");
  return care_relative_residual(error_dynamics_A(problem.Kp, problem.Kv), quadratic_term(problem),
                                problem.Q, P);
}

Eigen::MatrixXd r_inverse_from_r(const Eigen::MatrixXd& R) {
  if (R.rows() == 0 || R.rows() != R.cols()) {
    throw RiccatiError("Riccati (12): R is " + matrix_size_text(R) +
                       ", expected a non-empty square matrix");
  }
  if (!R.allFinite()) throw RiccatiError("Riccati (12): R has a non-finite entry");
  require_spd(R, "R");
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (R + R.transpose()));
  Eigen::MatrixXd R_inv = llt.solve(Eigen::MatrixXd::Identity(R.rows(), R.cols()));
  return 0.5 * (R_inv + R_inv.transpose());
}

}  // namespace ctracc::control
