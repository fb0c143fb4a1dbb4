#include "ctracc/control/fuzzy_basis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "ctracc/control/errors.hpp"

namespace ctracc::control {

FuzzyBasis::FuzzyBasis(const Options& options) {
  const std::size_t m = options.inputs.size();
  if (m == 0) throw ControlOptionsError("fuzzy basis: no inputs");
  const std::size_t max_rules = std::min<std::size_t>(options.max_rules, 0x80000000u);
  std::size_t total_labels = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const MembershipOptions& in = options.inputs[i];
    const std::string where = "fuzzy basis: input " + std::to_string(i);
    if (in.centres.empty()) throw ControlOptionsError(where + " has no labels (centres empty)");
    if (in.sigmas.size() != 1 && in.sigmas.size() != in.centres.size()) {
      throw ControlOptionsError(where + " has " + std::to_string(in.centres.size()) +
                                " centres and " + std::to_string(in.sigmas.size()) +
                                " sigmas; give one sigma or one per centre");
    }
    for (std::size_t k = 0; k < in.centres.size(); ++k) {
      const double sigma = in.sigmas.size() == 1 ? in.sigmas[0] : in.sigmas[k];
      if (!std::isfinite(in.centres[k])) {
        throw ControlOptionsError(where + ": centre " + std::to_string(k) + " is not finite");
      }
      if (!std::isfinite(sigma) || !(sigma > 0.0)) {
        std::ostringstream out;
        out << where << ": sigma " << sigma << " of label " << k << " is not positive";
        throw ControlOptionsError(out.str());
      }
      // A subnormal σ makes 1/(√2 σ) infinite; a σ tiny against the centre's distance makes
      // t = (z − c)/(√2 σ) overflow, or t_k + t_min in evaluate() (then 0 · ∞ = NaN). Either way
      // evaluate() would fail or return NaN near the states the controller sees, so the basis is
      // refused here rather than left unevaluable: 2 t must stay finite for |z| ≤ the range.
      const double reach = (kEvaluableRange + std::abs(in.centres[k])) / (std::sqrt(2.0) * sigma);
      if (!std::isnormal(sigma) || !std::isfinite(2.0 * reach)) {
        std::ostringstream out;
        out.precision(17);
        out << where << ": sigma " << sigma << " of label " << k << " (centre " << in.centres[k]
            << ") is too small: (z - c) / (sqrt(2) sigma) overflows for |z| <= " << kEvaluableRange;
        throw ControlOptionsError(out.str());
      }
      centres_.push_back(in.centres[k]);
      inv_sqrt2_sigma_.push_back(1.0 / (std::sqrt(2.0) * sigma));
    }
    const std::size_t K = in.centres.size();
    if (rule_count_ > max_rules / K) {
      throw ControlOptionsError(
          "fuzzy basis: the full product rule base over " + std::to_string(m) +
          " inputs has more than " + std::to_string(max_rules) +
          " rules (the limit); use fewer inputs or labels, or one rule base per joint");
    }
    rule_count_ *= K;
    label_count_.push_back(K);
    // Uniform grid: spacing equal to rounding, one σ, and a moderate a² (K − 1).
    const double sigma0 = in.sigmas[0];
    const double h = K > 1 ? (in.centres[K - 1] - in.centres[0]) / static_cast<double>(K - 1) : 0.0;
    bool uniform = K > 1 && h > 0.0;
    for (std::size_t k = 0; uniform && k < K; ++k) {
      const double sigma = in.sigmas.size() == 1 ? sigma0 : in.sigmas[k];
      const double expected = in.centres[0] + static_cast<double>(k) * h;
      uniform =
          sigma == sigma0 && std::abs(in.centres[k] - expected) <= 1e-12 * (std::abs(expected) + h);
    }
    const double a = uniform ? h / (std::sqrt(2.0) * sigma0) : 0.0;
    uniform = uniform && a * a * static_cast<double>(K - 1) <= kUniformGridLimit;
    uniform_.push_back(uniform ? 1 : 0);
    grid_first_.push_back(in.centres[0]);
    grid_spacing_.push_back(h);
    grid_a_.push_back(a);
    for (std::size_t j = 0; j < K; ++j) {
      const double aj = a * static_cast<double>(j);
      grid_g_.push_back(uniform ? std::exp(-aj * aj) : 0.0);
    }
    label_offset_.push_back(total_labels);
    total_labels += K;
  }
  input_count_ = m;
  stride_.assign(m, 1);
  for (std::size_t i = m - 1; i > 0; --i) {
    stride_[i - 1] = stride_[i] * static_cast<std::uint32_t>(label_count_[i]);
  }
  nu_.assign(total_labels, 0.0);
  kept_.assign(total_labels, 0);
  all_.assign(total_labels, 0);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t k = 0; k < label_count_[i]; ++k) {
      all_[label_offset_[i] + k] = k;
      kept_[label_offset_[i] + k] = k;
    }
  }
  kept_count_ = label_count_;
  nu_work_ = nu_;
  kept_work_ = kept_;
  kept_count_work_ = kept_count_;
  const std::size_t tail_max = rule_count_ / label_count_[0];
  for (auto& b : tail_stage_xi_) b.assign(tail_max, 0.0);
  for (auto& b : tail_stage_rules_) b.assign(tail_max, 0);
  for (auto& b : full_stage_xi_) b.assign(rule_count_, 0.0);
  for (auto& b : full_stage_rules_) b.assign(rule_count_, 0);
  identity_.resize(rule_count_);
  for (std::size_t l = 0; l < rule_count_; ++l) identity_[l] = static_cast<std::uint32_t>(l);
  result_xi_.assign(rule_count_, 0.0);
  result_rules_ = identity_;
  // Start from z = 0 so that the basis is defined before the first evaluate(). With the checks
  // above this cannot fail; if it did, the object would have no tail (tail_xi_ null), so it is
  // refused instead of being returned half built.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m));
  if (!evaluate(zero)) throw ControlOptionsError("fuzzy basis: cannot be evaluated at z = 0");
}

