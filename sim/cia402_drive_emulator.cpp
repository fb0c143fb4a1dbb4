#include "ctracc/sim/cia402_drive_emulator.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"

namespace ctracc::sim {

namespace canopen = hal::protocol::canopen;
namespace cia402 = hal::protocol::cia402;
using hal::protocol::DecodeStatus;

namespace {

constexpr std::uint32_t kCobInvalid = 0x80000000u;   // CiA 301 PDO COB-ID bit 31: PDO not valid
constexpr std::uint32_t kCobExtended = 0x20000000u;  // bit 29: 29-bit identifier
constexpr std::uint16_t kConsumerHeartbeatError = 0x8130;   // CiA 301 EMCY: heartbeat error
constexpr std::uint16_t kPdoLengthError = 0x8210;           // PDO not processed: length error
constexpr std::uint8_t kErrorRegisterGeneric = 0x01;        // 1001h bit 0
constexpr std::uint8_t kErrorRegisterCommunication = 0x10;  // 1001h bit 4

// Size in bytes of a dummy mapping entry (CiA 301 data type indices 0002h..0007h), 0 if none.
unsigned dummy_bytes(std::uint16_t index) noexcept {
  switch (index) {
    case 0x0002:  // INTEGER8
    case 0x0005:  // UNSIGNED8
      return 1;
    case 0x0003:  // INTEGER16
    case 0x0006:  // UNSIGNED16
      return 2;
    case 0x0004:  // INTEGER32
    case 0x0007:  // UNSIGNED32
      return 4;
    default:
      return 0;
  }
}

// The process-data object a mapping entry names (index, sub-index), if any.
bool find_object(std::uint16_t index, std::uint8_t sub, cia402::Object& out) noexcept {
  for (std::size_t i = 0; i < cia402::kObjectCount; ++i) {
    const auto o = static_cast<cia402::Object>(i);
    const cia402::ObjectInfo& info = cia402::object_info(o);
    if (info.index == index && info.subindex == sub) {
      out = o;
      return true;
    }
  }
  return false;
}

// Size (bytes) of the data types used below.
constexpr std::uint8_t kU8 = 1, kU16 = 2, kU32 = 4;

}  // namespace

const char* to_string(DriveEvent event) noexcept {
  switch (event) {
    case DriveEvent::kBootUp:
      return "boot-up";
    case DriveEvent::kNmtState:
      return "NMT state";
    case DriveEvent::kPowerState:
      return "power state";
    case DriveEvent::kFault:
      return "fault";
    case DriveEvent::kFaultReset:
      return "fault reset";
    case DriveEvent::kHostHeartbeatLost:
      return "host heartbeat lost";
    case DriveEvent::kMotorMode:
      return "motor mode";
    case DriveEvent::kSetZero:
      return "set zero";
    case DriveEvent::kCommandTimeout:
      return "command timeout";
    case DriveEvent::kMalformed:
      return "malformed frame";
  }
  return "unknown";
}

Cia402DriveEmulator::Cia402DriveEmulator(Options options) : options_(std::move(options)) {
  const std::string at = "emulated CiA 402 drive node " + std::to_string(options_.node_id);
  if (!canopen::is_valid_node_id(options_.node_id))
    throw EmulatorError(at + ": node-ID must be 1..127");
  if (options_.rated_torque_mNm == 0) throw EmulatorError(at + ": rated torque (6076h) is 0");
  if ((options_.defects.sdo_abort_index != 0) != (options_.defects.sdo_abort_code != 0))
    throw EmulatorError(at + ": an SDO abort injection needs both an index and an abort code");
  if (options_.stored_pdos.rpdos.size() > kPdos || options_.stored_pdos.tpdos.size() > kPdos)
    throw EmulatorError(at + ": at most 4 RPDOs and 4 TPDOs");
  // The stored mapping is written through the drive's own SDO handler, with the sequence the
  // host uses (pdo_configuration_sdos): whatever the host can configure, the drive can store.
  reset_communication();
  struct NullSink final : DriveFrameSink {
    void emit(const hal::can::CanFrame&, Kind) noexcept override {}
    void event(DriveEvent, std::uint32_t) noexcept override {}
  } null;
  const auto store = [&](const std::vector<cia402::PdoConfig>& list, bool transmit) {
    for (const cia402::PdoConfig& c : list) {
      cia402::PdoMap map;
      try {
        map = cia402::make_pdo_map(c, transmit, options_.node_id);
      } catch (const std::invalid_argument& e) {
        throw EmulatorError(at + ": " + e.what());
      }
      if (map.number < 1 || map.number > kPdos) throw EmulatorError(at + ": PDO numbers 1..4 only");
      for (const canopen::SdoMessage& m : cia402::pdo_configuration_sdos(map, 1)) {
        if (const std::uint32_t abort = sdo_write(m.index, m.subindex, m.value, m.size, null)) {
          throw EmulatorError(at + ": cannot store " + cia402::describe(map) + ": " +
                              canopen::abort_code_text(abort));
        }
      }
    }
  };
  store(options_.stored_pdos.rpdos, false);
  store(options_.stored_pdos.tpdos, true);
  stored_rpdos_ = rpdos_;
  stored_tpdos_ = tpdos_;
  stored_valid_ = true;
  reset_application();
  heartbeat_muted_ = options_.defects.mute_heartbeat;
}

void Cia402DriveEmulator::reset_communication() noexcept {
  // Communication objects (1000h..1FFFh) to their power-on values.
  producer_ms_ = options_.producer_heartbeat_ms;
  consumers_ = {};
  error_register_ = 0;
  segmented_.active = false;
  if (stored_valid_) {
    rpdos_ = stored_rpdos_;
    tpdos_ = stored_tpdos_;
    return;
  }
  for (std::size_t i = 0; i < kPdos; ++i) {
    const auto n = static_cast<unsigned>(i + 1);
    rpdos_[i] = Pdo{};
    rpdos_[i].number = static_cast<std::uint8_t>(n);
    rpdos_[i].cob_id = kCobInvalid | canopen::rpdo_id(n, options_.node_id);
    tpdos_[i] = Pdo{};
    tpdos_[i].number = static_cast<std::uint8_t>(n);
    tpdos_[i].cob_id = kCobInvalid | canopen::tpdo_id(n, options_.node_id);
  }
}

void Cia402DriveEmulator::reset_application() noexcept {
  // Application objects (6000h..9FFFh) and the power drive state machine.
  sm_ = cia402::DriveStateMachine();
  sm_.power_on();
  sm_.initialisation_done();
  last_state_ = sm_.state();
  error_code_ = 0;
  controlword_ = 0;
  mode_ = kModeNone;
  requested_mode_ = kModeNone;
  quick_stop_option_ = 2;
  disable_operation_option_ = 1;
  target_torque_ = 0;
  rated_mNm_ = options_.rated_torque_mNm;
  pending_ = {};
  has_pending_ = false;
}

void Cia402DriveEmulator::boot(std::int64_t now_ns, DriveFrameSink& out) noexcept {
  send(canopen::encode_heartbeat(options_.node_id, canopen::NmtState::kBootUp),
       DriveFrameSink::Kind::kService, out);
  out.event(DriveEvent::kBootUp, 0);
  last_heartbeat_ns_ = now_ns;
  nmt_ = canopen::NmtState::kBootUp;
  set_nmt(canopen::NmtState::kPreOperational, out);  // boot-up -> pre-operational by itself
}

void Cia402DriveEmulator::power_on(std::int64_t now_ns, DriveFrameSink& out) noexcept {
  reset_communication();
  reset_application();
  boot(now_ns, out);
}

void Cia402DriveEmulator::set_nmt(canopen::NmtState s, DriveFrameSink& out) noexcept {
  if (s == nmt_) return;
  nmt_ = s;
  out.event(DriveEvent::kNmtState, static_cast<std::uint32_t>(s));
}

void Cia402DriveEmulator::send(hal::can::CanFrame f, DriveFrameSink::Kind kind,
                               DriveFrameSink& out) noexcept {
  f.interface = options_.interface;
  out.emit(f, kind);
}

void Cia402DriveEmulator::emcy(std::uint16_t code, DriveFrameSink& out) noexcept {
  if (nmt_ == canopen::NmtState::kStopped) return;  // CiA 301: no EMCY in NMT stopped
  canopen::EmcyMessage m;
  m.error_code = code;
  m.error_register = error_register_;
  send(canopen::encode_emcy(options_.node_id, m), DriveFrameSink::Kind::kService, out);
  ++counters_.emcys;
}

void Cia402DriveEmulator::apply_controlword(std::uint16_t controlword,
                                            DriveFrameSink& out) noexcept {
  controlword_ = controlword;
  const int transition = sm_.apply_controlword(controlword);
  if (transition == 15) {
    // Fault reset: the error is cleared and announced with EMCY 0000h (CiA 301 "error reset").
    error_code_ = 0;
    error_register_ = 0;
    emcy(0x0000, out);
    out.event(DriveEvent::kFaultReset, 0);
  }
  // An immediate quick stop (the emulated motor has no ramp): option codes 0..4 end in
  // Switch on disabled (transition 12).
  if (sm_.state() == cia402::State::kQuickStopActive) sm_.quick_stop_done();
  if (sm_.state() != last_state_) {
    last_state_ = sm_.state();
    out.event(DriveEvent::kPowerState, static_cast<std::uint32_t>(last_state_));
  }
}

void Cia402DriveEmulator::raise_fault(std::uint16_t error_code, std::uint8_t error_register,
                                      DriveFrameSink& out) noexcept {
  error_code_ = error_code;
  error_register_ = static_cast<std::uint8_t>(error_register_ | error_register);
  sm_.raise_fault();          // 13: Fault reaction active (the power stage brakes, here at once)
  sm_.fault_reaction_done();  // 14: Fault, power stage off
  emcy(error_code, out);
  out.event(DriveEvent::kFault, error_code);
  if (sm_.state() != last_state_) {
    last_state_ = sm_.state();
    out.event(DriveEvent::kPowerState, static_cast<std::uint32_t>(last_state_));
  }
}

std::int16_t Cia402DriveEmulator::applied_torque_per_mille() const noexcept {
  if (!sm_.follows_setpoints() || mode_ != cia402::kModeCyclicSynchronousTorque) return 0;
  return target_torque_;
}

const cia402::PdoMap* Cia402DriveEmulator::rpdo(std::size_t n) const noexcept {
  return n < kPdos && rpdos_[n].active ? &rpdos_[n].map : nullptr;
}

const cia402::PdoMap* Cia402DriveEmulator::tpdo(std::size_t n) const noexcept {
  return n < kPdos && tpdos_[n].active ? &tpdos_[n].map : nullptr;
}

void Cia402DriveEmulator::on_frame(const hal::can::CanFrame& f, std::int64_t now_ns,
                                   DriveFrameSink& out) noexcept {
  if (f.is_error() || f.is_extended() || f.is_remote() || f.is_fd()) return;
  const std::uint8_t node = options_.node_id;
  if (f.id == canopen::kNmtId) return handle_nmt(f, now_ns, out);
  if (nmt_ == canopen::NmtState::kBootUp) return;
  if (f.id == canopen::kSdoRequestBase + node) {
    if (nmt_ != canopen::NmtState::kStopped) handle_sdo(f, out);
    return;
  }
  if (f.id > canopen::kHeartbeatBase && f.id <= canopen::kHeartbeatBase + canopen::kMaxNodeId) {
    std::uint8_t from = 0;
    canopen::NmtState state{};
    if (canopen::decode_heartbeat(f, from, state) != DecodeStatus::kOk) return;
    ++counters_.heartbeats_received;
    for (Consumer& c : consumers_) {
      if ((c.entry & 0xFFFF) != 0 && ((c.entry >> 16) & 0xFF) == from) {
        c.armed = true;  // monitoring starts with the first heartbeat (CiA 301 §7.2.8.3.2.1)
        c.last_ns = now_ns;
      }
    }
    return;
  }
  if (nmt_ != canopen::NmtState::kOperational) return;
  for (Pdo& p : rpdos_) {
    if (!p.active || f.id != p.map.cob_id) continue;
    cia402::ObjectValues v = pending_;
    const DecodeStatus s = cia402::decode_pdo(p.map, f, v);
    if (s != DecodeStatus::kOk) {
      ++counters_.malformed;
      out.event(DriveEvent::kMalformed, f.id);
      if (s == DecodeStatus::kWrongLength) emcy(kPdoLengthError, out);
      return;
    }
    ++counters_.rpdos;
    if (p.transmission_type <= 240) {
      pending_ = v;  // synchronous: takes effect at the next SYNC
      has_pending_ = true;
    } else {
      // 254/255: event-driven, applied on reception.
      if (v.has(cia402::Object::kControlword)) apply_controlword(v.controlword, out);
      if (v.has(cia402::Object::kTargetTorque)) target_torque_ = v.target_torque;
    }
    return;
  }
}

void Cia402DriveEmulator::handle_nmt(const hal::can::CanFrame& f, std::int64_t now_ns,
                                     DriveFrameSink& out) noexcept {
  canopen::NmtMessage m;
  if (canopen::decode_nmt(f, m) != DecodeStatus::kOk) {
    ++counters_.malformed;
    return;
  }
  if (m.node != 0 && m.node != options_.node_id) return;
  switch (m.command) {
    case canopen::NmtCommand::kStart:
      set_nmt(canopen::NmtState::kOperational, out);
      break;
    case canopen::NmtCommand::kStop:
      set_nmt(canopen::NmtState::kStopped, out);
      break;
    case canopen::NmtCommand::kEnterPreOperational:
      set_nmt(canopen::NmtState::kPreOperational, out);
      break;
    case canopen::NmtCommand::kResetNode:
      power_on(now_ns, out);
      break;
    case canopen::NmtCommand::kResetCommunication:
      reset_communication();
      boot(now_ns, out);
      break;
  }
}

void Cia402DriveEmulator::handle_sdo(const hal::can::CanFrame& f, DriveFrameSink& out) noexcept {
  std::uint8_t node = 0;
  canopen::SdoMessage m;
  ++counters_.sdo_requests;
  const auto reply = [&](const canopen::SdoMessage& r) {
    if (r.command == canopen::SdoCommand::kAbort) ++counters_.sdo_aborts;
    send(canopen::encode_sdo_response(options_.node_id, r), DriveFrameSink::Kind::kService, out);
  };
  const DecodeStatus s = canopen::decode_sdo_request(f, node, m);
  if (s != DecodeStatus::kOk) {
    // Block transfers, unknown specifiers: refused.
    ++counters_.malformed;
    if (f.len == 8) {
      const auto index = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
      reply(canopen::sdo_abort(index, f.data[3], canopen::kAbortCommandSpecifier));
    }
    return;
  }
  canopen::SdoMessage r;
  switch (m.command) {
    case canopen::SdoCommand::kAbort:
      segmented_.active = false;  // the client ends the transfer; no answer (CiA 301 7.2.4.3.17)
      return;
    case canopen::SdoCommand::kUploadSegmentRequest:
      sdo_upload_segment(m, r);
      reply(r);
      return;
    case canopen::SdoCommand::kDownloadSegmentRequest:
      sdo_download_segment(m, r, out);
      reply(r);
      return;
    default:
      break;
  }
  segmented_.active = false;  // a new initiate ends whatever was under way
  if (m.command == canopen::SdoCommand::kUploadRequest) {
    if (const std::string* text = string_object(m.index)) {
      if (m.subindex != 0) {
        reply(canopen::sdo_abort(m.index, m.subindex, canopen::kAbortNoSubindex));
        return;
      }
      const std::size_t n = std::min(text->size(), segmented_.bytes.size());
      if (n >= 1 && n <= 4) {  // fits an expedited answer
        std::uint32_t v = 0;
        for (std::size_t i = 0; i < n; ++i) v |= std::uint32_t{std::uint8_t((*text)[i])} << (8 * i);
        reply({canopen::SdoCommand::kUploadResponse, m.index, m.subindex,
               static_cast<std::uint8_t>(n), v});
        return;
      }
      segmented_ = {};
      segmented_.active = true;
      segmented_.upload = true;
      segmented_.index = m.index;
      segmented_.subindex = m.subindex;
      segmented_.size = n;
      for (std::size_t i = 0; i < n; ++i)
        segmented_.bytes[i] = static_cast<std::uint8_t>((*text)[i]);
      canopen::SdoMessage init{canopen::SdoCommand::kUploadResponse, m.index, m.subindex, 0,
                               static_cast<std::uint32_t>(n)};
      init.segmented = true;
      init.size_indicated = true;
      reply(init);
      return;
    }
    std::uint32_t value = 0;
    std::uint8_t size = 0;
    if (const std::uint32_t abort = sdo_read(m.index, m.subindex, value, size)) {
      reply(canopen::sdo_abort(m.index, m.subindex, abort));
    } else {
      reply({canopen::SdoCommand::kUploadResponse, m.index, m.subindex, size, value});
    }
  } else if (m.command == canopen::SdoCommand::kDownloadRequest) {
    const Cia402DriveDefects& defects = options_.defects;
    if (defects.sdo_abort_index != 0 && m.index == defects.sdo_abort_index) {
      reply(canopen::sdo_abort(m.index, m.subindex, defects.sdo_abort_code));  // injected
      return;
    }
    if (m.segmented) {
      // Every writable object here is a number of at most 4 bytes, so a segmented download
      // carries at most 4 (a client may segment any object).
      if (string_object(m.index) != nullptr) {
        reply(canopen::sdo_abort(m.index, m.subindex, canopen::kAbortReadOnly));
      } else if (m.size_indicated && m.value > 4) {
        reply(canopen::sdo_abort(m.index, m.subindex, canopen::kAbortLengthMismatch));
      } else {
        segmented_ = {};
        segmented_.active = true;
        segmented_.upload = false;
        segmented_.index = m.index;
        segmented_.subindex = m.subindex;
        segmented_.size_known = m.size_indicated;
        segmented_.expected = m.value;
        reply({canopen::SdoCommand::kDownloadResponse, m.index, m.subindex, 0, 0});
      }
      return;
    }
    if (string_object(m.index) != nullptr) {
      reply(canopen::sdo_abort(m.index, m.subindex, canopen::kAbortReadOnly));
    } else if (const std::uint32_t abort = sdo_write(m.index, m.subindex, m.value, m.size, out)) {
      reply(canopen::sdo_abort(m.index, m.subindex, abort));
    } else {
      reply({canopen::SdoCommand::kDownloadResponse, m.index, m.subindex, 0, 0});
    }
  }
}

bool Cia402DriveEmulator::segment_in_order(const canopen::SdoMessage& m, bool upload,
                                           canopen::SdoMessage& r) noexcept {
  SegmentedTransfer& t = segmented_;
  // A segment without its transfer (or of the other direction), or with the toggle bit of the
  // previous one: aborted, and the transfer with it (CiA 301 7.2.4.3).
  std::uint32_t abort = 0;
  if (!t.active || t.upload != upload) {
    abort = canopen::kAbortCommandSpecifier;
  } else if (m.toggle != t.toggle) {
    abort = canopen::kAbortToggleBit;
  }
  if (abort == 0) return true;
  r = canopen::sdo_abort(t.index, t.subindex, abort);
  t.active = false;
  return false;
}

void Cia402DriveEmulator::sdo_upload_segment(const canopen::SdoMessage& m,
                                             canopen::SdoMessage& r) noexcept {
  SegmentedTransfer& t = segmented_;
  if (!segment_in_order(m, true, r)) return;
  const std::size_t n = std::min<std::size_t>(7, t.size - t.offset);
  const bool last = t.offset + n == t.size;
  r = canopen::sdo_segment(canopen::SdoCommand::kUploadSegmentResponse, t.toggle,
                           t.bytes.data() + t.offset, n, last);
  t.offset += n;
  t.toggle = !t.toggle;
  if (last) t.active = false;
}

void Cia402DriveEmulator::sdo_download_segment(const canopen::SdoMessage& m, canopen::SdoMessage& r,
                                               DriveFrameSink& out) noexcept {
  SegmentedTransfer& t = segmented_;
  if (!segment_in_order(m, false, r)) return;
  if (t.size + m.length > 4 || (t.size_known && t.size + m.length > t.expected)) {
    r = canopen::sdo_abort(t.index, t.subindex, canopen::kAbortLengthMismatch);
    t.active = false;
    return;
  }
  for (std::size_t i = 0; i < m.length; ++i) t.bytes[t.size + i] = m.data[i];
  t.size += m.length;
  r = canopen::sdo_segment(canopen::SdoCommand::kDownloadSegmentResponse, t.toggle);
  t.toggle = !t.toggle;
  if (!m.last) return;
  t.active = false;
  // The whole value is in: written now, or the last segment is answered with the abort.
  std::uint32_t abort = 0;
  if ((t.size_known && t.size != t.expected) || t.size == 0) {
    abort = canopen::kAbortLengthMismatch;
  } else {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < t.size; ++i) v |= std::uint32_t{t.bytes[i]} << (8 * i);
    abort = sdo_write(t.index, t.subindex, v, static_cast<std::uint8_t>(t.size), out);
  }
  if (abort != 0) r = canopen::sdo_abort(t.index, t.subindex, abort);
}

