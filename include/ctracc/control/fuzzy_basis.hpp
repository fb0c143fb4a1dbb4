#pragma once
// The fuzzy basis functions (7) of a full product rule base with Gaussian memberships.
//
// Rule l = (l_0, …, l_{m−1}) takes label l_i of input i; with μ_ik(z_i) = exp(−(z_i −
// c_ik)²/(2σ_ik²)) (Step 4 of the paper) the basis (7) is
//   ξ_l(z) = Π_i μ_{i,l_i}(z_i) / Σ_{l'} Π_i μ_{i,l'_i}(z_i) = Π_i ν_{i,l_i}(z_i),
//   ν_ik = μ_ik / Σ_k' μ_ik',
// because the denominator of a full product rule base factorises: Σ_{l'} Π_i μ = Π_i Σ_k μ_ik.
// So all Π_i K_i rules need at most Σ_i K_i exponentials (one per input on a uniform grid) and
// one Kronecker expansion, and every rule with a negligible factor ν_ik < kNegligibleFactor can
// be skipped. The skipped rules carry at most the basis mass δ = Σ_i Σ_{k dropped} ν_ik
// (dropped_mass()), so for Θ ≥ 0 a weighted sum Θᵀ ξ over the kept rules is short by at most
// max(Θ) δ (AdaptiveFuzzyBound uses that bound to keep ρ within 1e-13 of its exact value).
//
// Rule index: l = l_0 s_0 + … + l_{m−1} s_{m−1} with s_{m−1} = 1, s_i = s_{i+1} K_{i+1} (input 0
// most significant). The "tail" is the expansion over inputs 1 … m−1 (the kept labels), so the
// active rules are ξ_{(k, j)} = ν_{0,k} · tail_j at index k s_0 + tail_rule_j: a consumer can
// fuse the last expansion step with its own pass over Θ (AdaptiveFuzzyBound::step does).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ctracc::control {

/// Gaussian memberships of one fuzzy input (Step 4: five labels NB NS ZO PS PB).
struct MembershipOptions {
  std::vector<double> centres{-1.0, -0.5, 0.0, 0.5, 1.0};
  /// σ of every label (one value) or of each label (one per centre); > 0.
  std::vector<double> sigmas{0.2124};
};

/// Normalised product basis (7) over m inputs, with the negligible rules skipped.
class FuzzyBasis {
 public:
  /// A uniform grid (equally spaced centres, one σ) uses the one-exponential evaluation when
  /// a² (K − 1) stays below this (a = spacing / (√2 σ)), so that no intermediate overflows.
  static constexpr double kUniformGridLimit = 500.0;

  /// A factor ν_ik below this is dropped. With Step 4's labels (σ = 0.2124, spacing 0.5) that
  /// is a label 1.93 or farther from z (3.9 spacings; μ ≈ 5.6e-20 at distance 2), so only the
  /// outermost label is ever dropped for |z| ≤ 1.
  static constexpr double kNegligibleFactor = 1e-18;

  struct Options {
    std::vector<MembershipOptions> inputs;  ///< one per input, m ≥ 1
    std::size_t max_rules = std::size_t{1} << 20;
  };

  /// States |z_i| up to this (rad, rad/s) are always evaluable: the constructor refuses a σ for
  /// which (z − c)/(√2 σ) could overflow there (subnormal σ, or σ tiny against |c| + 1e6).
  static constexpr double kEvaluableRange = 1e6;

  /// Throws ControlOptionsError (no inputs, no labels, a σ not positive, subnormal, too small
  /// for kEvaluableRange or of the wrong count, non-finite centres, more than max_rules rules).
  /// A constructed basis has been evaluated at z = 0.
  explicit FuzzyBasis(const Options& options);

  std::size_t input_count() const { return input_count_; }
  std::size_t label_count(std::size_t input) const { return label_count_[input]; }
  /// Whether input i is evaluated as a uniform grid (one exponential instead of K).
  bool uniform_grid(std::size_t input) const { return uniform_[input] != 0; }
  std::size_t rule_count() const { return rule_count_; }

  /// rt-safe: the normalised memberships ν_ik of z (m entries), the kept labels and the tail.
  /// Returns false (state unchanged) when z has the wrong size or a non-finite entry (or one so
  /// large, |z| ~ 1e308, that its distance to a centre overflows).
  bool evaluate(const Eigen::Ref<const Eigen::VectorXd>& z) noexcept;

