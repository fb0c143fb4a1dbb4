#include "ctracc/app/loop_snapshot.hpp"

namespace ctracc::app {

LoopSnapshot::LoopSnapshot(std::size_t dof)
    : n_(dof), values_(std::make_unique<std::atomic<double>[]>(kVectors * dof)) {
  for (std::size_t i = 0; i < kVectors * n_; ++i) values_[i].store(0.0, std::memory_order_relaxed);
}

void LoopSnapshot::publish(DaemonState state, bool exit_pending, std::uint64_t tick,
                           double loop_time_s, const Eigen::Ref<const Eigen::VectorXd>& q,
                           const Eigen::Ref<const Eigen::VectorXd>& dq,
                           const Eigen::Ref<const Eigen::VectorXd>& qd,
                           const Eigen::Ref<const Eigen::VectorXd>& tau,
                           const Eigen::Ref<const Eigen::VectorXd>& rho,
                           const safety::FaultRecord& fault, const StreamView& stream) noexcept {
  const std::uint64_t s = sequence_.load(std::memory_order_relaxed);
  sequence_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);  // the odd sequence before the stores
  state_.store(static_cast<std::uint8_t>(state), std::memory_order_relaxed);
  exit_pending_.store(exit_pending, std::memory_order_relaxed);
  loop_time_s_.store(loop_time_s, std::memory_order_relaxed);
  fault_cause_.store(static_cast<std::uint8_t>(fault.cause), std::memory_order_relaxed);
  fault_joint_.store(fault.joint, std::memory_order_relaxed);
  fault_value_.store(fault.value, std::memory_order_relaxed);
  fault_limit_.store(fault.limit, std::memory_order_relaxed);
  fault_time_s_.store(fault.time_s, std::memory_order_relaxed);
  fault_code_.store(fault.code, std::memory_order_relaxed);
  fault_tick_.store(fault.tick, std::memory_order_relaxed);
  stream_session_.store(stream.session, std::memory_order_relaxed);
  stream_applied_.store(stream.applied_sequence, std::memory_order_relaxed);
  stream_active_.store(stream.active, std::memory_order_relaxed);
  stream_end_.store(static_cast<std::uint8_t>(stream.end), std::memory_order_relaxed);
  stream_end_state_.store(stream.end_state, std::memory_order_relaxed);
  stream_end_quantity_.store(stream.end_quantity, std::memory_order_relaxed);
  stream_end_joint_.store(stream.end_joint, std::memory_order_relaxed);
  stream_end_value_.store(stream.end_value, std::memory_order_relaxed);
  stream_end_limit_.store(stream.end_limit, std::memory_order_relaxed);
  stream_end_t_s_.store(stream.end_t_s, std::memory_order_relaxed);
  const Eigen::Ref<const Eigen::VectorXd>* vectors[kVectors] = {&q, &dq, &qd, &tau, &rho};
  for (std::size_t v = 0; v < kVectors; ++v) {
    for (std::size_t j = 0; j < n_; ++j) {
      values_[v * n_ + j].store((*vectors[v])[static_cast<Eigen::Index>(j)],
                                std::memory_order_relaxed);
    }
  }
  tick_.store(tick, std::memory_order_release);
  sequence_.store(s + 2, std::memory_order_release);  // the stores before the even sequence
}

LoopView LoopSnapshot::read() const {
  LoopView view;
  const auto n = static_cast<Eigen::Index>(n_);
  Eigen::VectorXd* vectors[kVectors] = {&view.q, &view.dq, &view.qd, &view.tau, &view.rho};
  for (Eigen::VectorXd* v : vectors) v->resize(n);
  for (;;) {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if (before & 1U) continue;
    view.state = static_cast<DaemonState>(state_.load(std::memory_order_relaxed));
    view.exit_pending = exit_pending_.load(std::memory_order_relaxed);
    view.tick = tick_.load(std::memory_order_relaxed);
    view.loop_time_s = loop_time_s_.load(std::memory_order_relaxed);
    view.fault.cause =
        static_cast<safety::FaultCause>(fault_cause_.load(std::memory_order_relaxed));
    view.fault.joint = fault_joint_.load(std::memory_order_relaxed);
    view.fault.value = fault_value_.load(std::memory_order_relaxed);
    view.fault.limit = fault_limit_.load(std::memory_order_relaxed);
    view.fault.time_s = fault_time_s_.load(std::memory_order_relaxed);
    view.fault.code = fault_code_.load(std::memory_order_relaxed);
    view.fault.tick = fault_tick_.load(std::memory_order_relaxed);
    view.stream.session = stream_session_.load(std::memory_order_relaxed);
    view.stream.applied_sequence = stream_applied_.load(std::memory_order_relaxed);
    view.stream.active = stream_active_.load(std::memory_order_relaxed);
    view.stream.end = static_cast<StreamEnd>(stream_end_.load(std::memory_order_relaxed));
    view.stream.end_state = stream_end_state_.load(std::memory_order_relaxed);
    view.stream.end_quantity = stream_end_quantity_.load(std::memory_order_relaxed);
    view.stream.end_joint = stream_end_joint_.load(std::memory_order_relaxed);
    view.stream.end_value = stream_end_value_.load(std::memory_order_relaxed);
    view.stream.end_limit = stream_end_limit_.load(std::memory_order_relaxed);
    view.stream.end_t_s = stream_end_t_s_.load(std::memory_order_relaxed);
    for (std::size_t v = 0; v < kVectors; ++v) {
      for (std::size_t j = 0; j < n_; ++j) {
        (*vectors[v])[static_cast<Eigen::Index>(j)] =
            values_[v * n_ + j].load(std::memory_order_relaxed);
      }
    }
    std::atomic_thread_fence(std::memory_order_acquire);  // the loads before the second read
    if (sequence_.load(std::memory_order_relaxed) == before) return view;
  }
}

}  // namespace ctracc::app
