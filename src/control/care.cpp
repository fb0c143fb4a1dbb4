#include "ctracc/control/care.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <string>

#include "ctracc/control/errors.hpp"
#include "ctracc/control/lyapunov.hpp"
#include "matrix_size_text.hpp"

namespace ctracc::control {
namespace {

std::string format_complex(const std::complex<double>& z) {
  std::ostringstream out;
  out.precision(6);
  out << z.real() << (z.imag() < 0 ? "-" : "+") << std::abs(z.imag()) << "i";
  return out.str();
}

bool is_symmetric(const Eigen::MatrixXd& M) {
  return (M - M.transpose()).norm() <= 1e-12 * std::max(M.norm(), 1e-300);
}

struct SignResult {
  Eigen::MatrixXd W;
  int iterations = 0;
};

// sign(H) by the Newton iteration Z ← (Z/c + c Z⁻¹)/2 with determinant scaling
// c = |det Z|^(1/N) while far from convergence (Byers 1987; Higham, Functions of Matrices, ch. 5).
SignResult matrix_sign(const Eigen::MatrixXd& H, const CareOptions& options) {
  const Eigen::Index N = H.rows();
  Eigen::MatrixXd Z = H;
  bool scaling = true;
  double previous_change = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= options.max_sign_iterations; ++k) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    const Eigen::MatrixXd& LU = lu.matrixLU();
    const double u_max = LU.diagonal().cwiseAbs().maxCoeff();
    const double u_min = LU.diagonal().cwiseAbs().minCoeff();
    if (!(u_min > 1e-14 * u_max)) {
      throw RiccatiError(
          "Riccati: the sign iteration met a singular iterate: the Hamiltonian has an eigenvalue "
          "at or near 0 (on the imaginary axis), so no stabilizing solution exists");
    }
    double c = 1.0;
    if (scaling) {
      double log_det = 0.0;
      for (Eigen::Index i = 0; i < N; ++i) log_det += std::log(std::abs(LU(i, i)));
      c = std::exp(log_det / static_cast<double>(N));
    }
    Eigen::MatrixXd Z_next = 0.5 * (Z / c + c * lu.inverse());
    const double change = (Z_next - Z).cwiseAbs().colwise().sum().maxCoeff() /
                          Z_next.cwiseAbs().colwise().sum().maxCoeff();
    Z = std::move(Z_next);
    if (!Z.allFinite()) break;
    if (change < 1e-2) scaling = false;
    // Quadratic convergence: stop at the tolerance, or when rounding makes the change stagnate.
    if (change <= options.sign_tolerance || (change < 1e-8 && change >= previous_change)) {
      return {Z, k};
    }
    previous_change = change;
  }
  throw RiccatiError("Riccati: the matrix sign iteration did not converge in " +
                     std::to_string(options.max_sign_iterations) +
                     " steps (Hamiltonian eigenvalues too close to the imaginary axis)");
}

}  // namespace

Eigen::MatrixXd care_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& S,
                              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& X) {
  return A.transpose() * X + X * A + Q - X * S * X;
}

double care_relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& S,
                              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& X) {
  const double scale = (A.transpose() * X).norm() + (X * A).norm() + Q.norm() + (X * S * X).norm();
  const double residual = care_residual(A, S, Q, X).norm();
  return scale > 0.0 ? residual / scale : residual;
}

CareSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& S,
                        const Eigen::MatrixXd& Q, const CareOptions& options) {
  const Eigen::Index N = A.rows();
  if (N == 0 || A.cols() != N || S.rows() != N || S.cols() != N || Q.rows() != N || Q.cols() != N) {
    throw RiccatiError("Riccati: A is " + matrix_size_text(A) + ", S is " + matrix_size_text(S) +
                       ", Q is " + matrix_size_text(Q) +
                       "; expected three non-empty square matrices of one size");
  }
  if (!A.allFinite() || !S.allFinite() || !Q.allFinite()) {
    throw RiccatiError("Riccati: A, S or Q has a non-finite entry");
  }
  if (!is_symmetric(S)) throw RiccatiError("Riccati: the quadratic-term matrix S is not symmetric");
  if (!is_symmetric(Q)) throw RiccatiError("Riccati: Q is not symmetric");

  Eigen::MatrixXd H(2 * N, 2 * N);
  H << A, -S, -Q, -A.transpose();

  CareSolution solution;
  {
    Eigen::EigenSolver<Eigen::MatrixXd> eigen(H, /*computeEigenvectors=*/false);
    if (eigen.info() != Eigen::Success) {
      throw RiccatiError("Riccati: the eigenvalues of the Hamiltonian did not converge");
    }
    solution.hamiltonian_eigenvalues = eigen.eigenvalues();
    const double limit = options.imaginary_axis_tolerance * H.norm();
    for (const auto& lambda : solution.hamiltonian_eigenvalues) {
      if (std::abs(lambda.real()) <= limit) {
        throw RiccatiError("Riccati: the Hamiltonian has an eigenvalue on the imaginary axis (" +
                           format_complex(lambda) +
                           "), so no stabilizing solution exists for these matrices");
      }
    }
  }

  const SignResult sign = matrix_sign(H, options);
  solution.sign_iterations = sign.iterations;
  const Eigen::MatrixXd& W = sign.W;
  // The stable invariant subspace is range [I; X] and sign(H) = −I on it: (W + I) [I; X] = 0,
  // i.e. [W12; W22 + I] X = −[W11 + I; W21], an overdetermined consistent system.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(N, N);
  Eigen::MatrixXd M(2 * N, N), rhs(2 * N, N);
  M << W.topRightCorner(N, N), W.bottomRightCorner(N, N) + I;
  rhs << -(W.topLeftCorner(N, N) + I), -W.bottomLeftCorner(N, N);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
  qr.setThreshold(1e-10);
  if (qr.rank() < N) {
    throw RiccatiError(
        "Riccati: the stable invariant subspace of the Hamiltonian is not of the form [I; X] "
        "(rank " +
        std::to_string(qr.rank()) + " < " + std::to_string(N) + "): no stabilizing solution");
  }
  Eigen::MatrixXd X = qr.solve(rhs);
  X = (0.5 * (X + X.transpose())).eval();

  // Newton (Kleinman) polish: (A − S X)ᵀ Δ + Δ (A − S X) + F(X) = 0, X ← X + Δ, kept while it
  // lowers the residual. Converges quadratically from the sign-function estimate.
  double relative = care_relative_residual(A, S, Q, X);
  for (int step = 0; step < options.max_newton_steps && relative > 1e-15; ++step) {
    Eigen::MatrixXd delta;
    try {
      delta = solve_lyapunov(A - S * X, care_residual(A, S, Q, X));
    } catch (const RiccatiError&) {
      break;  // the closed-loop check below reports what is wrong with X
    }
    Eigen::MatrixXd X_next = X + delta;
    X_next = (0.5 * (X_next + X_next.transpose())).eval();
    const double relative_next = care_relative_residual(A, S, Q, X_next);
    if (!(relative_next < relative)) break;
    X = std::move(X_next);
    relative = relative_next;
    ++solution.newton_steps;
  }

  if (!X.allFinite()) throw RiccatiError("Riccati: the computed solution has non-finite entries");

  Eigen::EigenSolver<Eigen::MatrixXd> closed_loop(A - S * X, false);
  solution.closed_loop_eigenvalues = closed_loop.eigenvalues();
  for (const auto& lambda : solution.closed_loop_eigenvalues) {
    if (!(lambda.real() < 0.0)) {
      throw RiccatiError("Riccati: the closed loop A − S X is not Hurwitz (eigenvalue " +
                         format_complex(lambda) + ")");
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> x_eigen(X, Eigen::EigenvaluesOnly);
  solution.X_eigenvalues = x_eigen.eigenvalues();
  if (options.require_positive_definite) {
    const double largest = solution.X_eigenvalues.cwiseAbs().maxCoeff();
    if (!(solution.X_eigenvalues(0) > options.positive_definite_tolerance * largest)) {
      std::ostringstream out;
      out << "Riccati: the stabilizing solution is not positive definite (smallest eigenvalue "
          << solution.X_eigenvalues(0) << ", largest " << solution.X_eigenvalues(N - 1) << ")";
      throw RiccatiError(out.str());
    }
  }
  solution.residual_norm = care_residual(A, S, Q, X).norm();
  solution.relative_residual = relative;
  if (!(relative <= options.max_relative_residual)) {
    std::ostringstream out;
    out << "Riccati: the relative residual " << relative << " exceeds the limit "
        << options.max_relative_residual << " (ill-conditioned problem)";
    throw RiccatiError(out.str());
  }
  solution.X = std::move(X);
  return solution;
}

}  // namespace ctracc::control
