#pragma once
// `ctracc sim`: one case of a configuration on the simulated plant, faster than real time, with
// the daemon's own tick (ControlCycle) and its safety guard.

#include <cstddef>
#include <optional>
#include <string>

#include "ctracc/config/config.hpp"
#include "ctracc/control/ctracc.hpp"
#include "ctracc/safety/fault.hpp"
#include "ctracc/telemetry/telemetry_log.hpp"
#include "ctracc/telemetry/tracking_metrics.hpp"

namespace ctracc::app {

struct OfflineRunResult {
  control::ControlCase control_case;
  telemetry::TelemetryLog log;         ///< every tick
  telemetry::TrackingMetrics metrics;  ///< eq. (24) over the last period, max |e| overall
  safety::FaultRecord fault;           ///< the first latched fault, if any
  std::size_t ticks = 0;
  double wall_time_s = 0.0;
  Eigen::VectorXd final_theta_norm;  ///< ‖Θ‖ of each rule base at the end
};

/// The telemetry of one run is held in memory: at most this many bytes (duration × rate ×
/// (1 + 6 n) doubles); `ctracc compare` holds three.
inline constexpr std::size_t kMaxOfflineLogBytes = std::size_t{256} << 20;

/// Checks that a run can start and produce its metrics, without running it: hal.type sim, a
/// positive finite duration whose log fits kMaxOfflineLogBytes and spans one trajectory period,
/// a period for eq. (24), an approach from hal.sim.initial_position_rad. Throws UsageError
/// ("--duration: ...") when `duration_s` is at fault, config::ConfigError (naming the key, e.g.
/// run.duration_s, trajectory.period_s) when the configuration is.
void check_offline_run(const config::Config& config, std::optional<double> duration_s);

/// Runs the simulation. Not rt (allocates the log). Throws what check_offline_run throws, and
/// on a failure of the run itself.
OfflineRunResult run_offline(const config::Config& config, control::ControlCase control_case,
                             std::optional<double> duration_s = std::nullopt);

}  // namespace ctracc::app
