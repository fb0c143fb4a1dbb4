#pragma once
// The Θ file: persistence of the adaptive parameters Θ (one vector per fuzzy rule base, eq. (10)
// of the paper) in the daemon's state directory (docs/OPERATIONS.md, "State directory and Θ
// persistence"): saved on stop, restored at start when the controller's rule-base layout is the
// one they were learned with (control::controller_fingerprint). A restored Θ starts the adaptive
// term where the last run left it instead of at theta_initial.
//
// What this file owns is the schema: JSON ({"format": "ctracc-theta", "version": 1,
// "fingerprint": ..., "saved_unix_s": ..., "rule_bases": [{"rules": N, "theta": [...]}, ...]})
// and every check on reading it. The file is replaced atomically
// (common::write_file_atomically): a crash or a full disk at any point leaves either the old
// file or the new one, never a mixture.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

// What save() takes and restore() applies: control::controller_fingerprint() and
// control::controller_theta() / set_controller_theta().
#include "ctracc/control/controller_fingerprint.hpp"
#include "ctracc/control/controller_theta.hpp"
#include "ctracc/control/ctracc.hpp"

namespace ctracc::app {

/// save() failed; the message names the file and the step (write, fsync, rename) and the reason.
class ThetaStoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ThetaStoreOptions {
  std::string directory = "/var/lib/ctracc";  ///< systemd's StateDirectory=ctracc
  std::string file_name = "theta.json";
  /// save() creates a missing directory (mode 0750); systemd creates it for the unit.
  bool create_directory = true;
};

/// What load() or restore() found, in one line for the daemon to log once. Without Θ, `reason`
/// says why ("FILE: reason"); with it, what was restored: "Θ restored from FILE (1 rule base,
/// 625 values)", and after restore() capped values, "; 12 values above theta_max capped to it".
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

  /// Replaces the file atomically with `theta` under `fingerprint`, creating the directory when
  /// options().create_directory. Throws ThetaStoreError (non-finite values included); the
  /// previous file is then untouched.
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
  /// load() for the controller, then control::set_controller_theta(), all or nothing; values
  /// above the controller's theta_max are capped to it (counted in `clipped`, said in
  /// `reason`).
  ThetaLoadResult restore(control::Ctracc& controller) const;

  const Options& options() const noexcept { return options_; }

 private:
  Options options_;
};

}  // namespace ctracc::app
