#pragma once
// The loop's state as other threads see it (status, watchdog, enable planning): written by the
// loop thread every tick, read anywhere, without locks. A sequence lock over atomics: the
// writer makes the sequence odd, stores, makes it even; a reader retries until it saw the same
// even sequence before and after its loads. All fields are atomics (relaxed), so there is no
// data race; the fences order them against the sequence.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>

#include "ctracc/app/daemon_state_machine.hpp"
#include "ctracc/app/stream_channel.hpp"
#include "ctracc/safety/fault.hpp"

namespace ctracc::app {

/// A plain copy of the published values.
struct LoopView {
  DaemonState state = DaemonState::kDisabled;
  bool exit_pending = false;  ///< a stop is under way (the ramp, or the bounded fault reaction)
  std::uint64_t tick = 0;
  double loop_time_s = 0.0;
  Eigen::VectorXd q, dq, qd, tau, rho;
  safety::FaultRecord fault;  ///< cause kNone when no fault is latched
  StreamView stream;          ///< the setpoint stream (docs/STREAMING.md)
};

class LoopSnapshot {
 public:
  explicit LoopSnapshot(std::size_t dof);

  /// rt-safe (one writer: the loop thread).
  void publish(DaemonState state, bool exit_pending, std::uint64_t tick, double loop_time_s,
               const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& dq,
               const Eigen::Ref<const Eigen::VectorXd>& qd,
               const Eigen::Ref<const Eigen::VectorXd>& tau,
               const Eigen::Ref<const Eigen::VectorXd>& rho, const safety::FaultRecord& fault,
               const StreamView& stream = {}) noexcept;

  /// Any thread; allocates the view's vectors.
  LoopView read() const;

  /// Ticks published so far (the watchdog checks that it advances).
  std::uint64_t tick() const noexcept { return tick_.load(std::memory_order_acquire); }

 private:
  static constexpr std::size_t kVectors = 5;  // q, dq, qd, tau, rho
  std::size_t n_;
  std::atomic<std::uint64_t> sequence_{0};
  std::atomic<std::uint8_t> state_{0};
  std::atomic<bool> exit_pending_{false};
  std::atomic<std::uint64_t> tick_{0};
  std::atomic<double> loop_time_s_{0.0};
  std::atomic<std::uint8_t> fault_cause_{0};
  std::atomic<int> fault_joint_{-1};
  std::atomic<double> fault_value_{0.0}, fault_limit_{0.0}, fault_time_s_{0.0};
  std::atomic<std::uint32_t> fault_code_{0};
  std::atomic<std::uint64_t> fault_tick_{0};
  std::atomic<std::uint64_t> stream_session_{0}, stream_applied_{0};
  std::atomic<bool> stream_active_{false};
  std::atomic<std::uint8_t> stream_end_{0}, stream_end_state_{0}, stream_end_quantity_{0};
  std::atomic<int> stream_end_joint_{-1};
  std::atomic<double> stream_end_value_{0.0}, stream_end_limit_{0.0}, stream_end_t_s_{0.0};
  std::unique_ptr<std::atomic<double>[]> values_;  // kVectors x n
};

}  // namespace ctracc::app
