// `controller` -> control::CtraccOptions, with the rule for the Gaussian labels of the fuzzy
// inputs (docs/CONFIG.md, "Fuzzy labels").

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "ctracc/control/rule_base_layout.hpp"
#include "sections.hpp"
#include "value_text.hpp"

namespace ctracc::config::detail {
namespace {

// The labels rule. Centres within ±kMaxCentre (rad, rad/s), neighbours at least kMinSpacing
// apart; every σ a normal positive double within a factor kSigmaRatio of ℓ, the smallest
// spacing (1 for a single label). Then (|z| + |c|) / (√2 σ) ≤ (1e6 + 1e3) / (√2 · 1e-9) ≈
// 7e14 for every state |z| ≤ FuzzyBasis::kEvaluableRange (1e6): no label's distance overflows,
// and the basis (7), normalised at the nearest label (fuzzy_basis.hpp), never becomes all zero.
constexpr double kMaxCentre = 1e3;
constexpr double kMinSpacing = 1e-6;
constexpr double kSigmaRatio = 1e3;

// The total over all rule bases: the controller allocates Θ, ξ and their work buffers for every
// rule, and the tick evaluates every rule base.
constexpr std::size_t kMaxTotalRules = std::size_t{1} << 20;

control::MembershipOptions read_labels(YamlMap m, const control::MembershipOptions& fallback) {
  control::MembershipOptions o = fallback;
  const YAML::Node centres = m.node("centres");
  if (centres.IsDefined() && !centres.IsNull()) {
    if (!centres.IsSequence() || centres.size() == 0)
      m.fail("centres", "expected a non-empty list of numbers");
    o.centres.clear();
    for (std::size_t i = 0; i < centres.size(); ++i) {
      const double c = m.number_of(centres[i], "centres");
      if (std::abs(c) > kMaxCentre)
        m.fail("centres", fmt::format("{:g} is outside [-{:g}, {:g}]", c, kMaxCentre, kMaxCentre));
      if (!o.centres.empty() && c <= o.centres.back())
        m.fail("centres", "must be strictly increasing");
      if (!o.centres.empty() && c - o.centres.back() < kMinSpacing) {
        m.fail("centres",
               fmt::format("{:g} and {:g} are closer than {:g}", o.centres.back(), c, kMinSpacing));
      }
      o.centres.push_back(c);
    }
  }
  const YAML::Node sigma = m.node("sigma");
  const bool given = sigma.IsDefined() && !sigma.IsNull();
  if (given) {
    o.sigmas.clear();
    const auto add = [&](const YAML::Node& n) {
      const double s = m.number_of(n, "sigma");
      if (!(s > 0.0)) m.fail("sigma", "every sigma must be a positive number");
      if (!std::isnormal(s)) {
        m.fail("sigma", fmt::format("{:g} is subnormal (1/sigma overflows); every sigma must be a "
                                    "normal positive number",
                                    s));
      }
      o.sigmas.push_back(s);
    };
    if (sigma.IsSequence()) {
      for (const auto& s : sigma) add(s);
    } else {
      add(sigma);
    }
  }
  if (o.sigmas.size() != 1 && o.sigmas.size() != o.centres.size())
    m.fail("sigma", fmt::format("expected one sigma or one per centre ({})", o.centres.size()));
  double spacing = o.centres.size() > 1 ? o.centres[1] - o.centres[0] : 1.0;
  for (std::size_t k = 2; k < o.centres.size(); ++k)
    spacing = std::min(spacing, o.centres[k] - o.centres[k - 1]);
  for (const double s : o.sigmas) {
    if (s < spacing / kSigmaRatio || s > spacing * kSigmaRatio) {
      m.fail("sigma",
             fmt::format("{:g}{} is outside [{:g}, {:g}]: 1/{:g} to {:g} times the smallest "
                         "spacing of the centres ({:g})",
                         s, given ? "" : " (the default)", spacing / kSigmaRatio,
                         spacing * kSigmaRatio, kSigmaRatio, kSigmaRatio, spacing));
    }
  }
  m.record("centres", vector_text(o.centres));
  // The σ of each label: one σ for all reads as the same list written out.
  std::vector<double> per_label(o.centres.size(), o.sigmas.front());
  if (o.sigmas.size() == o.centres.size()) per_label = o.sigmas;
  m.record("sigma", vector_text(per_label));
  m.finish();
  return o;
}

// "q1", "dq12", ...: a signal name and a joint number 1..n, nothing else.
bool parse_input(const std::string& name, std::size_t n, control::FuzzySignal& signal,
                 std::size_t& joint) {
  const std::size_t digits = name.find_first_of("0123456789");
  if (digits == std::string::npos || digits == 0) return false;
  const auto parsed = control::parse_fuzzy_signal(name.substr(0, digits));
  if (!parsed || name[digits] == '0') return false;
  unsigned long value = 0;
  const char* end = name.data() + name.size();
  const auto [ptr, ec] = std::from_chars(name.data() + digits, end, value);
  if (ec != std::errc{} || ptr != end || value < 1 || value > n) return false;
  signal = *parsed;
  joint = value - 1;
  return true;
}

std::string rule_bases_text(const std::vector<control::RuleBaseOptions>& bases) {
  std::string s = "[";
  for (std::size_t b = 0; b < bases.size(); ++b) {
    s += b == 0 ? "{inputs: [" : ", {inputs: [";
    for (std::size_t i = 0; i < bases[b].inputs.size(); ++i) {
      s += fmt::format("{}{}{}", i == 0 ? "" : ", ", control::to_string(bases[b].inputs[i].signal),
                       bases[b].inputs[i].joint + 1);
    }
    s += "], joints: [";
    for (std::size_t j = 0; j < bases[b].joints.size(); ++j)
      s += fmt::format("{}{}", j == 0 ? "" : ", ", bases[b].joints[j] + 1);
    s += "]}";
  }
  return s + "]";
}

std::vector<control::RuleBaseOptions> read_custom_rule_bases(
    YamlMap& fuzzy, std::size_t n, const control::MembershipOptions& pos,
    const control::MembershipOptions& vel) {
  const YAML::Node list = fuzzy.node("rule_bases");
  if (!list.IsDefined() || !list.IsSequence() || list.size() == 0) {
    fuzzy.fail("rule_bases", "structure: custom needs a non-empty list of rule bases");
  }
  // Every joint belongs to at most one rule base (rule_base_layout.hpp).
  if (list.size() > n)
    fuzzy.fail("rule_bases", fmt::format("{} rule bases for {} joints", list.size(), n));
  std::vector<control::RuleBaseOptions> bases;
  for (std::size_t b = 0; b < list.size(); ++b) {
    YamlMap base(list[b], fuzzy.file(), fuzzy.key_path(fmt::format("rule_bases[{}]", b)));
    control::RuleBaseOptions rb;
    const YAML::Node inputs = base.node("inputs");
    if (!inputs.IsSequence() || inputs.size() == 0)
      base.fail("inputs", "expected a non-empty list like [q1, dq1]");
    for (const auto& in : inputs) {
      const std::string name = in.IsScalar() ? in.Scalar() : "";
      control::FuzzySignal signal{};
      std::size_t joint = 0;
      if (!parse_input(name, n, signal, joint)) {
        base.fail("inputs",
                  fmt::format("'{}' is not a signal q, dq, e or de followed by a joint number 1-{}",
                              name, n));
      }
      const bool velocity_like = signal == control::FuzzySignal::kVelocity ||
                                 signal == control::FuzzySignal::kVelocityError;
      rb.inputs.push_back({signal, joint, velocity_like ? vel : pos});
    }
    const YAML::Node joints = base.node("joints");
    if (!joints.IsSequence() || joints.size() == 0)
      base.fail("joints", "expected a non-empty list of joint numbers");
    for (const auto& j : joints) {
      long joint = 0;
      if (!parse_yaml_integer(j, joint).empty() || joint < 1 ||
          static_cast<std::size_t>(joint) > n) {
        base.fail("joints", fmt::format("joint numbers are 1-{}", n));
      }
      rb.joints.push_back(static_cast<std::size_t>(joint - 1));
    }
    base.finish();
    bases.push_back(std::move(rb));
  }
  return bases;
}

}  // namespace

control::CtraccOptions read_controller(YamlMap m, std::size_t n) {
  control::CtraccOptions o = control::paper_options(n);
  const auto index = static_cast<Eigen::Index>(n);
  const std::string c = m.choice("case", "ctracc", {"ct", "ct_af", "ctracc"});
  o.control_case = *control::parse_control_case(c);
  o.Kp = m.matrix("kp", index, o.Kp);
  o.Kv = m.matrix("kv", index, o.Kv);

  YamlMap hinf = m.map("hinf");
  o.xi = hinf.number_in("xi", o.xi, 0.0, 1e12, true);
  o.Q = hinf.matrix("q", 2 * index, o.Q);
  if (hinf.has("r") && hinf.has("r_inv")) hinf.fail("r", "give r or r_inv, not both");
  if (hinf.has("r")) {
    const Eigen::MatrixXd R = hinf.matrix("r", index, Eigen::MatrixXd());
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(R);
    if (!lu.isInvertible()) hinf.fail("r", "is singular");
    o.R_inv = lu.inverse();
    hinf.node("r_inv");
    hinf.record("r_inv", matrix_text(o.R_inv));
  } else {
    hinf.node("r");
    hinf.record("r", "");
    o.R_inv = hinf.matrix("r_inv", index, o.R_inv);
  }
  hinf.finish();

  YamlMap fuzzy = m.map("fuzzy");
  const control::MembershipOptions pos = read_labels(fuzzy.map("position_labels"), {});
  const control::MembershipOptions vel = read_labels(fuzzy.map("velocity_labels"), {});
  const std::string structure =
      fuzzy.choice("structure", "auto", {"auto", "single", "per_joint", "custom"});
  if (structure == "custom") {
    o.rule_bases = read_custom_rule_bases(fuzzy, n, pos, vel);
  } else {
    fuzzy.node("rule_bases");
    if (fuzzy.has("rule_bases")) fuzzy.fail("rule_bases", "only with structure: custom");
    const bool single = structure == "single" || (structure == "auto" && n <= 2);
    o.rule_bases = single ? control::single_rule_base(n, pos, vel)
                          : control::per_joint_rule_bases(n, pos, vel);
  }
  fuzzy.record("rule_bases", rule_bases_text(o.rule_bases));
  std::size_t total = 0;
  for (const control::RuleBaseOptions& rb : o.rule_bases) {
    std::size_t rules = 1;
    for (const control::FuzzyInput& in : rb.inputs) {
      const std::size_t labels = in.membership.centres.size();
      rules = rules > kMaxTotalRules / labels ? kMaxTotalRules + 1 : rules * labels;
    }
    total = std::min(total + rules, kMaxTotalRules + 1);
  }
  if (total > kMaxTotalRules) {
    throw ConfigError(m.file(), fuzzy.path(),
                      fmt::format("the rule bases have more than {} rules in all (Θ and ξ are "
                                  "held for every rule, and every tick evaluates them); use "
                                  "fewer labels or inputs, or structure: per_joint",
                                  kMaxTotalRules));
  }
  o.kappa = fuzzy.number_in("kappa", o.kappa, 0.0, 1e12, true);
  o.lambda = fuzzy.number_in("lambda_per_s", o.lambda, 0.0, 1e6);
  o.L = fuzzy.number_in("gain", o.L, 0.0, 1e12, true);
  o.theta_max = fuzzy.number_in("theta_max", o.theta_max, 0.0, 1e12, true);
  o.theta_initial = fuzzy.number_in("theta_initial", o.theta_initial, 0.0, o.theta_max);
  fuzzy.finish();
  m.finish();
  return o;
}

}  // namespace ctracc::config::detail