bool FuzzyBasis::evaluate(const Eigen::Ref<const Eigen::VectorXd>& z) noexcept {
  const std::size_t m = input_count_;
  if (static_cast<std::size_t>(z.size()) != m || !z.allFinite()) return false;
  double dropped = 0.0;
  bool all = true;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t offset = label_offset_[i];
    const double* c = centres_.data() + offset;
    const double* inv = inv_sqrt2_sigma_.data() + offset;
    double* nu = nu_work_.data() + offset;
    std::size_t* kept_labels = kept_work_.data() + offset;
    const std::size_t K = label_count_[i];
    const double zi = z[static_cast<Eigen::Index>(i)];
    // ν_ik = exp(−t_k²) / Σ exp(−t_k'²) with t_k = (z − c_k) / (√2 σ_k), computed relative to
    // the nearest label m as exp(−(t_k² − t_m²)): defined (no 0/0, no ∞ − ∞) for every z,
    // however far from the centres.
    double sum = 0.0;
    if (uniform_[i] != 0) {
      // Uniform grid c_k = c_0 + k h, a = h / (√2 σ), d = t_m, j = k − m:
      //   t_k² − t_m² = −2 a d j + a² j²  =>  exp(−(t_k² − t_m²)) = E^j g_|j|,  E = exp(2 a d),
      // one exponential per input. |2 a d| ≤ a² for an interior m; for z beyond the grid E^j
      // only shrinks. So with a² (K − 1) ≤ kUniformGridLimit nothing overflows.
      const double h = grid_spacing_[i];
      // ±∞ for |z| near the overflow limit: then m is an end label and E is 0 or ∞, which the
      // loops below handle (only the decaying direction exists).
      const double position = (zi - grid_first_[i]) / h;
      const double rounded = std::round(position);
      const std::size_t nearest = rounded <= 0.0 ? 0
                                  : rounded >= static_cast<double>(K - 1)
                                      ? K - 1
                                      : static_cast<std::size_t>(rounded);
      const double a = grid_a_[i];
      const double d = (position - static_cast<double>(nearest)) * a;  // t_m
      const double E = std::exp(2.0 * a * d);
      const double* g = grid_g_.data() + offset;
      nu[nearest] = 1.0;
      sum = 1.0;
      double power = 1.0;
      for (std::size_t k = nearest + 1; k < K; ++k) {
        power *= E;
        nu[k] = power * g[k - nearest];
        sum += nu[k];
      }
      const double E_inv = 1.0 / E;
      power = 1.0;
      for (std::size_t k = nearest; k-- > 0;) {
        power *= E_inv;
        nu[k] = power * g[nearest - k];
        sum += nu[k];
      }
    } else {
      double t_min = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < K; ++k) {
        nu[k] = std::abs(zi - c[k]) * inv[k];
        t_min = std::min(t_min, nu[k]);
      }
      if (!std::isfinite(t_min)) return false;  // |z| near the overflow limit
      for (std::size_t k = 0; k < K; ++k) {
        nu[k] = std::exp(-(nu[k] - t_min) * (nu[k] + t_min));
        sum += nu[k];
      }
    }
    const double inv_sum = 1.0 / sum;
    std::size_t kept = 0;
    for (std::size_t k = 0; k < K; ++k) {
      nu[k] *= inv_sum;
      if (nu[k] < kNegligibleFactor) {
        dropped += nu[k];
      } else {
        kept_labels[kept++] = k;
      }
    }
    kept_count_work_[i] = kept;  // ≥ 1: the largest ν is ≥ 1/K
    all = all && kept == K;
  }
  // Commit (pointer swaps, no allocation): a refused z leaves the previous state intact.
  nu_.swap(nu_work_);
  kept_.swap(kept_work_);
  kept_count_.swap(kept_count_work_);
  dropped_mass_ = dropped;
  all_active_ = all;
  const Stage tail = expand(kept_, kept_count_, 1, !all, tail_stage_xi_, tail_stage_rules_);
  tail_size_ = tail.size;
  tail_xi_ = tail.xi;
  tail_rules_ = all ? identity_.data() : tail.rules;
  return true;
}

