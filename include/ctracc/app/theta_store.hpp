#pragma once
// Persistence of the adaptive parameters Θ (one vector per fuzzy rule base, eq. (10) of the
// paper) in the daemon's state directory (docs/OPERATIONS.md, "State
// directory"): saved on stop, restored at start when the controller's rule-base layout is the one
// they were learned with. A restored Θ starts the adaptive term where the last run left it
// instead of at theta_initial.
//
// The file is JSON ({"format": "ctracc-theta", "version": 1, "fingerprint": ..., "rule_bases":
// [{"rules": N, "theta": [...]}, ...]}), replaced atomically: a temporary file in the same
// directory, fsync, rename over the old one, fsync of the directory. A crash or a full disk at
// any point leaves either the old file or the new one, never a mixture.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ctracc/control/ctracc.hpp"

namespace ctracc::app {

/// save() failed; the message names the file and the step (write, fsync, rename) and the reason.
class ThetaStoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 64-bit FNV-1a of `bytes` (offset basis 14695981039346656037, prime 1099511628211).
std::uint64_t fnv1a64(std::string_view bytes) noexcept;

/// The options that shape Θ, in a canonical text: the rule bases the controller builds (none in
/// Case 1; the default single rule base resolved for n = Kp.rows() joints), each with its joints
/// and its inputs (signal, joint, centres, one σ per label; numbers in exact hexadecimal form).
/// Gains, κ, λ, L and theta_max do not change what Θ means and are left out.
std::string controller_layout_text(const control::CtraccOptions& options);

/// "fnv1a64:" and 16 hex digits of controller_layout_text(options).
std::string controller_fingerprint(const control::CtraccOptions& options);
/// The same from a constructed controller's own rule-base layouts (equal to the one of its
/// options).
std::string controller_fingerprint(const control::Ctracc& controller);

struct ThetaStoreOptions {
  std::string directory = "/var/lib/ctracc";  ///< systemd's StateDirectory=ctracc
  std::string file_name = "theta.json";
  /// save() creates a missing directory (mode 0750); systemd creates it for the unit.
  bool create_directory = true;
};

/// What load() or restore() found. Without Θ, `reason` says why (for the daemon to log once);
/// with it, what was restored.
struct ThetaLoadResult {
  std::optional<std::vector<Eigen::VectorXd>> theta;  ///< one vector per rule base
  std::string reason;
  std::size_t clipped = 0;  ///< restore(): values above the controller's theta_max, capped
  explicit operator bool() const noexcept { return theta.has_value(); }
};

/// The Θ file of one state directory. Not real-time (file I/O): call it before the loop starts
/// and after it stopped.
class ThetaStore {
 public:
  using Options = ThetaStoreOptions;

  explicit ThetaStore(Options options = {});

  /// directory/file_name.
  std::string path() const;

  /// Replaces the file atomically with `theta` under `fingerprint`. Throws ThetaStoreError
  /// (non-finite values included); the previous file is then untouched.
  void save(const std::string& fingerprint, const std::vector<Eigen::VectorXd>& theta) const;

  /// Reads the file; returns no Θ, with the reason, when it is missing, unreadable, not a regular
  /// file (a FIFO is refused at once, never waited on; a symbolic link is not followed), over
  /// 64 MiB, corrupt, saved under another fingerprint, of another number of rule bases or sizes,
  /// or holds a value that is not finite and ≥ 0. The reason is "FILE: reason" or
  /// "FILE: field.path: reason" ("theta.json: rule_bases[1].theta[3]: is -0.5 (not a finite
  /// number >= 0)"). `sizes` are the rule counts the caller expects. Never throws (except
  /// std::bad_alloc).
  ThetaLoadResult load(const std::string& fingerprint, const std::vector<std::size_t>& sizes) const;

  /// save() of the controller's Θ under its fingerprint.
  void save(const control::Ctracc& controller) const;
  /// load() for the controller, then set_theta() on every rule base, all or nothing; values
  /// above the controller's theta_max are capped to it (counted in `clipped`).
  ThetaLoadResult restore(control::Ctracc& controller) const;

  const Options& options() const noexcept { return options_; }

 private:
  Options options_;
};

/// The controller's Θ, one vector per rule base (not rt-safe: allocates).
std::vector<Eigen::VectorXd> controller_theta(const control::Ctracc& controller);

/// Sets every rule base's Θ, all or nothing, capping values above the controller's theta_max;
/// returns how many were capped. E.g. to carry Θ over to the controller a reload prepares, when
/// both have the same controller_fingerprint(). Not rt-safe. Throws control::ControlOptionsError
/// (and leaves Θ unchanged) for a wrong count or size, or a value that is negative or not finite.
std::size_t set_controller_theta(control::Ctracc& controller, std::vector<Eigen::VectorXd> theta);

}  // namespace ctracc::app
