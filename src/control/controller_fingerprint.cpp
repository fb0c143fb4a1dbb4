#include "ctracc/control/controller_fingerprint.hpp"

#include <fmt/format.h>

#include <charconv>
#include <vector>

#include "ctracc/control/rule_base_layout.hpp"

namespace ctracc::control {
namespace {

// Exact and locale-independent: the hexadecimal form of the double ("0x1.8p+1" → "1.8p+1").
std::string exact(double v) {
  if (v == 0.0) v = 0.0;  // -0 and +0 shape Θ alike
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::hex);
  return std::string(buffer, r.ptr);
}

std::string layout_text(const std::vector<RuleBaseOptions>& bases) {
  std::string out = "ctracc theta layout 1\n";
  out += fmt::format("rule_bases {}\n", bases.size());
  for (std::size_t b = 0; b < bases.size(); ++b) {
    const RuleBaseOptions& base = bases[b];
    out += fmt::format("rule_base {} joints", b);
    for (const std::size_t j : base.joints) out += fmt::format(" {}", j);
    out += fmt::format(" inputs {}\n", base.inputs.size());
    for (std::size_t i = 0; i < base.inputs.size(); ++i) {
      const FuzzyInput& input = base.inputs[i];
      out += fmt::format("input {} signal {} joint {} centres", i, to_string(input.signal),
                         input.joint);
      const auto& centres = input.membership.centres;
      const auto& sigmas = input.membership.sigmas;
      for (const double c : centres) out += " " + exact(c);
      out += " sigmas";
      // One σ for all labels means the same as that σ repeated per label.
      if (sigmas.size() == 1) {
        for (std::size_t k = 0; k < centres.size(); ++k) out += " " + exact(sigmas[0]);
      } else {
        for (const double s : sigmas) out += " " + exact(s);
      }
      out += "\n";
    }
  }
  return out;
}

std::string fingerprint_of(const std::string& text) {
  return fmt::format("fnv1a64:{:016x}", fnv1a64(text));
}

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t hash = 14695981039346656037ull;
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string controller_layout_text(const CtraccOptions& options) {
  if (options.control_case == ControlCase::kComputedTorque) return layout_text({});
  if (!options.rule_bases.empty()) return layout_text(options.rule_bases);
  return layout_text(single_rule_base(static_cast<std::size_t>(options.Kp.rows())));
}

std::string controller_fingerprint(const CtraccOptions& options) {
  return fingerprint_of(controller_layout_text(options));
}

std::string controller_fingerprint(const Ctracc& controller) {
  std::vector<RuleBaseOptions> bases;
  for (std::size_t i = 0; i < controller.rule_base_count(); ++i) {
    bases.push_back(controller.rule_base_layout(i));
  }
  return fingerprint_of(layout_text(bases));
}

}  // namespace ctracc::control
