#include "ctracc/control/ctracc.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "ctracc/control/compensation_terms.hpp"
#include "ctracc/control/errors.hpp"
#include "matrix_size_text.hpp"

namespace ctracc::control {
namespace {

void require_gain(const Eigen::MatrixXd& K, std::size_t n, const char* name) {
  const auto m = static_cast<Eigen::Index>(n);
  if (K.rows() != m || K.cols() != m) {
    throw ControlOptionsError(std::string("controller: ") + name + " is " + matrix_size_text(K) +
                              ", expected " + std::to_string(n) + "x" + std::to_string(n) +
                              " for the model's " + std::to_string(n) + " joints");
  }
  if (!K.allFinite()) {
    throw ControlOptionsError(std::string("controller: ") + name + " has a non-finite entry");
  }
  if ((K - K.transpose()).norm() > 1e-12 * K.norm()) {
    throw ControlOptionsError(std::string("controller: ") + name + " is not symmetric");
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(K, Eigen::EigenvaluesOnly);
  if (!(eigen.eigenvalues()(0) > 0.0)) {
    std::ostringstream out;
    out << "controller: " << name << " is not positive definite (smallest eigenvalue "
        << eigen.eigenvalues()(0) << ")";
    throw ControlOptionsError(out.str());
  }
}

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    std::ostringstream out;
    out << "controller: " << name << " = " << value << " is not positive";
    throw ControlOptionsError(out.str());
  }
}

bool needs_riccati(ControlCase c) {
  return c != ControlCase::kComputedTorque;
}

}  // namespace

const char* to_string(ControlCase c) noexcept {
  switch (c) {
    case ControlCase::kComputedTorque:
      return "ct";
    case ControlCase::kAdaptiveFuzzy:
      return "ct_af";
    case ControlCase::kCtracc:
      return "ctracc";
  }
  return "?";
}

std::optional<ControlCase> parse_control_case(std::string_view name) noexcept {
  for (ControlCase c :
       {ControlCase::kComputedTorque, ControlCase::kAdaptiveFuzzy, ControlCase::kCtracc}) {
    if (name == to_string(c)) return c;
  }
  return std::nullopt;
}

const char* to_string(Ctracc::Status status) noexcept {
  switch (status) {
    case Ctracc::Status::kOk:
      return "ok";
    case Ctracc::Status::kInvalidInput:
      return "invalid input";
    case Ctracc::Status::kInvalidTimeStep:
      return "invalid time step";
    case Ctracc::Status::kNonFiniteOutput:
      return "non-finite output";
  }
  return "?";
}

CtraccOptions paper_options(std::size_t n) {
  const auto m = static_cast<Eigen::Index>(n);
  CtraccOptions o;
  o.Kp = 100.0 * Eigen::MatrixXd::Identity(m, m);
  o.Kv = 20.0 * Eigen::MatrixXd::Identity(m, m);
  o.Q = 30.0 * Eigen::MatrixXd::Identity(2 * m, 2 * m);
  o.R_inv = 20.0 * Eigen::MatrixXd::Identity(m, m);
  o.xi = 0.3;
  return o;
}

Ctracc::Ctracc(model::Chain nominal, const Options& options)
    : options_(options),
      n_(nominal.dof()),
      model_(std::move(nominal)),
      fuzzy_on_(options.control_case != ControlCase::kComputedTorque),
      hinf_on_(options.control_case == ControlCase::kCtracc) {
  if (n_ == 0) throw ControlOptionsError("controller: the nominal model has no moving joints");
  require_gain(options_.Kp, n_, "Kp");
  require_gain(options_.Kv, n_, "Kv");
  const auto n = static_cast<Eigen::Index>(n_);
  BtP_ = Eigen::MatrixXd::Zero(n, 2 * n);
  if (needs_riccati(options_.control_case)) {
    RiccatiProblem problem{options_.Kp, options_.Kv, options_.Q, options_.R_inv, options_.xi};
    riccati_ = solve_riccati(problem, options_.riccati);
    BtP_ = riccati_.P.bottomRows(n);
  }
  if (fuzzy_on_) {
    require_positive(options_.kappa, "kappa");
    std::vector<RuleBaseOptions> layouts =
        options_.rule_bases.empty() ? single_rule_base(n_) : options_.rule_bases;
    std::vector<int> owner(n_, -1);
    for (std::size_t b = 0; b < layouts.size(); ++b) {
      const RuleBaseOptions& layout = layouts[b];
      const std::string where = "controller: rule base " + std::to_string(b);
      if (layout.inputs.empty()) throw ControlOptionsError(where + " has no inputs");
      if (layout.joints.empty()) throw ControlOptionsError(where + " acts on no joint");
      AdaptiveFuzzyBound::Options bound;
      for (const FuzzyInput& input : layout.inputs) {
        if (input.joint >= n_) {
          throw ControlOptionsError(where + ": input " + to_string(input.signal) + " of joint " +
                                    std::to_string(input.joint) + ", but the model has " +
                                    std::to_string(n_) + " joints");
        }
        bound.basis.inputs.push_back(input.membership);
      }
      for (std::size_t j : layout.joints) {
        if (j >= n_) {
          throw ControlOptionsError(where + " acts on joint " + std::to_string(j) +
                                    ", but the model has " + std::to_string(n_) + " joints");
        }
        if (owner[j] >= 0) {
          throw ControlOptionsError(where + " acts on joint " + std::to_string(j) +
                                    ", already covered by rule base " + std::to_string(owner[j]));
        }
        owner[j] = static_cast<int>(b);
      }
      bound.basis.max_rules = options_.max_rules;
      bound.lambda = options_.lambda;
      bound.L = options_.L;
      bound.theta_max = options_.theta_max;
      bound.theta_initial = options_.theta_initial;
      try {
        bases_.push_back(
            RuleBase{layout, AdaptiveFuzzyBound(bound),
                     Eigen::VectorXd::Zero(static_cast<Eigen::Index>(layout.inputs.size()))});
      } catch (const ControlOptionsError& e) {
        throw ControlOptionsError(where + ": " + e.what());
      }
    }
  }
  e_ = Eigen::VectorXd::Zero(n);
  de_ = Eigen::VectorXd::Zero(n);
  s_ = Eigen::VectorXd::Zero(n);
  Phi_f_ = Eigen::VectorXd::Zero(n);
  Phi_h_ = Eigen::VectorXd::Zero(n);
  rho_ = Eigen::VectorXd::Zero(n);
  a_ = Eigen::VectorXd::Zero(n);
}