FuzzyBasis::Stage FuzzyBasis::expand(const std::vector<std::size_t>& labels,
                                     const std::vector<std::size_t>& counts, std::size_t first,
                                     bool want_rules, std::vector<double>* xi_buffers,
                                     std::vector<std::uint32_t>* rule_buffers) noexcept {
  // Inputs are added from the last to `first`, each as the new most significant digit of the
  // rule index: stage output (j, t) = ν_{i, kept_t} · previous_j at position t · size + j, a
  // column-major outer product whose long columns vectorise. Stage s writes buffer s % 2.
  const std::size_t m = input_count_;
  Stage stage{1, nullptr, nullptr};
  static constexpr double kOne = 1.0;
  static constexpr std::uint32_t kZero = 0;
  stage.xi = &kOne;
  stage.rules = &kZero;
  std::size_t s = 0;
  for (std::size_t i = m; i-- > first; ++s) {
    double* out_xi = xi_buffers[s % 2].data();
    std::uint32_t* out_rules = rule_buffers[s % 2].data();
    const std::size_t n = counts[i];
    const std::size_t* kept = labels.data() + label_offset_[i];
    const double* nu = nu_.data() + label_offset_[i];
    const std::size_t size = stage.size;
    const double* previous = stage.xi;
    for (std::size_t t = 0; t < n; ++t) {
      const double factor = nu[kept[t]];
      double* out = out_xi + t * size;
      for (std::size_t j = 0; j < size; ++j) out[j] = factor * previous[j];
      if (want_rules) {
        const std::uint32_t offset = static_cast<std::uint32_t>(kept[t]) * stride_[i];
        std::uint32_t* r = out_rules + t * size;
        for (std::size_t j = 0; j < size; ++j) r[j] = offset + stage.rules[j];
      }
    }
    stage = {stage.size * n, out_xi, want_rules ? out_rules : nullptr};
  }
  return stage;
}

std::size_t FuzzyBasis::materialise_active() noexcept {
  // The last expansion step (input 0) on top of the tail.
  const auto tail = static_cast<Eigen::Index>(tail_size_);
  const Eigen::Map<const Eigen::VectorXd> tail_xi(tail_xi_, tail);
  const std::size_t head = kept_count_[0];
  for (std::size_t t = 0; t < head; ++t) {
    Eigen::Map<Eigen::VectorXd>(result_xi_.data() + t * tail_size_, tail) =
        head_factor(t) * tail_xi;
  }
  if (all_active_) {
    std::copy(identity_.begin(), identity_.end(), result_rules_.begin());
  } else {
    for (std::size_t t = 0; t < head; ++t) {
      const std::uint32_t offset = static_cast<std::uint32_t>(head_label(t)) * stride_[0];
      for (std::size_t j = 0; j < tail_size_; ++j) {
        result_rules_[t * tail_size_ + j] = offset + tail_rules_[j];
      }
    }
  }
  return head * tail_size_;
}

void FuzzyBasis::basis(Eigen::Ref<Eigen::VectorXd> xi) noexcept {
  // All labels in order: the expansion lands in rule order (scratch buffers; the tail stays).
  const Stage full = expand(all_, label_count_, 0, false, full_stage_xi_, full_stage_rules_);
  xi = Eigen::Map<const Eigen::VectorXd>(full.xi, static_cast<Eigen::Index>(full.size));
}

}  // namespace ctracc::control
