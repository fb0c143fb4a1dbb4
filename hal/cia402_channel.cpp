#include "cia402_channel.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bus_text.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/hal/protocol/cia402_objects.hpp"
#include "ctracc/hal/protocol/cia402_state.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/hal/protocol/nmt.hpp"

namespace ctracc::hal {

namespace canopen = protocol::canopen;
namespace cia402 = protocol::cia402;
using detail::hex;
using detail::seconds_text;
using detail::to_ns;
using protocol::DecodeStatus;

namespace {

std::string object_name(std::uint16_t index, std::uint8_t sub) {
  return hex(index, 4) + ":" + hex(sub, 2).substr(0, 2);
}

// CiA 301 1016h/1017h times are 16-bit milliseconds.
std::uint16_t heartbeat_ms(double s) {
  const long ms = std::lround(s * 1000.0);
  return static_cast<std::uint16_t>(std::clamp<long>(ms, 1, 65535));
}

// Where "disable operation" (transition 5) leads, or the state a drive is in until it has
// done it (605Ch = 1 slows down in Operation enabled first).
bool leaves_operation(cia402::State s) noexcept {
  return s == cia402::State::kSwitchedOn || s == cia402::State::kOperationEnabled;
}

// One step of the power state machine toward Operation enabled (powered) or toward Switched on
// (unpowered: the drive is configured and ready, the power stage off, the brake closed).
std::uint16_t controlword_toward(cia402::State s, std::uint16_t previous, bool allow_fault_reset,
                                 bool powered) noexcept {
  if (!powered) {
    if (s == cia402::State::kSwitchedOn || s == cia402::State::kOperationEnabled)
      return cia402::cw::kDisableOperation;                                  // 5 (or stay)
    if (s == cia402::State::kReadyToSwitchOn) return cia402::cw::kSwitchOn;  // 3, not on to 4
  }
  return cia402::next_controlword(s, previous, allow_fault_reset);
}

}  // namespace

Cia402Channel::Cia402Channel(const JointPlan& plan, const SocketCanBusOptions& bus)
    : plan_(plan),
      bus_(bus),
      heartbeat_timeout_ns_(to_ns(plan.heartbeat_timeout_s)),
      controlword_(cia402::cw::kDisableVoltage) {}

std::string DriveIdentity::describe() const {
  std::string s;
  const auto add = [&](const char* label, bool has, std::uint32_t v, bool as_hex) {
    if (!has) return;
    if (!s.empty()) s += ", ";
    s += std::string(label) + " " + (as_hex ? hex(v, 8) : std::to_string(v));
  };
  add("vendor", has_vendor, vendor_id, true);
  add("product", has_product, product_code, false);
  add("revision", has_revision, revision, false);
  add("serial", has_serial, serial, false);
  std::string names;
  const auto name = [&](const char* label, const std::string& v) {
    if (v.empty()) return;
    if (!names.empty()) names += ", ";
    names += std::string(label) + "'" + v + "'";
  };
  name("", device_name);
  name("hardware ", hardware_version);
  name("software ", software_version);
  if (!names.empty()) s += (s.empty() ? "" : "; ") + names;
  return s.empty() ? "no identity objects" : s;
}

void Cia402Channel::run_transfer(ChannelLink& link, canopen::SdoClientTransfer& t,
                                 const std::string& context) {
  const std::uint8_t node = plan_.options.node_id;
  // Armed before the send: an in-process peer may answer inside it.
  const auto send = [&](const canopen::SdoMessage& m) {
    sdo_pending_ = true;
    sdo_done_ = false;
    link.send(canopen::encode_sdo_request(node, m), context);
  };
  const auto send_abort = [&](const canopen::SdoMessage& m) noexcept {
    try {
      link.send(canopen::encode_sdo_request(node, m), context);
    } catch (const HalError&) {
      // The transfer has failed anyway; the failure is what gets reported.
    }
  };
  send(t.request());
  for (;;) {
    const bool answered = link.wait_until([this] { return sdo_done_; }, bus_.response_timeout_s);
    sdo_pending_ = false;
    if (!answered) {
      send_abort(t.timeout_abort());  // CiA 301: the client ends the transfer with 05040000h
      throw HalError(context + ": no answer within " + seconds_text(bus_.response_timeout_s));
    }
    switch (t.on_response(sdo_reply_)) {
      case canopen::SdoClientTransfer::Step::kSend:
        send(t.request());
        break;
      case canopen::SdoClientTransfer::Step::kDone:
        return;
      case canopen::SdoClientTransfer::Step::kFailed:
        if (t.aborted_by_server()) {
          throw HalError(context + ": aborted by the drive with " + hex(t.abort_code(), 8) + " (" +
                         t.failure() + ")");
        }
        send_abort(t.request());
        throw HalError(context + ": " + t.failure() + " (aborted with " + hex(t.abort_code(), 8) +
                       ")");
    }
  }
}

std::uint32_t Cia402Channel::sdo(ChannelLink& link, const canopen::SdoMessage& request,
                                 const char* what) {
  const bool upload = request.command == canopen::SdoCommand::kUploadRequest;
  const std::string context = plan_.where + ": SDO " + (upload ? "read " : "write ") +
                              object_name(request.index, request.subindex) +
                              (upload ? std::string() : " = " + std::to_string(request.value)) +
                              " (" + what + ")";
  canopen::SdoClientTransfer t;
  if (upload) {
    t.begin_upload(request.index, request.subindex);
  } else {
    std::uint8_t bytes[4];
    const std::size_t n = request.size == 0 ? 4 : request.size;
    for (std::size_t i = 0; i < 4; ++i)
      bytes[i] = static_cast<std::uint8_t>(request.value >> (8 * i));
    t.begin_download(request.index, request.subindex, bytes, std::min<std::size_t>(n, 4));
  }
  run_transfer(link, t, context);
  return t.value();
}

bool Cia402Channel::read_optional(ChannelLink& link, std::uint16_t index, std::uint8_t sub,
                                  const char* what, canopen::SdoClientTransfer& t) {
  const std::string context =
      plan_.where + ": SDO read " + object_name(index, sub) + " (" + what + ")";
  t.begin_upload(index, sub);
  try {
    run_transfer(link, t, context);
    return true;
  } catch (const HalError&) {
    if (t.aborted_by_server() && (t.abort_code() == canopen::kAbortNoObject ||
                                  t.abort_code() == canopen::kAbortNoSubindex)) {
      return false;
    }
    throw;
  }
}

// CiA 301 7.5.2.7 / .8 / .9 (VISIBLE_STRING, segmented when longer than 4 bytes) and 7.5.2.26
// (1018h identity: sub 0 the highest sub-index, 1 vendor-ID, 2 product code, 3 revision,
// 4 serial number).
void Cia402Channel::read_identity(ChannelLink& link) {
  identity_ = {};
  canopen::SdoClientTransfer t;
  const auto text = [&](std::uint16_t index, const char* what, std::string& out) {
    if (!read_optional(link, index, 0, what, t)) return;
    out.assign(reinterpret_cast<const char*>(t.data()), t.size());
    // A VISIBLE_STRING may be padded with NULs by drives that store it in a fixed field.
    while (!out.empty() && out.back() == '\0') out.pop_back();
  };
  text(0x1008, "manufacturer device name", identity_.device_name);
  text(0x1009, "manufacturer hardware version", identity_.hardware_version);
  text(0x100A, "manufacturer software version", identity_.software_version);
  if (!read_optional(link, 0x1018, 0, "identity: highest sub-index", t)) return;
  const std::uint32_t count = t.value() & 0xFF;
  const auto number = [&](std::uint8_t sub, const char* what, bool& has, std::uint32_t& out) {
    if (sub > count || !read_optional(link, 0x1018, sub, what, t)) return;
    has = true;
    out = t.value();
  };
  number(1, "identity: vendor-ID", identity_.has_vendor, identity_.vendor_id);
  number(2, "identity: product code", identity_.has_product, identity_.product_code);
  number(3, "identity: revision number", identity_.has_revision, identity_.revision);
  number(4, "identity: serial number", identity_.has_serial, identity_.serial);
}

void Cia402Channel::start(ChannelLink& link) {
  const std::string& at = plan_.where;
  const Cia402Options& c = plan_.options.cia402;
  const std::uint8_t n = plan_.options.node_id;
  position_fresh_ = velocity_fresh_ = torque_fresh_ = false;
  have_prev_ = false;
  values_ = {};
  emcy_code_ = 0;
  recover_until_ns_ = 0;
  service_ = nullptr;  // a transfer of an earlier run ended with its stop()
  service_phase_ = ServicePhase::kNone;
  const auto nmt = [&](canopen::NmtCommand cmd) {
    link.send(canopen::encode_nmt(cmd, n), at + ": NMT " + canopen::to_string(cmd));
  };

  if (c.reset_communication) {
    boot_seen_ = false;
    nmt(canopen::NmtCommand::kResetCommunication);
    if (!link.wait_until([this] { return boot_seen_; }, bus_.response_timeout_s))
      throw HalError(at + ": no boot-up message after NMT reset communication");
  }
  nmt(canopen::NmtCommand::kEnterPreOperational);

  // Every node must answer: the device type is mandatory (CiA 301 1000h).
  const std::uint32_t device_type =
      sdo(link, canopen::sdo_upload(cia402::kDeviceType, 0), "device type");
  if (c.check_device_type && (device_type & 0xFFFF) != cia402::kDeviceProfile402) {
    throw HalError(at + ": device type " + hex(device_type, 8) +
                   " does not name the CiA 402 drive profile (low word 0192h)");
  }
  read_identity(link);
  sdo(link,
      canopen::sdo_download(cia402::kModesOfOperation, 0,
                            static_cast<std::uint8_t>(cia402::kModeCyclicSynchronousTorque), 1),
      "modes of operation: cyclic synchronous torque");
  const std::uint32_t rated_mNm =
      sdo(link, canopen::sdo_upload(cia402::kMotorRatedTorque, 0), "motor rated torque, mN·m");
  const protocol::JointUnits& units = plan_.options.units;
  rated_Nm_ = units.rated_torque_Nm > 0 ? units.rated_torque_Nm : rated_mNm / 1000.0;
  if (!(rated_Nm_ > 0)) {
    throw HalError(at + ": motor rated torque 6076h is 0 and units.rated_torque_Nm is not set");
  }
  scaling_ = protocol::JointScaling(units, rated_Nm_);

  if (c.heartbeat_period_s > 0) {
    sdo(link,
        canopen::sdo_download(cia402::kProducerHeartbeat, 0, heartbeat_ms(c.heartbeat_period_s), 2),
        "producer heartbeat time, ms");
  }
  if (c.host_heartbeat_timeout_s > 0) {
    const std::uint32_t v =
        std::uint32_t{bus_.host_node_id} << 16 | heartbeat_ms(c.host_heartbeat_timeout_s);
    sdo(link, canopen::sdo_download(cia402::kConsumerHeartbeat, c.consumer_subindex, v, 4),
        "consumer heartbeat time of the host, node << 16 | ms");
  }
  if (c.configure_pdos) {
    for (const auto* maps : {&plan_.rpdos, &plan_.tpdos}) {
      for (const cia402::PdoMap& map : *maps) {
        for (const canopen::SdoMessage& m : cia402::pdo_configuration_sdos(map, 1)) {
          sdo(link, m, "PDO mapping");
        }
      }
    }
  }
  if (c.quick_stop_option_code) {
    sdo(link,
        canopen::sdo_download(cia402::kQuickStopOptionCode, 0,
                              static_cast<std::uint16_t>(*c.quick_stop_option_code), 2),
        "quick stop option code 605Ah");
  }
  if (c.disable_operation_option_code) {
    sdo(link,
        canopen::sdo_download(cia402::kDisableOperationOptionCode, 0,
                              static_cast<std::uint16_t>(*c.disable_operation_option_code), 2),
        "disable operation option code 605Ch");
  }
  // No torque before the drive is enabled.
  sdo(link, canopen::sdo_download(cia402::kTargetTorqueIndex, 0, 0, 2), "target torque 0");
  nmt(canopen::NmtCommand::kStart);
  walk_to_operation(link);

  const auto mode = static_cast<std::int8_t>(
      sdo(link, canopen::sdo_upload(cia402::kModesOfOperationDisplayIndex, 0),
          "modes of operation display"));
  if (mode != cia402::kModeCyclicSynchronousTorque) {
    throw HalError(at + ": modes of operation display 6061h is " + std::to_string(mode) +
                   ", not 10 (cyclic synchronous torque)");
  }
  emcy_code_ = 0;
  restarted_ = not_operational_ = false;
  heartbeat_lost_reported_ = false;
  reported_nmt_ = static_cast<std::uint8_t>(canopen::NmtState::kOperational);
}

// Power state machine (CiA 402 figure of the drive states) by SDO to Operation enabled, or to
// Switched on when the bus does not enable at start, with a fault reset where allowed.
void Cia402Channel::walk_to_operation(ChannelLink& link) {
  const std::string& at = plan_.where;
  const Cia402Options& c = plan_.options.cia402;
  const bool enable = bus_.enable_at_start;
  const std::int64_t deadline = link.now_ns() + to_ns(bus_.enable_timeout_s);
  std::uint16_t last = cia402::cw::kDisableVoltage;
  for (;;) {
    const auto sw = static_cast<std::uint16_t>(
        sdo(link, canopen::sdo_upload(cia402::kStatuswordIndex, 0), "statusword"));
    const cia402::State s = cia402::state_from_statusword(sw);
    if (s == (enable ? cia402::State::kOperationEnabled : cia402::State::kSwitchedOn)) break;
    if (s == cia402::State::kFault && !c.fault_reset) {
      std::uint32_t code = 0;
      try {
        code = sdo(link, canopen::sdo_upload(cia402::kErrorCodeIndex, 0), "error code");
      } catch (const HalError&) {
      }
      throw HalError(at + ": drive is in Fault (statusword " + hex(sw, 4) +
                     ", error code 603Fh = " + hex(code, 4) +
                     "); set cia402.fault_reset to reset it at start");
    }
    if (link.now_ns() >= deadline) {
      throw HalError(at + ": not in " + (enable ? "Operation enabled" : "Switched on") + " after " +
                     seconds_text(bus_.enable_timeout_s) + " (state " + cia402::to_string(s) +
                     ", statusword " + hex(sw, 4) + ")");
    }
    const std::uint16_t next = controlword_toward(s, last, c.fault_reset, enable);
    sdo(link, canopen::sdo_download(cia402::kControlwordIndex, 0, next, 2), "controlword");
    // The drive is busy (not ready, fault reaction): give it 2 ms before asking again.
    if (next == last) link.wait_until([] { return false; }, 0.002);
    last = next;
  }
  powered_ = enable;
  controlword_ = powered_ ? cia402::cw::kEnableOperation : cia402::cw::kDisableOperation;
}

void Cia402Channel::expect_first_feedback() noexcept {
  position_fresh_ = false;
  tpdo_seen_ = 0;
}

bool Cia402Channel::has_first_feedback() const noexcept {
  const std::uint32_t all = (1u << plan_.tpdos.size()) - 1u;
  return (tpdo_seen_ & all) == all;
}

std::string Cia402Channel::first_feedback_missing() const {
  for (std::size_t p = 0; p < plan_.tpdos.size(); ++p) {
    if ((tpdo_seen_ & (1u << p)) == 0) {
      return plan_.where + ": no " + cia402::describe(plan_.tpdos[p]) +
             " after SYNC; check the drive's PDO mapping and NMT state";
    }
  }
  return {};
}

void Cia402Channel::on_started(std::int64_t now) noexcept {
  last_heartbeat_ns_ = now;
}

FrameUse Cia402Channel::on_frame(const DispatchEntry& entry, const can::CanFrame& f,
                                 std::int64_t stamp, bool started) noexcept {
  std::uint8_t node = 0;
  switch (entry.kind) {
    case FrameKind::kEmcy: {
      canopen::EmcyMessage m;
      if (canopen::decode_emcy(f, node, m) != DecodeStatus::kOk) return FrameUse::kMalformed;
      emcy_code_ = m.error_code;  // 0000h: error reset / no error
      // A new error while recovering: the recovery has failed, report it at once.
      if (m.error_code != 0) recover_until_ns_ = 0;
      BusEvent e;
      e.kind = BusEventKind::kEmcy;
      e.stamp_ns = stamp;
      e.code = m.error_code;
      e.error_register = m.error_register;
      e.manufacturer = m.manufacturer;
      report(e);
      return FrameUse::kUsed;
    }
    case FrameKind::kHeartbeat: {
      canopen::NmtState s{};
      if (canopen::decode_heartbeat(f, node, s) != DecodeStatus::kOk) return FrameUse::kMalformed;
      last_heartbeat_ns_ = stamp;
      if (heartbeat_lost_reported_) {
        heartbeat_lost_reported_ = false;
        report(BusEvent{.kind = BusEventKind::kHeartbeatBack, .stamp_ns = stamp});
      }
      if (s == canopen::NmtState::kBootUp) {
        boot_seen_ = true;
        if (started) {
          if (!restarted_) report(BusEvent{.kind = BusEventKind::kRestarted, .stamp_ns = stamp});
          restarted_ = true;
        }
      } else if (started) {
        not_operational_ = s != canopen::NmtState::kOperational;
        // Each change of the state it reports, once (a heartbeat repeats it every period).
        const auto raw = static_cast<std::uint8_t>(s);
        if (raw != reported_nmt_) {
          reported_nmt_ = raw;
          report(BusEvent{.kind = BusEventKind::kNmtState, .stamp_ns = stamp, .nmt_state = raw});
        }
      }
      return FrameUse::kUsed;
    }
    case FrameKind::kSdoResponse: {
      canopen::SdoMessage m;
      if (canopen::decode_sdo_response(f, node, m) != DecodeStatus::kOk)
        return FrameUse::kMalformed;
      if (service_ != nullptr && service_phase_ == ServicePhase::kWaiting) {
        switch (service_->on_response(m)) {
          case canopen::SdoClientTransfer::Step::kSend:
            service_phase_ = ServicePhase::kSendRequest;
            break;
          case canopen::SdoClientTransfer::Step::kDone:
            service_phase_ = ServicePhase::kEnded;
            break;
          case canopen::SdoClientTransfer::Step::kFailed:
            service_phase_ =
                service_->aborted_by_server() ? ServicePhase::kEnded : ServicePhase::kSendAbort;
            break;
        }
        return FrameUse::kUsed;
      }
      if (!sdo_pending_ || sdo_done_) return FrameUse::kLate;
      sdo_reply_ = m;
      sdo_done_ = true;
      return FrameUse::kUsed;
    }
    case FrameKind::kTpdo: {
      if (entry.pdo >= plan_.tpdos.size()) return FrameUse::kMalformed;
      cia402::ObjectValues v = values_;
      v.present = 0;
      if (cia402::decode_pdo(plan_.tpdos[entry.pdo], f, v) != DecodeStatus::kOk) {
        return FrameUse::kMalformed;
      }
      const std::uint32_t present = v.present;
      v.present |= values_.present;
      values_ = v;
      tpdo_seen_ |= 1u << entry.pdo;
      FrameUse use = FrameUse::kUsed;
      if ((present & cia402::ObjectValues::bit(cia402::Object::kPositionActual)) != 0) {
        if (position_fresh_) use = FrameUse::kLate;  // a second one before the loop read it
        position_fresh_ = true;
        position_stamp_ns_ = stamp;
      }
      if ((present & cia402::ObjectValues::bit(cia402::Object::kVelocityActual)) != 0)
        velocity_fresh_ = true;
      if ((present & cia402::ObjectValues::bit(cia402::Object::kTorqueActual)) != 0)
        torque_fresh_ = true;
      return use;
    }
    case FrameKind::kNone:
    case FrameKind::kMitReply:
      break;
  }
  return FrameUse::kMalformed;
}

std::uint32_t Cia402Channel::fault_code(std::int64_t now) noexcept {
  const bool heartbeat_lost =
      heartbeat_timeout_ns_ > 0 && now - last_heartbeat_ns_ > heartbeat_timeout_ns_;
  if (heartbeat_lost && !heartbeat_lost_reported_) {
    heartbeat_lost_reported_ = true;
    BusEvent e;
    e.kind = BusEventKind::kHeartbeatLost;
    e.stamp_ns = now;
    e.value = static_cast<std::uint32_t>((now - last_heartbeat_ns_) / 1'000'000);
    report(e);
  }
  const std::uint16_t sw = values_.statusword;
  const cia402::State st = cia402::state_from_statusword(sw);
  if (recover_until_ns_ != 0) {
    // Back: in Operation enabled, or (unpowered) in Switched on with the brake closed.
    const bool back = emcy_code_ == 0 && (st == cia402::State::kOperationEnabled ||
                                          (!powered_ && st == cia402::State::kSwitchedOn));
    // A reboot, a lost heartbeat or NMT state other than Operational cannot be recovered
    // through the RPDO: reported at once. A power-on (request_power) does not reset faults: a
    // drive in Fault is reported.
    const bool unrecoverable =
        restarted_ || heartbeat_lost || not_operational_ ||
        (!reset_allowed_ && (emcy_code_ != 0 || (sw & cia402::sw::kFault) != 0));
    if (!back && !unrecoverable && now < recover_until_ns_) {
      return 0;  // on its way: the old fault is not reported again
    }
    // Back in operation, or given up (then it reports its fault again): the cyclic
    // controlword is the usual one again.
    recover_until_ns_ = 0;
    controlword_ = powered_ ? cia402::cw::kEnableOperation : cia402::cw::kDisableOperation;
  }
  if (emcy_code_ != 0) return emcy_code_;
  if ((sw & cia402::sw::kFault) != 0) return kDriveFaultStatusword;
  if (restarted_) return kDriveFaultRestarted;
  if (heartbeat_lost) return kDriveFaultHeartbeatLost;
  if (not_operational_) return kDriveFaultNotOperational;
  // Unpowered (request_power(false)), the drive is in Switched on or still in Operation
  // enabled on its way there (605Ch = 1 slows down first): both as asked.
  if (st != cia402::State::kOperationEnabled && !(!powered_ && leaves_operation(st)))
    return kDriveFaultNotEnabled;
  return 0;
}

ChannelSample Cia402Channel::sample(std::int64_t now) noexcept {
  if (position_fresh_) {
    q_ = scaling_.position_rad(values_.position_actual);
    stamp_ns_ = position_stamp_ns_;
    if (plan_.velocity_mapped) {
      if (velocity_fresh_) dq_ = scaling_.velocity_rad_s(values_.velocity_actual);
    } else if (have_prev_ && stamp_ns_ > stamp_prev_ns_) {
      dq_ = (q_ - q_prev_) / (static_cast<double>(stamp_ns_ - stamp_prev_ns_) * 1e-9);
    }
    q_prev_ = q_;
    stamp_prev_ns_ = stamp_ns_;
    have_prev_ = true;
  }
  if (plan_.torque_mapped && torque_fresh_) tau_ = scaling_.torque_Nm(values_.torque_actual);
  ChannelSample s;
  s.q = q_;
  s.dq = dq_;
  s.tau = tau_;
  s.stamp_ns = stamp_ns_;
  s.fresh = position_fresh_;
  s.fault = fault_code(now);
  position_fresh_ = velocity_fresh_ = torque_fresh_ = false;
  return s;
}

std::size_t Cia402Channel::encode_command(double tau, can::CanFrame* out) noexcept {
  if (recover_until_ns_ != 0) {
    // One step of the power state machine per tick, from the last statusword: fault reset
    // (15, only after request_fault_reset), shutdown (2), switch on (3), enable operation
    // (4); no torque on the way.
    controlword_ = controlword_toward(cia402::state_from_statusword(values_.statusword),
                                      controlword_, reset_allowed_, powered_);
  }
  cia402::ObjectValues v;
  v.controlword = controlword_;
  // The law's torque goes with every "enable operation", the recovery's last step included: a
  // drive follows its target torque only in Operation enabled (CiA 402-2, 6071h), and it gets
  // there on this very RPDO, a tick before the host sees the statusword say so. A zero torque
  // in that RPDO would leave a gravity-loaded joint unheld, its brake open, for that tick and
  // the next (the arm drops at `enable`).
  const bool enabling = powered_ && controlword_ == cia402::cw::kEnableOperation;
  v.target_torque = enabling ? scaling_.torque_per_mille(tau) : 0;
  std::size_t n = 0;
  for (const cia402::PdoMap& map : plan_.rpdos) out[n++] = cia402::encode_pdo(map, v);
  return n;
}

std::size_t Cia402Channel::encode_shutdown(can::CanFrame* out) noexcept {
  controlword_ = cia402::cw::kShutdown;  // Operation enabled -> Ready to switch on (8)
  cia402::ObjectValues v;
  v.controlword = cia402::cw::kShutdown;
  v.target_torque = 0;
  std::size_t n = 0;
  for (const cia402::PdoMap& map : plan_.rpdos) out[n++] = cia402::encode_pdo(map, v);
  return n;
}

std::size_t Cia402Channel::encode_shutdown_fallback(can::CanFrame* out) noexcept {
  out[0] = canopen::encode_sdo_request(
      plan_.options.node_id,
      canopen::sdo_download(cia402::kControlwordIndex, 0, cia402::cw::kShutdown, 2));
  return 1;
}

bool Cia402Channel::request_fault_reset(std::int64_t until) noexcept {
  if (restarted_ || not_operational_) return false;
  recover_until_ns_ = until;
  reset_allowed_ = true;
  return true;
}

void Cia402Channel::request_power(bool on, std::int64_t until) noexcept {
  if (powered_ == on) return;
  powered_ = on;
  if (on) {
    // Switched on -> Operation enabled (transition 4), by the power state machine from
    // wherever the drive is; a drive in Fault stays there (a fault needs `reset`).
    recover_until_ns_ = until;
    reset_allowed_ = false;
  } else if (recover_until_ns_ == 0) {
    controlword_ = cia402::cw::kDisableOperation;  // transition 5; 605Ch says how
  }  // else: a fault reset on its way now ends in Switched on (controlword_toward)
}

bool Cia402Channel::begin_service(canopen::SdoClientTransfer* t) noexcept {
  if (t == nullptr) return false;
  service_ = t;
  service_phase_ = ServicePhase::kSendRequest;
  return true;
}

std::size_t Cia402Channel::service_frames(bool expired, can::CanFrame* out,
                                          ServiceEnd& end) noexcept {
  end = ServiceEnd::kRunning;
  const std::uint8_t node = plan_.options.node_id;
  std::size_t n = 0;
  switch (service_phase_) {
    case ServicePhase::kNone:
      end = ServiceEnd::kEnded;
      return 0;
    case ServicePhase::kSendRequest:
      out[n++] = canopen::encode_sdo_request(node, service_->request());
      service_phase_ = ServicePhase::kWaiting;
      break;
    case ServicePhase::kWaiting:
      if (expired) {
        out[n++] = canopen::encode_sdo_request(node, service_->timeout_abort());
        end = ServiceEnd::kTimedOut;
      }
      break;
    case ServicePhase::kSendAbort:
      out[n++] = canopen::encode_sdo_request(node, service_->request());  // the client's abort
      end = ServiceEnd::kEnded;
      break;
    case ServicePhase::kEnded:
      end = ServiceEnd::kEnded;
      break;
  }
  if (end != ServiceEnd::kRunning) {
    service_ = nullptr;
    service_phase_ = ServicePhase::kNone;
  }
  return n;
}

std::string Cia402Channel::describe() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, ", rated torque %.3f N·m", rated_Nm_);
  std::string s = plan_.where + ": cia402" + buf + "; " + identity_.describe();
  for (const cia402::PdoMap& m : plan_.rpdos) s += "; " + cia402::describe(m);
  for (const cia402::PdoMap& m : plan_.tpdos) s += "; " + cia402::describe(m);
  if (!plan_.velocity_mapped) s += "; velocity derived from position";
  return s;
}

}  // namespace ctracc::hal
