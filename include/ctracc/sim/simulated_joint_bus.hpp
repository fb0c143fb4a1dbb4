#pragma once
// The in-process simulated plant behind the hardware boundary (`hal: {type: sim}`): read()
// returns the encoder's view of the plant, write() holds the torque for one loop period and
// integrates the plant over it. The daemon cannot tell it from drives except by its timing.
// (It lives in `sim`, beside the plant it wraps, so that `hal` does not depend on the plant.)

#include <atomic>
#include <limits>

#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/sim/plant.hpp"

namespace ctracc::sim {

enum class TimeSource {
  kMonotonic,  ///< feedback stamped with CLOCK_MONOTONIC (the daemon)
  kPlantTime,  ///< stamped with the plant's simulated time (offline runs faster than real time)
};

struct SimulatedJointBusOptions {
  double period_s = 1e-3;  ///< the loop period: write() integrates the plant over it
  TimeSource time_source = TimeSource::kMonotonic;
  /// Fault injection: from this plant time on, feedback is no longer refreshed (the stamps go
  /// stale, as when a drive stops answering). Infinite = never.
  double feedback_stops_after_s = std::numeric_limits<double>::infinity();
  /// The drives have holding brakes: unpowered (request_power(false)) they hold every joint
  /// still, whatever the torque; without brakes an unpowered joint gets zero torque.
  bool brake = true;
};

class SimulatedJointBus final : public hal::JointBus {
 public:
  using Options = SimulatedJointBusOptions;

  SimulatedJointBus(Plant plant, Options options);

  std::size_t dof() const noexcept override { return plant_.dof(); }
  void start() override;
  hal::BusStatus read(hal::JointState& state) noexcept override;                         // rt-safe
  hal::BusStatus write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept override;  // rt-safe
  void stop() noexcept override;
  bool request_power(bool on) noexcept override;  // rt-safe
  hal::BusCounters counters() const noexcept override;
  /// The drives are powered (the brakes, where there are any, released).
  bool powered() const noexcept { return powered_; }

  /// The plant (for tests and offline tools; not for the controller).
  const Plant& plant() const noexcept { return plant_; }
  Plant& plant() noexcept { return plant_; }

  /// rt-safe: stops (true) or resumes (false) feedback, as feedback_stops_after_s does.
  void set_feedback_stopped(bool stopped) noexcept { feedback_stopped_.store(stopped); }

  /// The time stamp read() uses now (ns, per the time source).
  std::int64_t now_ns() const noexcept;

 private:
  Plant plant_;
  Options options_;
  bool started_ = false;
  bool powered_ = true;
  std::atomic<bool> feedback_stopped_{false};
  Eigen::VectorXd tau_applied_;
  Eigen::VectorXd q_measured_, dq_measured_;
  std::atomic<std::uint64_t> frames_sent_{0}, frames_received_{0}, send_errors_{0};
};

}  // namespace ctracc::sim
