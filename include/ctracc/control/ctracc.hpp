#pragma once
// The composed CTRACC law (23) of the paper, and its Case 1/2 reductions (21), (22):
//   τ = τ0 + D̂(q) (Φf + Φh),  τ0 = D̂(q) (q̈d + Kv ė + Kp e) + Ĥ(q, q̇)           (2), (3)
//   Φh = R⁻¹ Bᵀ P x (11),  Φf = ρ tanh(ρ Bᵀ P x / κ) (9, sign derived in compensation_terms.hpp),
//   ρ = Θᵀ ξ(z) (8),  Θ̇ = −λ Θ + L ξ(z) ‖Bᵀ P x‖ (10),  P from (12) (riccati.hpp).
// Evaluated as τ = RNEA(q, q̇, q̈d + Kv ė + Kp e + Φf + Φh) = D̂ a + Ĥ: one pass of the nominal
// model's recursive Newton–Euler, identical to the formula above.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "ctracc/control/adaptive_fuzzy_bound.hpp"
#include "ctracc/control/care.hpp"
#include "ctracc/control/riccati.hpp"
#include "ctracc/control/rule_base_layout.hpp"
#include "ctracc/model/chain.hpp"
#include "ctracc/model/dynamics.hpp"

namespace ctracc::control {

/// The terms switched on: the paper's three simulation cases.
enum class ControlCase {
  kComputedTorque,  ///< Case 1, (21): τ = τ0
  kAdaptiveFuzzy,   ///< Case 2, (22): τ = τ0 + D̂ Φf
  kCtracc,          ///< Case 3, (23): τ = τ0 + D̂ (Φf + Φh)
};

/// "ct", "ct_af", "ctracc" (the names of `ctracc sim --case`).
const char* to_string(ControlCase c) noexcept;
std::optional<ControlCase> parse_control_case(std::string_view name) noexcept;

struct CtraccOptions {
  ControlCase control_case = ControlCase::kCtracc;
  Eigen::MatrixXd Kp;     ///< n x n, symmetric positive definite (Step 1: 100 I)
  Eigen::MatrixXd Kv;     ///< n x n, symmetric positive definite (Step 1: 20 I)
  Eigen::MatrixXd Q;      ///< 2n x 2n, symmetric positive definite (Step 2: 30 I)
  Eigen::MatrixXd R_inv;  ///< n x n, R⁻¹ − ξ⁻¹ I positive definite (Step 2: 20 I)
  double xi = 0.3;        ///< attenuation level ξ of (12) (Step 2)
  /// Empty: single_rule_base(n), the paper's layout (too many rules beyond n = 2 with five
  /// labels; use per_joint_rule_bases(n) there).
  std::vector<RuleBaseOptions> rule_bases;
  double kappa = 10.0;         ///< κ of (9) (the "ε = 10" of Step 4), > 0
  double lambda = 0.03;        ///< σ-modification of (10), 1/s (Step 4)
  double L = 20.0;             ///< adaptation gain of (10) (Step 4)
  double theta_max = 100.0;    ///< hard cap of every Θ_l, units of ρ (rad/s²); not in the paper
  double theta_initial = 0.0;  ///< Θ_l(0); the paper gives none
  std::size_t max_rules = std::size_t{1} << 20;  ///< per rule base
  CareOptions riccati;
};

/// Steps 1, 2 and 4 of the paper for n joints (Kp = 100 I, Kv = 20 I, Q = 30 I, R⁻¹ = 20 I,
/// ξ = 0.3, κ = 10, λ = 0.03, L = 20), CTRACC case, default rule bases.
CtraccOptions paper_options(std::size_t n = 2);

/// The controller. Construction (not rt) validates the options and solves (12); update() is the
/// tick.
class Ctracc {
 public:
  using Options = CtraccOptions;

  enum class Status {
    kOk,
    /// An input has the wrong size or a non-finite entry: τ is NaN, Θ untouched.
    kInvalidInput,
    /// dt is not positive and finite: τ is valid, the adaptation was skipped.
    kInvalidTimeStep,
    /// The inputs were finite but τ is not (overflow): τ is NaN; Θ stays finite and capped.
    kNonFiniteOutput,
  };

