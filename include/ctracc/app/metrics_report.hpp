#pragma once
// Table-1 style output of eq. (24) metrics and gnuplot figures like the paper's Figs 3–5.

#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ctracc/telemetry/telemetry_log.hpp"
#include "ctracc/telemetry/tracking_metrics.hpp"

namespace ctracc::app {

/// {"case": name, "joints": [{"Ep":…, "Ev":…, "max_abs_e":…}, …], "state": "tracking",
///  "rows_counted":…, "rows_total":…, "window_samples":…, "window_s": [start, end],
///  "short_window": false}
nlohmann::json metrics_json(const std::string& case_name, const telemetry::TrackingMetrics& m);

/// Which rows the figures are over: "Ep, Ev over the last period of the 6284 rows in state
/// tracking of 7284 (6284 samples, t = 0.0000 to 6.2832 s); max|e| over all of them".
std::string counted_rows_text(const telemetry::TrackingMetrics& m);

/// One row per case and joint: Ep (rad²), Ev ((rad/s)²), max |e| (rad), then which rows they
/// are over (counted_rows_text); with `baseline` (index into `metrics`), the improvement over it
/// in percent.
void print_metrics_table(std::ostream& out, const std::vector<std::string>& case_names,
                         const std::vector<telemetry::TrackingMetrics>& metrics, int baseline = -1);

/// Writes <dir>/<stem>_position.png, _velocity.png, _torque.png (desired against actual per
/// joint) with gnuplot. Throws std::runtime_error if gnuplot is missing or fails.
std::vector<std::string> plot_log(const telemetry::TelemetryLog& log, const std::string& dir,
                                  const std::string& stem, const std::string& title);

}  // namespace ctracc::app
