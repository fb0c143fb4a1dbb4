#include "ctracc/app/control_cycle.hpp"

#include <algorithm>

namespace ctracc::app {

// The state column of the telemetry record holds a DaemonState by its number.
static_assert(kDaemonStateCount == telemetry::kRowStateNames.size());

ControlCycle::ControlCycle(hal::JointBus& bus, const traj::Reference& reference,
                           control::Ctracc& controller, safety::Guard& guard, RecordSink* sink)
    : bus_(bus),
      reference_(&reference),
      controller_(&controller),
      guard_(&guard),
      sink_(sink),
      layout_(bus.dof()),
      state_(bus.dof()) {
  const auto n = static_cast<Eigen::Index>(bus.dof());
  if (controller.dof() != bus.dof() || reference.dof() != bus.dof() || guard.dof() != bus.dof()) {
    throw std::invalid_argument(
        "control cycle: bus, reference, controller and guard disagree on the number of joints");
  }
  for (Eigen::VectorXd* v :
       {&qd_, &dqd_, &ddqd_, &tau_cmd_, &tau_out_, &zeros_, &gravity_, &tau_teach_})
    v->setZero(n);
  record_.assign(layout_.width(), 0.0);
}

CycleResult ControlCycle::run(const CycleCommand& command) noexcept {
  CycleResult result;
  result.read_status = bus_.read(state_);
  const bool teach = command.teach_weight > 0.0 && command.teach != nullptr;
  const bool law = command.torque_scale > 0.0 && !(teach && command.teach_weight >= 1.0);
  if (law) {
    reference_->sample(command.reference_time_s, qd_, dqd_, ddqd_);
    result.control_status =
        controller_->update(state_.q, state_.dq, qd_, dqd_, ddqd_, command.dt_s, tau_cmd_);
    if (command.torque_scale < 1.0) tau_cmd_ *= command.torque_scale;
  }
  if (teach) {
    controller_->nominal_gravity(state_.q, gravity_);
    control::teach_torque(*command.teach, state_.q, state_.dq, gravity_, tau_teach_);
    const double w = std::min(command.teach_weight, 1.0);
    if (law) {
      tau_cmd_ = (1.0 - w) * tau_cmd_ + w * tau_teach_;
    } else {
      tau_cmd_ = tau_teach_;
    }
    qd_ = state_.q;
    dqd_ = state_.dq;
    ddqd_.setZero();
  } else if (!law) {
    qd_ = state_.q;
    dqd_ = state_.dq;
    ddqd_.setZero();
    tau_cmd_.setZero();
  }

  safety::GuardInput in;
  in.state = &state_;
  in.bus_status = result.read_status;
  in.qd = &qd_;
  in.tau = &tau_cmd_;
  // kInvalidTimeStep only skips the adaptation; τ is still valid.
  in.controller_ok = result.control_status == control::Ctracc::Status::kOk ||
                     result.control_status == control::Ctracc::Status::kInvalidTimeStep;
  in.controller_status = static_cast<std::uint32_t>(result.control_status);
  in.overrun = command.overrun;
  in.now_ns = command.now_ns;
  in.tick = command.tick;
  in.time_s = command.reference_time_s;
  const Eigen::VectorXd& rho = law ? controller_->rho() : zeros_;
  const auto state = static_cast<std::size_t>(command.state);
  in.dqd = &dqd_;
  in.rho = &rho;
  in.state_code = static_cast<double>(state);
  in.log_time_s = command.log_time_s;
  result.guard_ok = guard_->filter(in, tau_out_);

  result.write_status = bus_.write(tau_out_);

  if (sink_ != nullptr) {
    layout_.pack(record_, command.log_time_s, qd_, state_.q, dqd_, state_.dq, tau_out_, rho, state);
    result.record_pushed = sink_->push(record_);
  }
  return result;
}

}  // namespace ctracc::app