Ctracc::Status Ctracc::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                              const Eigen::Ref<const Eigen::VectorXd>& dq,
                              const Eigen::Ref<const Eigen::VectorXd>& qd,
                              const Eigen::Ref<const Eigen::VectorXd>& dqd,
                              const Eigen::Ref<const Eigen::VectorXd>& ddqd, double dt,
                              Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const auto n = static_cast<Eigen::Index>(n_);
  const bool sizes_ok = q.size() == n && dq.size() == n && qd.size() == n && dqd.size() == n &&
                        ddqd.size() == n && tau.size() == n;
  if (!sizes_ok || !q.allFinite() || !dq.allFinite() || !qd.allFinite() || !dqd.allFinite() ||
      !ddqd.allFinite()) {
    if (tau.size() == n) tau.setConstant(std::numeric_limits<double>::quiet_NaN());
    ++invalid_inputs_;
    return Status::kInvalidInput;
  }
  e_ = qd - q;
  de_ = dqd - dq;
  // a = q̈d + Kv ė + Kp e (+ Φf + Φh): the acceleration that the nominal model turns into τ.
  // Coefficient-based (lazy) products: for a handful of joints a blocked gemv call costs more
  // than the arithmetic.
  a_ = ddqd;
  a_.noalias() += options_.Kv.lazyProduct(de_);
  a_.noalias() += options_.Kp.lazyProduct(e_);

  const bool dt_ok = std::isfinite(dt) && dt > 0.0;
  if (fuzzy_on_) {
    s_.noalias() = BtP_.leftCols(n).lazyProduct(e_);
    s_.noalias() += BtP_.rightCols(n).lazyProduct(de_);
    if (hinf_on_) {
      robust_hinf_term(options_.R_inv, s_, Phi_h_);
      a_ += Phi_h_;
    }
    for (RuleBase& base : bases_) {
      const std::vector<FuzzyInput>& inputs = base.layout.inputs;
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        const auto j = static_cast<Eigen::Index>(inputs[i].joint);
        double value = 0.0;
        switch (inputs[i].signal) {
          case FuzzySignal::kPosition:
            value = q[j];
            break;
          case FuzzySignal::kVelocity:
            value = dq[j];
            break;
          case FuzzySignal::kPositionError:
            value = e_[j];
            break;
          case FuzzySignal::kVelocityError:
            value = de_[j];
            break;
        }
        base.z[static_cast<Eigen::Index>(i)] = value;
      }
      double drive2 = 0.0;
      for (std::size_t j : base.layout.joints) {
        drive2 += s_[static_cast<Eigen::Index>(j)] * s_[static_cast<Eigen::Index>(j)];
      }
      // A refused z (only for |z| ~ 1e308: the inputs are finite) leaves ρ as it was.
      base.bound.step(base.z, std::sqrt(drive2), dt_ok ? dt : -1.0);
      const double rho = base.bound.rho();
      for (std::size_t j : base.layout.joints) {
        const auto k = static_cast<Eigen::Index>(j);
        rho_[k] = rho;
        Phi_f_[k] = adaptive_fuzzy_term(rho, s_[k], options_.kappa);
      }
    }
    a_ += Phi_f_;
  }
  model_.inverse_dynamics(q, dq, a_, tau);
  if (!tau.allFinite()) {
    tau.setConstant(std::numeric_limits<double>::quiet_NaN());
    ++invalid_inputs_;
    return Status::kNonFiniteOutput;
  }
  if (fuzzy_on_ && !dt_ok) {
    ++skipped_adaptations_;
    return Status::kInvalidTimeStep;
  }
  return Status::kOk;
}

void Ctracc::set_theta(std::size_t rule_base, const Eigen::Ref<const Eigen::VectorXd>& theta) {
  if (rule_base >= bases_.size()) {
    throw ControlOptionsError("controller: no rule base " + std::to_string(rule_base) + " (has " +
                              std::to_string(bases_.size()) + ")");
  }
  bases_[rule_base].bound.set_theta(theta);
}

void Ctracc::reset_adaptation() noexcept {
  for (RuleBase& base : bases_) base.bound.reset();
}

bool Ctracc::adopt_adaptation(const Ctracc& other) noexcept {
  if (other.bases_.size() != bases_.size()) return false;
  for (std::size_t i = 0; i < bases_.size(); ++i) {
    if (other.bases_[i].bound.rule_count() != bases_[i].bound.rule_count()) return false;
  }
  for (std::size_t i = 0; i < bases_.size(); ++i)
    bases_[i].bound.adopt_theta(other.bases_[i].bound);
  return true;
}

}  // namespace ctracc::control
