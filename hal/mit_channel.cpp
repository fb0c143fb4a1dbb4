#include "mit_channel.hpp"

#include <cstdio>
#include <limits>

#include "bus_text.hpp"
#include "ctracc/hal/joint_bus.hpp"

namespace ctracc::hal {

namespace mit = protocol::mit;
using protocol::DecodeStatus;

MitChannel::MitChannel(const JointPlan& plan, const SocketCanBusOptions& bus)
    : plan_(plan), bus_(bus) {}

void MitChannel::special(ChannelLink& link, mit::Special s, const char* what) {
  const std::string& at = plan_.where;
  fresh_ = false;
  link.send(mit::encode_special(plan_.options.node_id, s), at + ": " + what);
  if (!link.wait_until([this] { return fresh_; }, bus_.response_timeout_s)) {
    throw HalError(at + ": no reply to " + what + " within " +
                   detail::seconds_text(bus_.response_timeout_s));
  }
}

void MitChannel::start(ChannelLink& link) {
  scaling_ = protocol::JointScaling(plan_.options.units, 0.0);
  unwrap_.reset();
  last_ = {};
  last_.tau = std::numeric_limits<double>::quiet_NaN();  // until the first reply
  special(link, mit::Special::kEnterMotorMode, "enter motor mode");
  if (plan_.options.mit.set_zero_on_start) {
    special(link, mit::Special::kSetZero, "set zero");
    unwrap_.reset();
  }
}

FrameUse MitChannel::on_frame(const DispatchEntry& entry, const can::CanFrame& f,
                              std::int64_t stamp, bool started) noexcept {
  (void)started;
  if (entry.kind != FrameKind::kMitReply) return FrameUse::kMalformed;
  mit::Reply r;
  if (mit::decode_reply(f, plan_.options.mit.master_id, plan_.options.mit.ranges, r) !=
      DecodeStatus::kOk) {
    return FrameUse::kMalformed;
  }
  const FrameUse use = fresh_ ? FrameUse::kLate : FrameUse::kUsed;
  mit_q_ = unwrap_.update(r.position_code, plan_.options.mit.ranges);
  mit_dq_ = r.velocity_rad_s;
  mit_tau_ = r.torque_Nm;
  fresh_ = true;
  reply_stamp_ns_ = stamp;
  return use;
}

ChannelSample MitChannel::sample(std::int64_t now) noexcept {
  (void)now;  // an actuator out of motor mode or silent shows as stale feedback
  if (fresh_) {
    last_.q = scaling_.mit_position_rad(mit_q_);
    last_.dq = scaling_.mit_velocity_rad_s(mit_dq_);
    last_.tau = scaling_.mit_torque_Nm(mit_tau_);
    last_.stamp_ns = reply_stamp_ns_;
  }
  ChannelSample s = last_;
  s.fresh = fresh_;
  s.fault = 0;
  fresh_ = false;
  return s;
}

std::size_t MitChannel::encode_command(double tau, can::CanFrame* out) noexcept {
  mit::Command c;  // kp = kd = 0: the torque is the controller's
  c.torque_Nm = scaling_.mit_actuator_torque_Nm(tau);
  out[0] = mit::encode_command(plan_.options.node_id, c, plan_.options.mit.ranges);
  return 1;
}

std::size_t MitChannel::encode_shutdown(can::CanFrame* out) noexcept {
  out[0] = mit::encode_command(plan_.options.node_id, mit::Command{}, plan_.options.mit.ranges);
  out[1] = mit::encode_special(plan_.options.node_id, mit::Special::kExitMotorMode);
  return 2;
}

std::string MitChannel::describe() const {
  return plan_.where + ": mit, replies to " + detail::hex(plan_.options.mit.master_id, 3);
}

}  // namespace ctracc::hal