  /// ν_ik of the last evaluate().
  double normalised_membership(std::size_t input, std::size_t label) const {
    return nu_[label_offset_[input] + label];
  }
  /// Upper bound Σ_i Σ_{dropped k} ν_ik on the total basis mass of the skipped rules.
  double dropped_mass() const { return dropped_mass_; }
  /// No factor dropped: the active rules are all rules.
  bool all_active() const { return all_active_; }

  // The factorised form of the active rules (see the file comment).
  std::size_t head_count() const { return kept_count_[0]; }
  std::size_t head_label(std::size_t t) const { return kept_[t]; }
  double head_factor(std::size_t t) const { return nu_[kept_[t]]; }
  std::size_t head_stride() const { return rule_count_ / label_count_[0]; }
  std::size_t tail_size() const { return tail_size_; }
  const double* tail_xi() const { return tail_xi_; }
  /// Rule-index offsets of the tail entries (0 … tail_size() − 1 when all_active()).
  const std::uint32_t* tail_rules() const { return tail_rules_; }

  /// rt-safe: the active rules materialised, after evaluate(): their count, their basis values
  /// and their rule indices (ascending; 0 … rule_count() − 1 when all_active()). Valid until
  /// the next evaluate() or basis().
  std::size_t materialise_active() noexcept;
  const double* active_xi() const { return result_xi_.data(); }
  const std::uint32_t* active_rules() const { return result_rules_.data(); }

  /// rt-safe: the whole basis vector ξ (rule_count() entries, no truncation) of the last
  /// evaluate(). Leaves the tail intact; invalidates materialise_active().
  void basis(Eigen::Ref<Eigen::VectorXd> xi) noexcept;

 private:
  // Expansion over inputs m−1 … `first` (input `first` most significant) of the given labels,
  // into the stage buffers; returns the final stage's size and its buffers. Rule offsets only
  // when want_rules.
  struct Stage {
    std::size_t size;
    const double* xi;
    const std::uint32_t* rules;
  };
  Stage expand(const std::vector<std::size_t>& labels, const std::vector<std::size_t>& counts,
               std::size_t first, bool want_rules, std::vector<double>* xi_buffers,
               std::vector<std::uint32_t>* rule_buffers) noexcept;

  std::vector<double> centres_;          // flat, per input from label_offset_
  std::vector<double> inv_sqrt2_sigma_;  // 1 / (√2 σ) per label, flat
  // Inputs whose centres are equally spaced with one σ ("uniform grid"): ν from one exponential
  // (see evaluate()). Per input: the flag, the first centre, the spacing h, a = h / (√2 σ), and
  // g_j = exp(−a² j²) for j = 0 … K − 1 (flat, from label_offset_).
  std::vector<char> uniform_;
  std::vector<double> grid_first_;
  std::vector<double> grid_spacing_;
  std::vector<double> grid_a_;
  std::vector<double> grid_g_;
  std::size_t input_count_ = 0;
  std::vector<std::size_t> label_count_;
  std::vector<std::size_t> label_offset_;  // into the flat per-label arrays
  std::vector<std::uint32_t> stride_;
  std::size_t rule_count_ = 1;

  // State of the last evaluate(), all preallocated.
  std::vector<double> nu_;
  std::vector<std::size_t> kept_;  // kept label indices, per input from label_offset_
  std::vector<std::size_t> kept_count_;
  std::vector<std::size_t> all_;  // 0 … K_i − 1 per input
  double dropped_mass_ = 0.0;
  bool all_active_ = true;
  std::vector<double> nu_work_;  // evaluate() fills these, then swaps them in
  std::vector<std::size_t> kept_work_;
  std::vector<std::size_t> kept_count_work_;
  // Tail expansion (two ping-pong stages), a scratch pair for basis(), and the materialised
  // active rules.
  std::vector<double> tail_stage_xi_[2];
  std::vector<std::uint32_t> tail_stage_rules_[2];
  std::vector<double> full_stage_xi_[2];
  std::vector<std::uint32_t> full_stage_rules_[2];
  std::size_t tail_size_ = 1;
  const double* tail_xi_ = nullptr;
  const std::uint32_t* tail_rules_ = nullptr;
  std::vector<std::uint32_t> identity_;  // 0 … rule_count_ − 1
  std::vector<double> result_xi_;
  std::vector<std::uint32_t> result_rules_;
};

}  // namespace ctracc::control
