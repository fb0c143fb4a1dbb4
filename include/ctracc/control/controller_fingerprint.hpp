#pragma once
// What gives the adaptive parameters Θ their meaning (eq. (10) of the paper: one Θ vector per
// fuzzy rule base, one value per rule), as a text and a 64-bit fingerprint of it. Θ learned by
// one controller applies to another exactly when their fingerprints are equal: a Θ file is
// restored under it (app::ThetaStore) and a reload carries Θ over under it. Not real-time
// (allocates).

#include <cstdint>
#include <string>
#include <string_view>

#include "ctracc/control/ctracc.hpp"

namespace ctracc::control {

/// 64-bit FNV-1a of `bytes` (offset basis 14695981039346656037, prime 1099511628211).
std::uint64_t fnv1a64(std::string_view bytes) noexcept;

/// The options that shape Θ, in a canonical text: the rule bases the controller builds (none in
/// Case 1; the default single rule base resolved for n = Kp.rows() joints), each with its joints
/// and its inputs (signal, joint, centres, one σ per label; numbers in exact hexadecimal form).
/// Gains, κ, λ, L and theta_max do not change what Θ means and are left out.
std::string controller_layout_text(const CtraccOptions& options);

/// "fnv1a64:" and 16 hex digits of controller_layout_text(options).
std::string controller_fingerprint(const CtraccOptions& options);
/// The same from a constructed controller's own rule-base layouts (equal to the one of its
/// options).
std::string controller_fingerprint(const Ctracc& controller);

}  // namespace ctracc::control
