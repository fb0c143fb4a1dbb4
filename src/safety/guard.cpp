#include "ctracc/safety/guard.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ctracc::safety {

Guard::Guard(std::size_t dof, Options options)
    : n_(dof),
      own_limits_(std::make_unique<const GuardLimits>(dof, std::move(options))),
      limits_(own_limits_.get()),
      postmortem_ticks_(own_limits_->options().postmortem_ticks) {
  saturations_.assign(n_, 0);
  const std::size_t width = postmortem_record_width();
  ring_.assign(postmortem_ticks_ * width, 0.0);
  frozen_.assign(postmortem_ticks_ * width, 0.0);
}

bool Guard::set_limits(const GuardLimits& limits) noexcept {
  if (limits.dof() != n_) return false;
  limits_ = &limits;
  return true;
}

void Guard::latch(FaultCause cause, int joint, double value, double limit, std::uint32_t code,
                  const GuardInput& in) noexcept {
  ++fault_counts_[static_cast<std::size_t>(cause)];
  if (faulted()) return;
  fault_ = FaultRecord{cause, joint, value, limit, code, in.tick, in.time_s};
}

void Guard::emergency_stop(std::uint64_t tick, double time_s) noexcept {
  GuardInput in;
  in.tick = tick;
  in.time_s = time_s;
  const bool was_faulted = faulted();
  latch(FaultCause::kEmergencyStop, -1, 0.0, 0.0, 0, in);
  if (!was_faulted) freeze_postmortem();
}

void Guard::reset() noexcept {
  fault_ = FaultRecord{};
  overrun_streak_ = 0;
  bus_error_streak_ = 0;
}

bool Guard::filter(const GuardInput& in, Eigen::Ref<Eigen::VectorXd> tau_out) noexcept {
  const common::JointState& s = *in.state;
  const Eigen::VectorXd& qd = *in.qd;
  const Eigen::VectorXd& tau = *in.tau;
  const bool was_faulted = faulted();
  const Options& o = limits_->options();
  const std::int64_t stale_after_ns = limits_->stale_after_ns();

  overrun_streak_ = in.overrun ? overrun_streak_ + 1 : 0;
  bus_error_streak_ = in.bus_status == common::BusStatus::kBusError ? bus_error_streak_ + 1 : 0;

  // Checks in order of severity: the first one that fires names the fault.
  for (std::size_t j = 0; j < n_; ++j) {
    if (s.drive_fault[j] != 0)
      latch(FaultCause::kDriveFault, static_cast<int>(j), 0, 0, s.drive_fault[j], in);
  }
  if (bus_error_streak_ >= o.bus_error_streak_limit) {
    latch(FaultCause::kBusError, -1, bus_error_streak_, o.bus_error_streak_limit,
          static_cast<std::uint32_t>(in.bus_status), in);
  }
  for (std::size_t j = 0; j < n_; ++j) {
    const std::int64_t stamp = std::max(s.stamp_ns[j], staleness_origin_ns_);
    const std::int64_t age_ns =
        s.stamp_ns[j] == 0 ? std::numeric_limits<std::int64_t>::max() : in.now_ns - stamp;
    if (age_ns > stale_after_ns) {
      const double age_ticks = s.stamp_ns[j] == 0
                                   ? std::numeric_limits<double>::infinity()
                                   : static_cast<double>(age_ns) / (o.period_s * 1e9);
      latch(FaultCause::kStaleFeedback, static_cast<int>(j), age_ticks, o.stale_feedback_ticks, 0,
            in);
    }
  }
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const int joint = static_cast<int>(j);
    if (!std::isfinite(s.q[i]) || !std::isfinite(s.dq[i]) || !std::isfinite(qd[i])) {
      latch(FaultCause::kNonFinite, joint, !std::isfinite(s.q[i]) ? s.q[i] : s.dq[i], 0, 0, in);
      continue;
    }
    if (s.q[i] < o.position_lower_rad[i]) {
      latch(FaultCause::kPositionLimit, joint, s.q[i], o.position_lower_rad[i], 0, in);
    } else if (s.q[i] > o.position_upper_rad[i]) {
      latch(FaultCause::kPositionLimit, joint, s.q[i], o.position_upper_rad[i], 0, in);
    }
    if (std::abs(s.dq[i]) > o.velocity_limit_rad_s[i]) {
      latch(FaultCause::kVelocityLimit, joint, s.dq[i], o.velocity_limit_rad_s[i], 0, in);
    }
    if (std::abs(qd[i] - s.q[i]) > o.tracking_error_limit_rad[i]) {
      latch(FaultCause::kTrackingError, joint, qd[i] - s.q[i], o.tracking_error_limit_rad[i], 0,
            in);
    }
  }
  if (!in.controller_ok) latch(FaultCause::kControllerError, -1, 0, 0, in.controller_status, in);
  for (std::size_t j = 0; j < n_; ++j) {
    if (!std::isfinite(tau[static_cast<Eigen::Index>(j)])) {
      latch(FaultCause::kNonFinite, static_cast<int>(j), tau[static_cast<Eigen::Index>(j)], 0, 0,
            in);
    }
  }
  if (overrun_streak_ >= o.overrun_streak_limit) {
    latch(FaultCause::kOverrunStreak, -1, overrun_streak_, o.overrun_streak_limit, 0, in);
  }

  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double limit = o.effort_limit_Nm[i];
    double command = 0.0;
    if (!faulted()) {
      command = tau[i];
    } else if (o.reaction == FaultReaction::kDamping && std::isfinite(s.dq[i])) {
      command = -o.damping_Nms[i] * s.dq[i];
    }
    if (std::abs(command) > limit) {
      command = std::copysign(limit, command);
      if (!faulted()) ++saturations_[j];
    }
    tau_out[i] = command;
  }
  record(in, tau_out);
  if (!was_faulted && faulted()) freeze_postmortem();
  return !faulted();
}