const std::string* Cia402DriveEmulator::string_object(std::uint16_t index) const noexcept {
  switch (index) {
    case 0x1008:
      return &options_.device_name;
    case 0x1009:
      return &options_.hardware_version;
    case 0x100A:
      return &options_.software_version;
    default:
      return nullptr;
  }
}

std::uint32_t Cia402DriveEmulator::sdo_read(std::uint16_t index, std::uint8_t sub,
                                            std::uint32_t& value,
                                            std::uint8_t& size) const noexcept {
  const auto var = [&](std::uint32_t v, std::uint8_t bytes) -> std::uint32_t {
    if (sub != 0) return canopen::kAbortNoSubindex;
    value = v;
    size = bytes;
    return 0;
  };
  if ((index >= cia402::kRpdoCommunication && index < cia402::kRpdoCommunication + kPdos) ||
      (index >= cia402::kTpdoCommunication && index < cia402::kTpdoCommunication + kPdos)) {
    const bool transmit = index >= cia402::kTpdoCommunication;
    const Pdo& p = (transmit ? tpdos_ : rpdos_)[index & 0x3];
    switch (sub) {
      case 0:
        value = 2;  // highest sub-index supported
        size = kU8;
        return 0;
      case 1:
        value = p.cob_id;
        size = kU32;
        return 0;
      case 2:
        value = p.transmission_type;
        size = kU8;
        return 0;
      default:
        return canopen::kAbortNoSubindex;
    }
  }
  if ((index >= cia402::kRpdoMapping && index < cia402::kRpdoMapping + kPdos) ||
      (index >= cia402::kTpdoMapping && index < cia402::kTpdoMapping + kPdos)) {
    const Pdo& p = (index >= cia402::kTpdoMapping ? tpdos_ : rpdos_)[index & 0x3];
    if (sub == 0) {
      value = p.count;
      size = kU8;
      return 0;
    }
    if (sub > 8) return canopen::kAbortNoSubindex;
    value = p.mapping[sub - 1];
    size = kU32;
    return 0;
  }
  switch (index) {
    case cia402::kDeviceType:
      return var(options_.device_type, kU32);
    case cia402::kErrorRegister:
      return var(error_register_, kU8);
    case cia402::kConsumerHeartbeat:
      if (sub == 0) {
        value = kConsumers;
        size = kU8;
        return 0;
      }
      if (sub > kConsumers) return canopen::kAbortNoSubindex;
      value = consumers_[sub - 1].entry;
      size = kU32;
      return 0;
    case cia402::kProducerHeartbeat:
      return var(producer_ms_, kU16);
    case 0x1018:  // identity: vendor-ID, product code, revision (options), serial = node-ID
      switch (sub) {
        case 0:
          value = 4;
          size = kU8;
          return 0;
        case 1:
        case 2:
        case 3:
        case 4: {
          const std::uint32_t identity[4] = {options_.vendor_id, options_.product_code,
                                             options_.revision, options_.node_id};
          value = identity[sub - 1];
          size = kU32;
          return 0;
        }
        default:
          return canopen::kAbortNoSubindex;
      }
    case cia402::kErrorCodeIndex:
      return var(error_code_, kU16);
    case cia402::kControlwordIndex:
      return var(controlword_, kU16);
    case cia402::kStatuswordIndex:
      return var(sm_.statusword(), kU16);
    case cia402::kModesOfOperation:
      return var(static_cast<std::uint8_t>(requested_mode_), kU8);
    case cia402::kModesOfOperationDisplayIndex:
      return var(static_cast<std::uint8_t>(mode_), kU8);
    case 0x6064:
      return var(static_cast<std::uint32_t>(position_), kU32);
    case 0x606C:
      return var(static_cast<std::uint32_t>(velocity_), kU32);
    case cia402::kTargetTorqueIndex:
      return var(static_cast<std::uint16_t>(target_torque_), kU16);
    case cia402::kMotorRatedTorque:
      return var(rated_mNm_, kU32);
    case cia402::kQuickStopOptionCode:
      return var(static_cast<std::uint16_t>(quick_stop_option_), kU16);
    case cia402::kDisableOperationOptionCode:
      return var(static_cast<std::uint16_t>(disable_operation_option_), kU16);
    case 0x6077:
      return var(static_cast<std::uint16_t>(torque_actual_), kU16);
    default:
      return canopen::kAbortNoObject;
  }
}