  /// Throws ControlOptionsError (gains, rule bases, constants) or RiccatiError (12), naming the
  /// option and the violated condition.
  Ctracc(model::Chain nominal, const Options& options);

  /// rt-safe: one tick. q, q̇ measured; qd, q̇d, q̈d desired; dt the time since the last tick
  /// (integrates (10)); τ out. All vectors of size dof(). Allocation-free, never throws.
  Status update(const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& dq,
                const Eigen::Ref<const Eigen::VectorXd>& qd,
                const Eigen::Ref<const Eigen::VectorXd>& dqd,
                const Eigen::Ref<const Eigen::VectorXd>& ddqd, double dt,
                Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  std::size_t dof() const noexcept { return n_; }
  const Options& options() const noexcept { return options_; }
  ControlCase control_case() const noexcept { return options_.control_case; }

  /// The solution of (12); empty P in Case 1 (computed torque needs none).
  const RiccatiSolution& riccati() const noexcept { return riccati_; }
  /// Bᵀ P (n x 2n): the bottom block rows of P.
  const Eigen::MatrixXd& BtP() const noexcept { return BtP_; }

  // Quantities of the last update() (rt-safe reads), for telemetry.
  const Eigen::VectorXd& s() const noexcept { return s_; }          ///< Bᵀ P x
  const Eigen::VectorXd& Phi_f() const noexcept { return Phi_f_; }  ///< (9), rad/s²
  const Eigen::VectorXd& Phi_h() const noexcept { return Phi_h_; }  ///< (11), rad/s²
  /// ρ of the rule base acting on each joint (0 for a joint in none).
  const Eigen::VectorXd& rho() const noexcept { return rho_; }

  /// The adaptive rule bases (none in Case 1), for Θ save/restore (theta(), set_theta()).
  std::size_t rule_base_count() const noexcept { return bases_.size(); }
  const AdaptiveFuzzyBound& rule_base(std::size_t i) const { return bases_[i].bound; }
  const RuleBaseOptions& rule_base_layout(std::size_t i) const { return bases_[i].layout; }
  /// Not rt-safe (throws ControlOptionsError for a bad index, size or value).
  void set_theta(std::size_t rule_base, const Eigen::Ref<const Eigen::VectorXd>& theta);
  /// Θ = theta_initial in every rule base (rt-safe).
  void reset_adaptation() noexcept;
  /// rt-safe: Θ of every rule base taken from `other`, which must have rule bases of the same
  /// sizes (false otherwise, nothing changed). Keeps the adaptation across a reload.
  bool adopt_adaptation(const Ctracc& other) noexcept;

  /// rt-safe: the nominal model's gravity torque G₀(q) (teach compensates it alone).
  void nominal_gravity(const Eigen::Ref<const Eigen::VectorXd>& q,
                       Eigen::Ref<Eigen::VectorXd> g) noexcept {
    model_.gravity(q, g);
  }

  /// Ticks refused (kInvalidInput or kNonFiniteOutput) and ticks without adaptation because of dt.
  std::uint64_t invalid_inputs() const noexcept { return invalid_inputs_; }
  std::uint64_t skipped_adaptations() const noexcept { return skipped_adaptations_; }

 private:
  struct RuleBase {
    RuleBaseOptions layout;
    AdaptiveFuzzyBound bound;
    Eigen::VectorXd z;
  };

  Options options_;
  std::size_t n_;
  model::Dynamics model_;
  RiccatiSolution riccati_;
  Eigen::MatrixXd BtP_;
  std::vector<RuleBase> bases_;
  bool fuzzy_on_;
  bool hinf_on_;

  Eigen::VectorXd e_, de_, s_, Phi_f_, Phi_h_, rho_, a_;
  std::uint64_t invalid_inputs_ = 0;
  std::uint64_t skipped_adaptations_ = 0;
};

/// "ok", "invalid input", "invalid time step", "non-finite output".
const char* to_string(Ctracc::Status status) noexcept;

}  // namespace ctracc::control
