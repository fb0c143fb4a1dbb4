#include "ctracc/app/offline_run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "ctracc/app/control_cycle.hpp"
#include "ctracc/app/reference_factory.hpp"
#include "ctracc/app/simulated_robot.hpp"
#include "ctracc/app/vector_parsing.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/safety/guard.hpp"
#include "ctracc/sim/simulated_joint_bus.hpp"
#include "ctracc/telemetry/tick_record_layout.hpp"
#include "ctracc/traj/approach_then_track.hpp"

namespace ctracc::app {
namespace {

// Telemetry kept in memory, preallocated for the whole run.
class MemorySink final : public RecordSink {
 public:
  explicit MemorySink(telemetry::TelemetryLog& log) : log_(log) {}
  bool push(std::span<const double> record) noexcept override {
    log_.append(record);  // reserved: no allocation; the width always matches (same layout)
    return true;
  }

 private:
  telemetry::TelemetryLog& log_;
};

// The reference of a run, its approach (from hal.sim.initial_position_rad) and its length.
struct Schedule {
  std::unique_ptr<traj::Reference> trajectory;
  std::unique_ptr<traj::ApproachThenTrack> approach;
  Eigen::VectorXd q0;
  double period_s = 0.0;
  double approach_s = 0.0;
  std::size_t approach_ticks = 0;  // the first ticks, in state moving
  std::size_t total_ticks = 0;
};

// Every refusal names what to change: the option (--duration) or the configuration's key.
Schedule make_schedule(const config::Config& config, std::optional<double> duration_s) {
  if (config.hal.type != config::HalType::kSim) {
    throw config::ConfigError(config.file, "hal.type", "an offline run needs the sim HAL");
  }
  const auto refuse = [&](const std::string& reason) -> void {
    if (duration_s) throw UsageError("--duration: " + reason);
    throw config::ConfigError(config.file, "run.duration_s", reason);
  };
  const double duration = duration_s.value_or(config.run.duration_s);
  if (!std::isfinite(duration) || !(duration > 0.0)) {
    refuse(fmt::format("{} is not a positive, finite number of seconds", duration));
  }
  const std::size_t n = config.dof();
  const auto size = static_cast<Eigen::Index>(n);
  const double dt = 1.0 / config.loop.rate_hz;
  Schedule s;
  try {
    s.trajectory = make_trajectory(config.trajectory, n, Eigen::VectorXd::Zero(size));
  } catch (const std::exception& e) {
    throw config::ConfigError(config.file, "trajectory", e.what());
  }
  try {
    s.period_s = metrics_period_s(config.trajectory, *s.trajectory);
  } catch (const std::exception& e) {
    throw config::ConfigError(config.file, "trajectory.period_s", e.what());
  }
  // The paper starts at q(0) = qd(0), q̇(0) = 0; a configured initial position gets the
  // daemon's approach move first, and telemetry then runs on the trajectory's own time.
  s.q0 = simulated_start_position(config);
  if (config.hal.sim.initial_position.size() > 0) {
    try {
      s.approach = std::make_unique<traj::ApproachThenTrack>(std::move(s.trajectory), s.q0,
                                                             config.trajectory.approach);
    } catch (const std::exception& e) {
      throw config::ConfigError(config.file, "hal.sim.initial_position_rad", e.what());
    }
    s.approach_s = s.approach->approach_duration_s();
  }
  // The whole log is held in memory: (2 + 6 n) doubles per tick.
  const double approach_ticks = std::ceil(s.approach_s / dt);
  const double ticks = std::round(duration / dt) + approach_ticks;
  const double record_bytes =
      static_cast<double>(telemetry::TickRecordLayout(n).width() * sizeof(double));
  if (ticks * record_bytes > static_cast<double>(kMaxOfflineLogBytes)) {
    refuse(
        fmt::format("{:g} s at {:g} Hz is {:g} ticks, whose telemetry ({:.0f} MiB) would not "
                    "fit the {} MiB an offline run may hold in memory (at most {:.0f} s)",
                    duration, config.loop.rate_hz, ticks, ticks * record_bytes / 1048576.0,
                    kMaxOfflineLogBytes >> 20,
                    static_cast<double>(kMaxOfflineLogBytes) / record_bytes * dt - s.approach_s));
  }
  s.total_ticks = static_cast<std::size_t>(ticks);
  s.approach_ticks = static_cast<std::size_t>(approach_ticks);
  // Eq. (24) is evaluated over the last period of the tracking rows (after the approach;
  // telemetry::compute_tracking_metrics): they must span it. Their samples are at
  // k dt − approach_s, k = approach_ticks … total_ticks − 1.
  const std::size_t tracking_ticks = s.total_ticks - s.approach_ticks;
  const double span = static_cast<double>(tracking_ticks > 0 ? tracking_ticks - 1 : 0) * dt;
  if (span < s.period_s - 1e-9 * std::max(1.0, span)) {
    refuse(
        fmt::format("{:g} s is shorter than one trajectory period ({:.6g} s; the tracking "
                    "spans {:.6g} s), over which eq. (24) is evaluated",
                    duration, s.period_s, span));
  }
  return s;
}

}  // namespace

void check_offline_run(const config::Config& config, std::optional<double> duration_s) {
  static_cast<void>(make_schedule(config, duration_s));
}

OfflineRunResult run_offline(const config::Config& config, control::ControlCase control_case,
                             std::optional<double> duration_s) {
  const std::size_t n = config.dof();
  const auto size = static_cast<Eigen::Index>(n);
  const double dt = 1.0 / config.loop.rate_hz;
  Schedule schedule = make_schedule(config, duration_s);
  const traj::Reference& reference = schedule.approach
                                         ? static_cast<const traj::Reference&>(*schedule.approach)
                                         : *schedule.trajectory;
  const double approach_s = schedule.approach_s;
  const std::size_t total_ticks = schedule.total_ticks;
  const double period = schedule.period_s;
  const Eigen::VectorXd& q0 = schedule.q0;

  sim::Plant plant(load_simulated_robot(config), config.hal.sim.plant);
  plant.reset(q0, Eigen::VectorXd::Zero(size));
  sim::SimulatedJointBus bus(std::move(plant), {dt, sim::TimeSource::kPlantTime});
  bus.start();

  control::CtraccOptions options = config.controller;
  options.control_case = control_case;
  control::Ctracc controller(config.nominal, options);
  safety::Guard guard(n, config.safety.guard);

  OfflineRunResult result{
      control_case,
      telemetry::TelemetryLog(n, fmt::format("sim case {}", control::to_string(control_case))),
      {},
      {},
      0,
      0.0,
      {}};
  result.log.reserve(total_ticks);
  MemorySink sink(result.log);
  ControlCycle cycle(bus, reference, controller, guard, &sink);

  const auto wall_start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < total_ticks; ++k) {
    CycleCommand command;
    command.reference_time_s = static_cast<double>(k) * dt;
    command.log_time_s = command.reference_time_s - approach_s;
    command.dt_s = dt;
    command.now_ns = bus.now_ns();
    command.tick = k;
    // The states the daemon would be in: the approach is a move; a latched fault's reaction is
    // not tracking (the telemetry's state column, which the metrics count by).
    command.state = guard.faulted()               ? DaemonState::kFaulted
                    : k < schedule.approach_ticks ? DaemonState::kMoving
                                                  : DaemonState::kTracking;
    cycle.run(command);
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  bus.stop();
  result.ticks = total_ticks;
  result.fault = guard.faulted() ? guard.fault() : safety::FaultRecord{};
  // A fault ends the tracking early: the metrics then cover what was tracked, however short.
  telemetry::TrackingMetricsOptions metrics_options;
  metrics_options.period_s = period;
  metrics_options.allow_short_window = guard.faulted();
  result.metrics = telemetry::compute_tracking_metrics(result.log, metrics_options);
  result.final_theta_norm =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(controller.rule_base_count()));
  for (std::size_t b = 0; b < controller.rule_base_count(); ++b) {
    Eigen::VectorXd theta(static_cast<Eigen::Index>(controller.rule_base(b).rule_count()));
    controller.rule_base(b).theta(theta);
    result.final_theta_norm[static_cast<Eigen::Index>(b)] = theta.norm();
  }
  return result;
}

}  // namespace ctracc::app