std::uint32_t Cia402DriveEmulator::sdo_write(std::uint16_t index, std::uint8_t sub,
                                             std::uint32_t value, std::uint8_t size,
                                             DriveFrameSink& out) noexcept {
  // A download that names its size must match the object's (CiA 301 abort 06070010h).
  const auto sized = [&](std::uint8_t bytes) { return size == 0 || size == bytes; };
  if (index >= cia402::kRpdoCommunication && index < cia402::kRpdoCommunication + kPdos)
    return sized(sub == 1 ? kU32 : kU8) ? write_pdo_comm(rpdos_[index & 0x3], false, sub, value)
                                        : canopen::kAbortLengthMismatch;
  if (index >= cia402::kTpdoCommunication && index < cia402::kTpdoCommunication + kPdos)
    return sized(sub == 1 ? kU32 : kU8) ? write_pdo_comm(tpdos_[index & 0x3], true, sub, value)
                                        : canopen::kAbortLengthMismatch;
  if (index >= cia402::kRpdoMapping && index < cia402::kRpdoMapping + kPdos)
    return sized(sub == 0 ? kU8 : kU32) ? write_pdo_mapping(rpdos_[index & 0x3], false, sub, value)
                                        : canopen::kAbortLengthMismatch;
  if (index >= cia402::kTpdoMapping && index < cia402::kTpdoMapping + kPdos)
    return sized(sub == 0 ? kU8 : kU32) ? write_pdo_mapping(tpdos_[index & 0x3], true, sub, value)
                                        : canopen::kAbortLengthMismatch;

  std::uint32_t abort = 0;
  const auto var = [&](std::uint8_t bytes) {
    if (sub != 0) {
      abort = canopen::kAbortNoSubindex;
    } else if (!sized(bytes)) {
      abort = canopen::kAbortLengthMismatch;
    }
    return abort == 0;
  };
  switch (index) {
    case cia402::kDeviceType:
    case cia402::kErrorRegister:
    case 0x1018:
    case cia402::kErrorCodeIndex:
    case cia402::kStatuswordIndex:
    case cia402::kModesOfOperationDisplayIndex:
    case 0x6064:
    case 0x606C:
    case 0x6077:
      return canopen::kAbortReadOnly;
    case cia402::kConsumerHeartbeat: {
      if (sub == 0) return canopen::kAbortReadOnly;
      if (sub > kConsumers) return canopen::kAbortNoSubindex;
      if (!sized(kU32)) return canopen::kAbortLengthMismatch;
      const std::uint32_t node = (value >> 16) & 0xFF;
      // One consumer time per node (CiA 301: else abort 06040043h).
      for (std::size_t k = 0; k < kConsumers; ++k) {
        const std::uint32_t other = consumers_[k].entry;
        if (k != sub - 1u && (value & 0xFFFF) != 0 && (other & 0xFFFF) != 0 &&
            ((other >> 16) & 0xFF) == node) {
          return canopen::kAbortParameterIncompatible;
        }
      }
      consumers_[sub - 1] = Consumer{value, false, 0};
      return 0;
    }
    case cia402::kProducerHeartbeat:
      if (!var(kU16)) return abort;
      producer_ms_ = static_cast<std::uint16_t>(value);
      return 0;
    case cia402::kControlwordIndex:
      if (!var(kU16)) return abort;
      apply_controlword(static_cast<std::uint16_t>(value), out);
      return 0;
    case cia402::kModesOfOperation: {
      if (!var(kU8)) return abort;
      const auto mode = static_cast<std::int8_t>(value);
      // The emulated drive knows only cyclic synchronous torque (and "no mode").
      if (mode != kModeNone && mode != cia402::kModeCyclicSynchronousTorque) {
        return canopen::kAbortValueRange;
      }
      requested_mode_ = mode;
      if (!options_.defects.mode_stuck) mode_ = mode;
      return 0;
    }
    case cia402::kTargetTorqueIndex:
      if (!var(kU16)) return abort;
      target_torque_ = static_cast<std::int16_t>(value);
      return 0;
    case cia402::kMotorRatedTorque:
      if (!var(kU32)) return abort;
      if (value == 0) return canopen::kAbortValueTooLow;
      rated_mNm_ = value;
      return 0;
    case cia402::kQuickStopOptionCode: {
      if (!var(kU16)) return abort;
      const auto code = static_cast<std::int16_t>(value);
      if (code > 8) return canopen::kAbortValueRange;  // 0..8 defined, negative manufacturer's
      quick_stop_option_ = code;
      return 0;
    }
    case cia402::kDisableOperationOptionCode: {
      if (!var(kU16)) return abort;
      const auto code = static_cast<std::int16_t>(value);
      if (code > 1) return canopen::kAbortValueRange;  // 0..1 defined, negative manufacturer's
      disable_operation_option_ = code;
      return 0;
    }
    default:
      return canopen::kAbortNoObject;
  }
}

