#include "ctracc/sim/simulated_joint_bus.hpp"

#include <cmath>

#include "ctracc/hal/can/monotonic_clock.hpp"

namespace ctracc::sim {

SimulatedJointBus::SimulatedJointBus(Plant plant, Options options)
    : plant_(std::move(plant)), options_(options) {
  if (!(options_.period_s > 0.0)) throw hal::HalError("sim bus: period_s must be positive");
  const auto n = static_cast<Eigen::Index>(plant_.dof());
  tau_applied_ = Eigen::VectorXd::Zero(n);
  q_measured_ = Eigen::VectorXd::Zero(n);
  dq_measured_ = Eigen::VectorXd::Zero(n);
}

void SimulatedJointBus::start() {
  started_ = true;
}

std::int64_t SimulatedJointBus::now_ns() const noexcept {
  if (options_.time_source == TimeSource::kPlantTime) {
    return static_cast<std::int64_t>(std::llround(plant_.time() * 1e9)) + 1;  // 0 means "never"
  }
  return hal::can::monotonic_ns();
}

hal::BusStatus SimulatedJointBus::read(hal::JointState& state) noexcept {
  if (!started_) return hal::BusStatus::kNotStarted;
  if (feedback_stopped_.load(std::memory_order_relaxed) ||
      plant_.time() >= options_.feedback_stops_after_s) {
    return hal::BusStatus::kPartialFeedback;  // nothing refreshed: the stamps age
  }
  plant_.measure(q_measured_, dq_measured_);
  const std::int64_t stamp = now_ns();
  for (std::size_t j = 0; j < plant_.dof(); ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    state.q[i] = q_measured_[i];
    state.dq[i] = dq_measured_[i];
    state.tau[i] = tau_applied_[i];
    state.stamp_ns[j] = stamp;
  }
  frames_received_.fetch_add(plant_.dof(), std::memory_order_relaxed);
  return hal::BusStatus::kOk;
}

hal::BusStatus SimulatedJointBus::write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept {
  if (!started_) return hal::BusStatus::kNotStarted;
  frames_sent_.fetch_add(plant_.dof(), std::memory_order_relaxed);
  if (!powered_) {
    // Unpowered drives ignore the command. Closed brakes hold the joints where they are (the
    // plant's time goes on); without brakes the joints move freely under zero torque.
    tau_applied_.setZero();
    if (options_.brake) {
      const double t = plant_.time() + options_.period_s;
      plant_.reset(plant_.q(), tau_applied_ /* zero: at rest */, t);
      return hal::BusStatus::kOk;
    }
  } else {
    tau_applied_ = tau;
  }
  if (!plant_.step(tau_applied_, options_.period_s)) {
    send_errors_.fetch_add(1, std::memory_order_relaxed);
    return hal::BusStatus::kBusError;
  }
  return hal::BusStatus::kOk;
}

bool SimulatedJointBus::request_power(bool on) noexcept {
  powered_ = on;
  return true;
}

void SimulatedJointBus::stop() noexcept {
  tau_applied_.setZero();
  started_ = false;
}

hal::BusCounters SimulatedJointBus::counters() const noexcept {
  hal::BusCounters c;
  c.frames_sent = frames_sent_.load(std::memory_order_relaxed);
  c.frames_received = frames_received_.load(std::memory_order_relaxed);
  c.send_errors = send_errors_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace ctracc::sim
