#include "ctracc/app/offline_run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "ctracc/app/control_cycle.hpp"
#include "ctracc/app/reference_factory.hpp"
#include "ctracc/app/simulated_robot.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/safety/guard.hpp"
#include "ctracc/sim/simulated_joint_bus.hpp"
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

}  // namespace

OfflineRunResult run_offline(const config::Config& config, control::ControlCase control_case,
                             std::optional<double> duration_s) {
  if (config.hal.type != config::HalType::kSim) {
    throw std::runtime_error(config.file + ": hal.type: an offline run needs the sim HAL");
  }
  const std::size_t n = config.dof();
  const auto size = static_cast<Eigen::Index>(n);
  const double duration = duration_s.value_or(config.run.duration_s);
  const double dt = 1.0 / config.loop.rate_hz;
  const auto ticks = static_cast<std::size_t>(std::llround(duration / dt));

  std::unique_ptr<traj::Reference> trajectory =
      make_trajectory(config.trajectory, n, Eigen::VectorXd::Zero(size));
  Eigen::VectorXd qd0(size), dqd0(size), ddqd0(size);
  trajectory->sample(0.0, qd0, dqd0, ddqd0);
  const double period = metrics_period_s(config.trajectory, *trajectory);

  // The paper starts at q(0) = qd(0), q̇(0) = 0; a configured initial position gets the
  // daemon's approach move first, and telemetry then runs on the trajectory's own time.
  const Eigen::VectorXd q0 = simulated_start_position(config);
  std::unique_ptr<traj::ApproachThenTrack> approach;
  if (config.hal.sim.initial_position.size() > 0) {
    approach = std::make_unique<traj::ApproachThenTrack>(std::move(trajectory), q0,
                                                         config.trajectory.approach);
  }
  const traj::Reference& reference =
      approach ? static_cast<const traj::Reference&>(*approach) : *trajectory;
  const double approach_s = approach ? approach->approach_duration_s() : 0.0;
  const auto total_ticks = ticks + static_cast<std::size_t>(std::ceil(approach_s / dt));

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
    cycle.run(command);
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  bus.stop();
  result.ticks = total_ticks;
  result.fault = guard.faulted() ? guard.fault() : safety::FaultRecord{};
  result.metrics = telemetry::compute_tracking_metrics(result.log, {period});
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