std::uint32_t Cia402DriveEmulator::write_pdo_comm(Pdo& p, bool transmit, std::uint8_t sub,
                                                  std::uint32_t value) noexcept {
  switch (sub) {
    case 0:
      return canopen::kAbortReadOnly;
    case 1: {
      if ((value & kCobExtended) != 0 || (value & 0x1FFFF800u) != 0)
        return canopen::kAbortValueRange;  // 11-bit identifiers only
      const bool valid_now = (p.cob_id & kCobInvalid) == 0;
      const bool valid_next = (value & kCobInvalid) == 0;
      // The identifier of an existing (valid) PDO cannot change (CiA 301 §7.5.2.35).
      if (valid_now && valid_next && (value & 0x7FF) != (p.cob_id & 0x7FF))
        return canopen::kAbortValueRange;
      if (valid_next && (value & 0x7FF) == 0) return canopen::kAbortValueRange;
      p.cob_id = value & (kCobInvalid | 0x7FF);  // bit 30 (RTR) is not kept
      return resolve(p, transmit, p.count);
    }
    case 2:
      // RPDO: 0..240 synchronous, 254/255 event-driven. TPDO: 0..240 (the emulator has no event
      // timer and no remote frames, so 252..255 are refused).
      if (value > 240 && (transmit || value < 254)) return canopen::kAbortValueRange;
      p.transmission_type = static_cast<std::uint8_t>(value);
      p.sync_count = 0;
      return 0;
    default:
      return canopen::kAbortNoSubindex;
  }
}

