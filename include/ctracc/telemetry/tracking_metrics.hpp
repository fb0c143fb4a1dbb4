#pragma once
// Tracking metrics of the paper's eq. (24), per joint:
//   Ep = (1/N) Σ (qd_i − q_i)²   (rad²),   Ev = (1/N) Σ (q̇d_i − q̇_i)²   ((rad/s)²),
// the sums over the N counted samples of the last full trajectory cycle, i.e. the samples with
// t in (t_end − T, t_end] where t_end is the last counted sample's time and T the trajectory
// period (2π s for the paper's qd). The window is half-open so that a uniformly sampled periodic
// error is counted once per phase (N = ceil(T / dt) samples). max_abs_e = max |qd − q| over every
// counted sample. Counted are the rows in state `tracking` (the state column of
// tick_record_layout.hpp), or every row when asked: an approach move, a stop, a fault's reaction
// or a hold are not tracking, and their error is not the law's tracking error. Used by
// `ctracc sim --json`, `ctracc compare` and `ctracc report`.

#include <cstddef>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/telemetry/telemetry_log.hpp"

namespace ctracc::telemetry {

/// Options of compute_tracking_metrics().
struct TrackingMetricsOptions {
  double period_s = 2.0 * std::numbers::pi;  ///< T: one trajectory cycle (paper: 2π s)
  /// The state whose rows count (a code of kRowStateNames); nullopt: every row.
  std::optional<std::size_t> state = kTrackingRowState;
  /// When the counted rows span less than T: false refuses (an offline run is planned to span
  /// it); true takes every counted row as the window and sets TrackingMetrics::short_window (a
  /// post-mortem dump holds well under a period).
  bool allow_short_window = false;
};

/// Metrics of one joint.
struct JointTrackingMetrics {
  double Ep = 0.0;         ///< eq. (24), rad² (m²)
  double Ev = 0.0;         ///< eq. (24), (rad/s)² ((m/s)²)
  double max_abs_e = 0.0;  ///< max |qd − q| over the whole log, rad (m)
};

/// Metrics of a log.
struct TrackingMetrics {
  double window_start_s = 0.0;  ///< t_end − T (excluded); with short_window the first counted t
  double window_end_s = 0.0;    ///< t_end (included)
  std::size_t window_samples = 0;
  bool short_window = false;     ///< the counted rows span less than T: all of them are the window
  std::string state;             ///< the state counted ("tracking"), or "all"
  std::size_t rows_counted = 0;  ///< rows in that state
  std::size_t rows_total = 0;    ///< rows in the log
  std::vector<JointTrackingMetrics> joints;
};

/// Throws TelemetryError naming the log when it is empty, T is not positive and finite, no row is
/// in the state counted (the message gives the rows of each state), or the counted rows span less
/// than one period without allow_short_window ("run.csv: the rows in state tracking span 5 s
/// (t = 0 to 5), shorter than one trajectory period T = 6.28319 s").
TrackingMetrics compute_tracking_metrics(const TelemetryLog& log,
                                         const TrackingMetricsOptions& options = {});

}  // namespace ctracc::telemetry
