#pragma once
// Scripted drives behind a MemoryTransport: CiA 402 drives (NMT, expedited SDO server with a
// small object dictionary, synchronous PDOs, heartbeat, EMCY, the drive-side power state machine
// of hal/protocol) and MIT actuators (motor mode, replies to every frame). They answer inside
// send(), like drives on a bus answer before the next tick. The PDO/SYNC path does not allocate.

#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "ctracc/hal/can/memory_transport.hpp"
#include "ctracc/hal/protocol/cia402_drive.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/protocol/sdo.hpp"

namespace ctracc::hal::test_support {

namespace co = protocol::canopen;
namespace ds = protocol::cia402;

struct SdoWrite {
  std::uint16_t index;
  std::uint8_t subindex;
  std::uint32_t value;
  std::uint8_t size;
};

struct FakeCia402Drive {
  std::uint8_t node = 1;
  std::uint8_t iface = 0;
  ds::DriveStateMachine sm;
  co::NmtState nmt = co::NmtState::kPreOperational;
  ds::PdoLayout layout = ds::PdoLayout::full();
  // Object dictionary.
  std::uint32_t device_type = 0x00020192;  // profile 402
  std::uint32_t rated_mNm = 2000;
  std::int8_t mode = 0;
  std::int8_t mode_display = 0;
  std::uint16_t producer_ms = 0;
  std::array<std::uint32_t, 4> consumer{};
  std::uint16_t error_code = 0;
  std::int16_t target_torque = 0;  // applied at SYNC
  std::int32_t position = 0;
  std::int32_t velocity = 0;
  std::int16_t torque_actual = 0;
  // Script.
  bool silent = false;          // answers nothing
  bool mute_heartbeat = false;  // no heartbeat production
  std::int64_t last_heartbeat_ns = 0;
  bool ignore_mode_display = false;  // 6061h stays 0
  std::uint16_t abort_index = 0;     // abort every write to this index ...
  std::uint32_t abort_code = 0;      // ... with this code
  // Observation.
  std::vector<SdoWrite> writes;  // every SDO download (allocates: start-up only)
  int syncs = 0;
  int rpdos = 0;
  int host_heartbeats = 0;
  std::uint16_t last_rpdo_controlword = 0;

  FakeCia402Drive() {
    sm.power_on();
    sm.initialisation_done();
  }
  // Pending RPDO values, applied at the next SYNC (synchronous RPDO, transmission type 1).
  ds::ObjectValues pending;
  bool has_pending = false;
};

struct FakeMitMotor {
  std::uint8_t id = 1;
  std::uint8_t iface = 0;
  std::uint32_t master = 0x000;
  protocol::mit::Ranges ranges;
  bool motor_mode = false;
  bool silent = false;
  double position_rad = 0.0;  // multi-turn; the reply wraps it
  double velocity_rad_s = 0.0;
  double torque_cmd_Nm = 0.0;
  int commands = 0;
  int zeroes = 0;
};

class FakeBus : public can::MemoryTransport::Peer {
 public:
  using Clock = std::int64_t (*)() noexcept;
  explicit FakeBus(Clock clock) : clock_(clock) {}

  std::deque<FakeCia402Drive> drives;
  std::deque<FakeMitMotor> motors;
  std::uint8_t host_node = 127;

  void on_frame(const can::CanFrame& f, can::MemoryTransport& link) noexcept override {
    link_ = &link;
    if (f.id == co::kNmtId && f.len == 2) return nmt(f);
    if (f.id == co::kSyncId) return sync(f.interface);
    if (f.id == co::kHeartbeatBase + host_node) {
      for (auto& d : drives) {
        if (d.iface == f.interface) ++d.host_heartbeats;
      }
      return;
    }
    for (auto& d : drives) {
      if (d.iface != f.interface || d.silent) continue;
      if (f.id == co::kSdoRequestBase + d.node) return sdo(d, f);
      for (const auto& p : d.layout.rpdos) {
        const ds::PdoMap m = ds::make_pdo_map(p, false, d.node);  // no allocation
        if (f.id == m.cob_id && d.nmt == co::NmtState::kOperational) {
          if (ds::decode_pdo(m, f, d.pending) == protocol::DecodeStatus::kOk) {
            d.has_pending = true;
            ++d.rpdos;
          }
          return;
        }
      }
    }
    for (auto& m : motors) {
      if (m.iface == f.interface && f.id == m.id) return mit(m, f);
    }
  }

  /// Drive-side fault: fault reaction, Fault, and an EMCY with `code`.
  void fault(FakeCia402Drive& d, std::uint16_t code) {
    d.sm.raise_fault();
    d.sm.fault_reaction_done();
    d.error_code = code;
    co::EmcyMessage e;
    e.error_code = code;
    e.error_register = 0x01;
    emit(d.iface, co::encode_emcy(d.node, e));
  }
  void heartbeat(const FakeCia402Drive& d, co::NmtState s) {
    emit(d.iface, co::encode_heartbeat(d.node, s));
  }
  void emit(std::uint8_t iface, can::CanFrame f) {
    f.interface = iface;
    f.stamp_ns = clock_();
    link_->inject(f);
  }
  void set_link(can::MemoryTransport* link) { link_ = link; }

