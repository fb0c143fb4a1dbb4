#include "ctracc/safety/guard.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ctracc::safety {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void check_size(const Eigen::VectorXd& v, std::size_t n, const char* name) {
  if (static_cast<std::size_t>(v.size()) != n) {
    throw SafetyOptionsError(
        fmt::format("safety: {} has {} entries for {} joints", name, v.size(), n));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isnan(v[i])) throw SafetyOptionsError(fmt::format("safety: {}[{}] is NaN", name, i));
  }
}

}  // namespace

GuardOptions permissive_guard_options(std::size_t dof, double effort_limit_Nm) {
  const auto n = static_cast<Eigen::Index>(dof);
  GuardOptions o;
  o.effort_limit_Nm = Eigen::VectorXd::Constant(n, effort_limit_Nm);
  o.position_lower_rad = Eigen::VectorXd::Constant(n, -kInf);
  o.position_upper_rad = Eigen::VectorXd::Constant(n, kInf);
  o.velocity_limit_rad_s = Eigen::VectorXd::Constant(n, kInf);
  o.tracking_error_limit_rad = Eigen::VectorXd::Constant(n, kInf);
  o.damping_Nms = Eigen::VectorXd::Zero(n);
  return o;
}

Guard::Guard(std::size_t dof, Options options) : n_(dof), options_(std::move(options)) {
  check_size(options_.effort_limit_Nm, n_, "effort_limit_Nm");
  check_size(options_.position_lower_rad, n_, "position_lower_rad");
  check_size(options_.position_upper_rad, n_, "position_upper_rad");
  check_size(options_.velocity_limit_rad_s, n_, "velocity_limit_rad_s");
  check_size(options_.tracking_error_limit_rad, n_, "tracking_error_limit_rad");
  check_size(options_.damping_Nms, n_, "damping_Nms");
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    if (!(options_.effort_limit_Nm[i] > 0.0)) {
      throw SafetyOptionsError(
          fmt::format("safety: effort limit of joint {} must be positive", j + 1));
    }
    if (options_.position_lower_rad[i] > options_.position_upper_rad[i]) {
      throw SafetyOptionsError(
          fmt::format("safety: position limits of joint {} are inverted", j + 1));
    }
    if (options_.damping_Nms[i] < 0.0) {
      throw SafetyOptionsError(
          fmt::format("safety: damping of joint {} must not be negative", j + 1));
    }
  }
  if (options_.stale_feedback_ticks < 1 || options_.overrun_streak_limit < 1 ||
      options_.bus_error_streak_limit < 1) {
    throw SafetyOptionsError("safety: staleness and streak limits must be at least 1 tick");
  }
  if (!(options_.period_s > 0.0)) throw SafetyOptionsError("safety: period_s must be positive");
  stale_after_ns_ = static_cast<std::int64_t>(
      std::llround(options_.stale_feedback_ticks * options_.period_s * 1e9));
  saturations_.assign(n_, 0);
  const std::size_t width = postmortem_record_width();
  ring_.assign(options_.postmortem_ticks * width, 0.0);
  frozen_.assign(options_.postmortem_ticks * width, 0.0);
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
  const hal::JointState& s = *in.state;
  const Eigen::VectorXd& qd = *in.qd;
  const Eigen::VectorXd& tau = *in.tau;
  const bool was_faulted = faulted();

  overrun_streak_ = in.overrun ? overrun_streak_ + 1 : 0;
  bus_error_streak_ = in.bus_status == hal::BusStatus::kBusError ? bus_error_streak_ + 1 : 0;

  // Checks in order of severity: the first one that fires names the fault.
  for (std::size_t j = 0; j < n_; ++j) {
    if (s.drive_fault[j] != 0)
      latch(FaultCause::kDriveFault, static_cast<int>(j), 0, 0, s.drive_fault[j], in);
  }
  if (bus_error_streak_ >= options_.bus_error_streak_limit) {
    latch(FaultCause::kBusError, -1, bus_error_streak_, options_.bus_error_streak_limit,
          static_cast<std::uint32_t>(in.bus_status), in);
  }
  for (std::size_t j = 0; j < n_; ++j) {
    const std::int64_t stamp = std::max(s.stamp_ns[j], staleness_origin_ns_);
    const std::int64_t age_ns =
        s.stamp_ns[j] == 0 ? std::numeric_limits<std::int64_t>::max() : in.now_ns - stamp;
    if (age_ns > stale_after_ns_) {
      const double age_ticks =
          s.stamp_ns[j] == 0 ? kInf : static_cast<double>(age_ns) / (options_.period_s * 1e9);
      latch(FaultCause::kStaleFeedback, static_cast<int>(j), age_ticks,
            options_.stale_feedback_ticks, 0, in);
    }
  }
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const int joint = static_cast<int>(j);
    if (!std::isfinite(s.q[i]) || !std::isfinite(s.dq[i]) || !std::isfinite(qd[i])) {
      latch(FaultCause::kNonFinite, joint, !std::isfinite(s.q[i]) ? s.q[i] : s.dq[i], 0, 0, in);
      continue;
    }
    if (s.q[i] < options_.position_lower_rad[i]) {
      latch(FaultCause::kPositionLimit, joint, s.q[i], options_.position_lower_rad[i], 0, in);
    } else if (s.q[i] > options_.position_upper_rad[i]) {
      latch(FaultCause::kPositionLimit, joint, s.q[i], options_.position_upper_rad[i], 0, in);
    }
    if (std::abs(s.dq[i]) > options_.velocity_limit_rad_s[i]) {
      latch(FaultCause::kVelocityLimit, joint, s.dq[i], options_.velocity_limit_rad_s[i], 0, in);
    }
    if (std::abs(qd[i] - s.q[i]) > options_.tracking_error_limit_rad[i]) {
      latch(FaultCause::kTrackingError, joint, qd[i] - s.q[i], options_.tracking_error_limit_rad[i],
            0, in);
    }
  }
  if (!in.controller_ok) latch(FaultCause::kControllerError, -1, 0, 0, in.controller_status, in);
  for (std::size_t j = 0; j < n_; ++j) {
    if (!std::isfinite(tau[static_cast<Eigen::Index>(j)])) {
      latch(FaultCause::kNonFinite, static_cast<int>(j), tau[static_cast<Eigen::Index>(j)], 0, 0,
            in);
    }
  }
  if (overrun_streak_ >= options_.overrun_streak_limit) {
    latch(FaultCause::kOverrunStreak, -1, overrun_streak_, options_.overrun_streak_limit, 0, in);
  }

  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double limit = options_.effort_limit_Nm[i];
    double command = 0.0;
    if (!faulted()) {
      command = tau[i];
    } else if (options_.reaction == FaultReaction::kDamping && std::isfinite(s.dq[i])) {
      command = -options_.damping_Nms[i] * s.dq[i];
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
  if (options_.postmortem_ticks == 0) return;
  const std::size_t width = postmortem_record_width();
  double* r = ring_.data() + ring_next_ * width;
  r[0] = in.time_s;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    double* p = r + 1 + kPostmortemPerJoint * j;
    p[0] = in.state->q[i];
    p[1] = in.state->dq[i];
    p[2] = (*in.qd)[i];
    p[3] = (*in.tau)[i];
    p[4] = tau_out[i];
  }
  ring_next_ = (ring_next_ + 1) % options_.postmortem_ticks;
  ring_count_ = std::min(ring_count_ + 1, options_.postmortem_ticks);
}

void Guard::freeze_postmortem() noexcept {
  const std::size_t width = postmortem_record_width();
  const std::size_t cap = options_.postmortem_ticks;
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
