#include "ctracc/telemetry/tracking_metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {
namespace {

// "of 1200 rows: 700 moving, 500 holding" for the refusal of a log with no row to count.
std::string state_census(const TelemetryLog& log) {
  std::array<std::size_t, kRowStateNames.size()> counts{};
  for (std::size_t i = 0; i < log.size(); ++i) ++counts[log.state(i)];
  std::ostringstream out;
  out << "of " << log.size() << " rows:";
  const char* separator = " ";
  for (std::size_t s = 0; s < counts.size(); ++s) {
    if (counts[s] == 0) continue;
    out << separator << counts[s] << ' ' << kRowStateNames[s];
    separator = ", ";
  }
  return out.str();
}

}  // namespace

TrackingMetrics compute_tracking_metrics(const TelemetryLog& log,
                                         const TrackingMetricsOptions& options) {
  const double period = options.period_s;
  if (!std::isfinite(period) || period <= 0.0) {
    std::ostringstream msg;
    msg << log.source() << ": trajectory period " << period << " s: must be positive and finite";
    throw TelemetryError(msg.str());
  }
  if (log.empty()) {
    throw TelemetryError(log.source() + ": no samples, the metrics need one trajectory period");
  }
  if (options.state && *options.state >= kRowStateNames.size()) {
    throw TelemetryError(log.source() + ": state code " + std::to_string(*options.state) +
                         " is not a state");
  }
  const std::size_t rows = log.size();
  const auto counted = [&](std::size_t i) {
    return !options.state || log.state(i) == *options.state;
  };
  const std::string state_name =
      options.state ? std::string(kRowStateNames[*options.state]) : std::string("all");
  const std::string rows_name = options.state ? "the rows in state " + state_name : "the rows";
  std::size_t first = rows;
  std::size_t last = 0;
  std::size_t rows_counted = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    if (!counted(i)) continue;
    first = std::min(first, i);
    last = i;
    ++rows_counted;
  }
  if (rows_counted == 0) {
    throw TelemetryError(log.source() + ": no row in state " + state_name + " (" +
                         state_census(log) + ")");
  }
  const double t_begin = log.time_s(first);
  const double t_end = log.time_s(last);
  // Sample times are exact to ~1e-15 relative; 1e-9 s absorbs their rounding at the window edge
  // and is far below any sample spacing (125 µs at 8 kHz).
  const double slack = 1e-9 * std::max(1.0, std::abs(t_end));
  const bool short_window = t_end - t_begin < period - slack;
  if (short_window && !options.allow_short_window) {
    std::ostringstream msg;
    msg << log.source() << ": " << rows_name << " span " << t_end - t_begin << " s (t = " << t_begin
        << " to " << t_end << "), shorter than one trajectory period T = " << period << " s";
    throw TelemetryError(msg.str());
  }

  TrackingMetrics metrics;
  metrics.state = state_name;
  metrics.rows_counted = rows_counted;
  metrics.rows_total = rows;
  metrics.short_window = short_window;
  metrics.window_end_s = t_end;
  // With a short window every counted row is in it: the bound is just before the first one.
  metrics.window_start_s = short_window ? t_begin : t_end - period;
  const double threshold = short_window ? -INFINITY : metrics.window_start_s + slack;
  metrics.joints.resize(log.dof());
  for (std::size_t i = first; i <= last; ++i) {
    if (!counted(i)) continue;
    const bool in_window = log.time_s(i) > threshold;
    if (in_window) {
      ++metrics.window_samples;
    }
    for (std::size_t j = 0; j < log.dof(); ++j) {
      JointTrackingMetrics& m = metrics.joints[j];
      const double e = log.value(i, Quantity::kQd, j) - log.value(i, Quantity::kQ, j);
      // fmax would hide a NaN; a non-finite error must show in the result.
      const double abs_e = std::abs(e);
      m.max_abs_e = (abs_e > m.max_abs_e || std::isnan(abs_e)) ? abs_e : m.max_abs_e;
      if (in_window) {
        const double de = log.value(i, Quantity::kDqd, j) - log.value(i, Quantity::kDq, j);
        m.Ep += e * e;
        m.Ev += de * de;
      }
    }
  }
  if (metrics.window_samples == 0) {
    std::ostringstream msg;
    msg << log.source() << ": no sample in the last period (" << metrics.window_start_s << ", "
        << t_end << "] s";
    throw TelemetryError(msg.str());
  }
  for (JointTrackingMetrics& m : metrics.joints) {
    m.Ep /= static_cast<double>(metrics.window_samples);
    m.Ev /= static_cast<double>(metrics.window_samples);
  }
  return metrics;
}

}  // namespace ctracc::telemetry