void Guard::record(const GuardInput& in,
                   const Eigen::Ref<const Eigen::VectorXd>& tau_out) noexcept {
  if (postmortem_ticks_ == 0) return;
  const std::size_t width = postmortem_record_width();
  double* r = ring_.data() + ring_next_ * width;
  r[0] = std::isnan(in.log_time_s) ? in.time_s : in.log_time_s;
  double* const requested = r + 2 + kPostmortemPerJoint * n_;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    double* p = r + 1 + kPostmortemPerJoint * j;
    p[0] = (*in.qd)[i];
    p[1] = in.state->q[i];
    p[2] = in.dqd != nullptr ? (*in.dqd)[i] : 0.0;
    p[3] = in.state->dq[i];
    p[4] = tau_out[i];
    p[5] = in.rho != nullptr ? (*in.rho)[i] : 0.0;
    requested[j] = (*in.tau)[i];
  }
  r[1 + kPostmortemPerJoint * n_] = in.state_code;
  ring_next_ = (ring_next_ + 1) % postmortem_ticks_;
  ring_count_ = std::min(ring_count_ + 1, postmortem_ticks_);
}

void Guard::freeze_postmortem() noexcept {
  const std::size_t width = postmortem_record_width();
  const std::size_t cap = postmortem_ticks_;
  // Oldest first: the ring's oldest record is at ring_next_ once it has wrapped.
  const std::size_t start = ring_count_ < cap ? 0 : ring_next_;
  for (std::size_t k = 0; k < ring_count_; ++k) {
    const std::size_t src = (start + k) % cap;
    std::copy_n(ring_.data() + src * width, width, frozen_.data() + k * width);
  }
  frozen_count_ = ring_count_;
  frozen_fault_ = fault_;
}

std::span<const double> Guard::postmortem_record(std::size_t i) const noexcept {
  const std::size_t width = postmortem_record_width();
  return {frozen_.data() + i * width, width};
}

}  // namespace ctracc::safety