 private:
  void nmt(const can::CanFrame& f) {
    co::NmtMessage m;
    if (co::decode_nmt(f, m) != protocol::DecodeStatus::kOk) return;
    for (auto& d : drives) {
      if (d.iface != f.interface || (m.node != 0 && m.node != d.node) || d.silent) continue;
      switch (m.command) {
        case co::NmtCommand::kStart:
          d.nmt = co::NmtState::kOperational;
          break;
        case co::NmtCommand::kStop:
          d.nmt = co::NmtState::kStopped;
          break;
        case co::NmtCommand::kEnterPreOperational:
          d.nmt = co::NmtState::kPreOperational;
          break;
        case co::NmtCommand::kResetNode:
        case co::NmtCommand::kResetCommunication:
          d.nmt = co::NmtState::kPreOperational;
          emit(d.iface, co::encode_heartbeat(d.node, co::NmtState::kBootUp));
          break;
      }
    }
  }

  void sync(std::uint8_t iface) {
    for (auto& d : drives) {
      if (d.iface != iface || d.silent || d.nmt != co::NmtState::kOperational) continue;
      ++d.syncs;
      // Heartbeat producer (1017h), checked at each SYNC.
      const std::int64_t now = clock_();
      if (d.producer_ms > 0 && !d.mute_heartbeat &&
          now - d.last_heartbeat_ns >= std::int64_t{d.producer_ms} * 1'000'000) {
        d.last_heartbeat_ns = now;
        emit(d.iface, co::encode_heartbeat(d.node, d.nmt));
      }
      if (d.has_pending) {
        d.last_rpdo_controlword = d.pending.controlword;
        d.sm.apply_controlword(d.pending.controlword);
        d.target_torque = d.pending.target_torque;
        d.has_pending = false;
      }
      if (!d.sm.follows_setpoints()) d.target_torque = 0;
      ds::ObjectValues v;
      v.statusword = d.sm.statusword();
      v.position_actual = d.position;
      v.velocity_actual = d.velocity;
      v.torque_actual = d.torque_actual;
      v.mode_display = d.mode_display;
      v.error_code = d.error_code;
      for (const auto& p : d.layout.tpdos)
        emit(d.iface, ds::encode_pdo(ds::make_pdo_map(p, true, d.node), v));
    }
  }

  void sdo(FakeCia402Drive& d, const can::CanFrame& f) {
    std::uint8_t node = 0;
    co::SdoMessage m;
    const protocol::DecodeStatus s = co::decode_sdo_request(f, node, m);
    const auto reply = [&](const co::SdoMessage& r) {
      emit(d.iface, co::encode_sdo_response(d.node, r));
    };
    if (s != protocol::DecodeStatus::kOk) {
      reply(co::sdo_abort(m.index, m.subindex, co::kAbortCommandSpecifier));
      return;
    }
    if (m.command == co::SdoCommand::kUploadRequest) {
      co::SdoMessage r{co::SdoCommand::kUploadResponse, m.index, m.subindex, 4, 0};
      switch (m.index) {
        case 0x1000:
          r.value = d.device_type;
          break;
        case 0x6076:
          r.value = d.rated_mNm;
          break;
        case 0x6041:
          r.value = d.sm.statusword();
          r.size = 2;
          break;
        case 0x6061:
          r.value = static_cast<std::uint8_t>(d.mode_display);
          r.size = 1;
          break;
        case 0x603F:
          r.value = d.error_code;
          r.size = 2;
          break;
        default:
          reply(co::sdo_abort(m.index, m.subindex, co::kAbortNoObject));
          return;
      }
      reply(r);
      return;
    }
    if (m.command != co::SdoCommand::kDownloadRequest) return;
    d.writes.push_back({m.index, m.subindex, m.value, m.size});
    if (d.abort_index != 0 && m.index == d.abort_index) {
      reply(co::sdo_abort(m.index, m.subindex, d.abort_code));
      return;
    }
    switch (m.index) {
      case 0x6060:
        d.mode = static_cast<std::int8_t>(m.value);
        if (!d.ignore_mode_display) d.mode_display = d.mode;
        break;
      case 0x6040:
        d.sm.apply_controlword(static_cast<std::uint16_t>(m.value));
        break;
      case 0x6071:
        d.target_torque = static_cast<std::int16_t>(m.value);
        break;
      case 0x1017:
        d.producer_ms = static_cast<std::uint16_t>(m.value);
        break;
      case 0x1016:
        if (m.subindex >= 1 && m.subindex <= 4) d.consumer[m.subindex - 1] = m.value;
        break;
      case 0x605A:  // quick stop option code
      case 0x605C:  // disable operation option code
        break;
      default:
        if (m.index < 0x1400 || m.index > 0x1A03) {
          reply(co::sdo_abort(m.index, m.subindex, co::kAbortNoObject));
          return;
        }
    }
    reply(co::SdoMessage{co::SdoCommand::kDownloadResponse, m.index, m.subindex, 0, 0});
  }

  void mit(FakeMitMotor& m, const can::CanFrame& f) {
    protocol::mit::Command c;
    protocol::mit::Special s = protocol::mit::Special::kNone;
    if (protocol::mit::decode_command(f, m.ranges, c, s) != protocol::DecodeStatus::kOk) return;
    switch (s) {
      case protocol::mit::Special::kEnterMotorMode:
        m.motor_mode = true;
        break;
      case protocol::mit::Special::kExitMotorMode:
        m.motor_mode = false;
        break;
      case protocol::mit::Special::kSetZero:
        m.position_rad = 0;
        ++m.zeroes;
        break;
      case protocol::mit::Special::kNone:
        ++m.commands;
        m.torque_cmd_Nm = m.motor_mode ? c.torque_Nm : 0.0;
        break;
    }
    if (m.silent) return;
    emit(m.iface, protocol::mit::encode_reply(m.master, m.id, m.position_rad, m.velocity_rad_s,
                                              m.torque_cmd_Nm, m.ranges));
  }

  Clock clock_;
  can::MemoryTransport* link_ = nullptr;
};

}  // namespace ctracc::hal::test_support