std::uint32_t Cia402DriveEmulator::write_pdo_mapping(Pdo& p, bool transmit, std::uint8_t sub,
                                                     std::uint32_t value) noexcept {
  // CiA 301 mapping procedure: the PDO must be invalid (COB-ID bit 31) and the mapping disabled
  // (sub-index 0 = 0) while entries change.
  if (sub > 8) return canopen::kAbortNoSubindex;
  if (sub == 0) {
    if ((p.cob_id & kCobInvalid) == 0) return canopen::kAbortUnsupportedAccess;
    if (value > 8) return canopen::kAbortValueTooHigh;
    const std::uint32_t abort = resolve(p, transmit, static_cast<std::uint8_t>(value));
    if (abort == 0) p.count = static_cast<std::uint8_t>(value);
    return abort;
  }
  if (p.count != 0) return canopen::kAbortUnsupportedAccess;
  const auto index = static_cast<std::uint16_t>(value >> 16);
  const auto object_sub = static_cast<std::uint8_t>(value >> 8);
  const unsigned bits = value & 0xFF;
  if (const unsigned dummy = dummy_bytes(index); dummy != 0) {
    if (object_sub != 0 || bits != 8 * dummy) return canopen::kAbortNotMappable;
  } else {
    cia402::Object o{};
    if (!find_object(index, object_sub, o)) return canopen::kAbortNotMappable;
    const cia402::ObjectInfo& info = cia402::object_info(o);
    if (info.host_to_drive == transmit || bits != 8u * info.bytes)
      return canopen::kAbortNotMappable;
  }
  p.mapping[sub - 1] = value;
  return 0;
}

