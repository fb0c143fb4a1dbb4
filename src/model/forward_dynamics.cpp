#include "ctracc/model/forward_dynamics.hpp"

#include <cmath>

#include "ctracc/model/crba.hpp"
#include "ctracc/model/rnea.hpp"

namespace ctracc::model {
namespace {

// Solves D x = b for symmetric positive-definite D by Cholesky, D = L Lᵀ (Golub & Van Loan,
// Algorithm 4.2.1, column by column), overwriting D's strict lower triangle with L, its
// diagonal with 1 / diag(L), and b with x. On
// the raw column-major storage: for the few joints of an arm, Eigen's dynamic-size LLT spends
// most of its time in block bookkeeping (callgrind, two-link arm: 585 instructions per
// forward_dynamics call besides CRBA and RNEA with it, 251 with this). False, with D and b
// unspecified, if a pivot is not positive or not a number (Eigen's `pivot <= 0` test lets a
// NaN through).
bool cholesky_solve_in_place(double* d, Eigen::Index n, double* b) noexcept {
  for (Eigen::Index j = 0; j < n; ++j) {
    double pivot = d[j + j * n];
    for (Eigen::Index k = 0; k < j; ++k) pivot -= d[j + k * n] * d[j + k * n];
    if (!(pivot > 0.0)) return false;
    // The diagonal keeps 1 / L_jj: one division per column instead of one per entry.
    const double inverse = 1.0 / std::sqrt(pivot);
    d[j + j * n] = inverse;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double s = d[i + j * n];
      for (Eigen::Index k = 0; k < j; ++k) s -= d[i + k * n] * d[j + k * n];
      d[i + j * n] = s * inverse;
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {  // L y = b
    double s = b[i];
    for (Eigen::Index k = 0; k < i; ++k) s -= d[i + k * n] * b[k];
    b[i] = s * d[i + i * n];
  }
  for (Eigen::Index i = n; i-- > 0;) {  // Lᵀ x = y
    double s = b[i];
    for (Eigen::Index k = i + 1; k < n; ++k) s -= d[k + i * n] * b[k];
    b[i] = s * d[i + i * n];
  }
  return true;
}

}  // namespace

bool forward_dynamics(const Chain& chain, DynamicsWorkspace& ws,
                      const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& dq,
                      const Eigen::Ref<const Eigen::VectorXd>& tau,
                      Eigen::Ref<Eigen::VectorXd> ddq) {
  crba(chain, ws, q, ws.mass_matrix);
  nonlinear_effects(chain, ws, q, dq, ws.rhs);
  const Eigen::Index n = ws.rhs.size();
  double* rhs = ws.rhs.data();
  for (Eigen::Index i = 0; i < n; ++i) rhs[i] = tau[i] - rhs[i];
  if (!cholesky_solve_in_place(ws.mass_matrix.data(), n, rhs)) return false;
  ddq = ws.rhs;
  return true;
}

}  // namespace ctracc::model
