#pragma once
// The Prometheus text exposition format (version 0.0.4) of what ctracc-scope knows: the daemon's
// `metrics` reply (docs/OPERATIONS.md, "metrics") and the scope's own figures. Pure: the same
// inputs give the same text (docs/SCOPE.md lists every metric).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ctracc::scope {

/// What the scope measured itself, over its recent samples of the daemon.
struct ScopeFigures {
  /// Per joint (the reply's "joints" order): sqrt(mean((q - q_d)²)) over the window's samples,
  /// rad. Empty: no sample yet.
  std::vector<double> tracking_error_rms_rad;
  double window_s = 10.0;           ///< the window those are over, s
  std::uint64_t samples = 0;        ///< samples in the window
  std::uint64_t poll_failures = 0;  ///< requests to the daemon that failed since start
};

/// `metrics` null: the daemon could not be asked (only ctracc_up 0 and the scope's own counter).
/// Throws nlohmann::json::exception for a reply without the fields a `metrics` reply has.
std::string prometheus_text(const nlohmann::json* metrics, const ScopeFigures& figures);

/// A label value escaped as the format asks: backslash, double quote and line feed.
std::string escape_label_value(const std::string& value);

}  // namespace ctracc::scope