std::uint32_t Cia402DriveEmulator::resolve(Pdo& p, bool transmit, std::uint8_t count) noexcept {
  cia402::PdoMap m;
  m.cob_id = p.cob_id & 0x7FF;
  m.number = p.number;
  m.transmit = transmit;
  unsigned offset = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint32_t e = p.mapping[i];
    const auto index = static_cast<std::uint16_t>(e >> 16);
    const auto sub = static_cast<std::uint8_t>(e >> 8);
    if (const unsigned dummy = dummy_bytes(index); dummy != 0) {
      offset += dummy;
    } else {
      cia402::Object o{};
      if (!find_object(index, sub, o)) return canopen::kAbortNotMappable;
      m.entries[m.count++] = {o, static_cast<std::uint8_t>(offset)};
      offset += cia402::object_info(o).bytes;
    }
    if (offset > hal::can::kClassicMaxLength) return canopen::kAbortPdoLength;
  }
  m.length = static_cast<std::uint8_t>(offset);
  p.map = m;
  p.active = (p.cob_id & kCobInvalid) == 0 && count > 0 && m.count > 0;
  return 0;
}

bool Cia402DriveEmulator::sync_apply(std::int64_t /*now_ns*/, DriveFrameSink& out) noexcept {
  if (nmt_ != canopen::NmtState::kOperational) return false;
  ++counters_.syncs;
  if (has_pending_) {
    if (pending_.has(cia402::Object::kControlword)) apply_controlword(pending_.controlword, out);
    if (pending_.has(cia402::Object::kTargetTorque)) target_torque_ = pending_.target_torque;
    pending_.present = 0;
    has_pending_ = false;
  }
  return true;
}

void Cia402DriveEmulator::sync_transmit(DriveFrameSink& out) noexcept {
  if (nmt_ != canopen::NmtState::kOperational) return;
  cia402::ObjectValues v;
  v.controlword = controlword_;
  v.statusword = sm_.statusword();
  v.position_actual = position_;
  v.velocity_actual = velocity_;
  v.torque_actual = torque_actual_;
  v.mode_display = mode_;
  v.error_code = error_code_;
  for (Pdo& p : tpdos_) {
    if (!p.active) continue;
    // Transmission type 0 (acyclic synchronous) and 1: every SYNC; n = 2..240: every n-th.
    if (++p.sync_count < (p.transmission_type == 0 ? 1 : p.transmission_type)) continue;
    p.sync_count = 0;
    send(cia402::encode_pdo(p.map, v), DriveFrameSink::Kind::kReply, out);
    ++counters_.tpdos;
  }
}

void Cia402DriveEmulator::poll(std::int64_t now_ns, DriveFrameSink& out) noexcept {
  if (nmt_ == canopen::NmtState::kBootUp) return;
  if (producer_ms_ > 0 && !heartbeat_muted_ &&
      now_ns - last_heartbeat_ns_ >= std::int64_t{producer_ms_} * 1'000'000) {
    last_heartbeat_ns_ = now_ns;
    send(canopen::encode_heartbeat(options_.node_id, nmt_), DriveFrameSink::Kind::kService, out);
    ++counters_.heartbeats;
  }
  for (Consumer& c : consumers_) {
    const std::int64_t timeout_ns = std::int64_t{c.entry & 0xFFFF} * 1'000'000;
    if (!c.armed || timeout_ns == 0 || now_ns - c.last_ns <= timeout_ns) continue;
    // Heartbeat event (CiA 301 §7.2.8.3.2.1): EMCY 8130h; the error behaviour 1029h:01 = 0
    // takes an operational node to pre-operational; the drive (abort connection option code
    // 6007h = 1, fault signal) stops with a fault if its power stage is on. Monitoring resumes
    // with the next heartbeat.
    c.armed = false;
    out.event(DriveEvent::kHostHeartbeatLost, (c.entry >> 16) & 0xFF);
    if (nmt_ == canopen::NmtState::kOperational) set_nmt(canopen::NmtState::kPreOperational, out);
    const std::uint8_t reg = kErrorRegisterGeneric | kErrorRegisterCommunication;
    if (sm_.power_enabled()) {
      raise_fault(kConsumerHeartbeatError, reg, out);
    } else {
      error_register_ = static_cast<std::uint8_t>(error_register_ | reg);
      emcy(kConsumerHeartbeatError, out);
    }
  }
}

}  // namespace ctracc::sim
