#include "ctracc/hal/socketcan_bus.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>

#include "ctracc/hal/can/socketcan_transport.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/protocol/cia402_state.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/hal/protocol/sync.hpp"

namespace ctracc::hal {

namespace co = protocol::canopen;
namespace ds = protocol::cia402;
namespace mit = protocol::mit;
using protocol::DecodeStatus;

namespace {

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t to_ns(double s) noexcept {
  return static_cast<std::int64_t>(std::llround(s * 1e9));
}

std::string hex(std::uint32_t v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%0*Xh", digits, v);
  return buf;
}

std::string object_name(std::uint16_t index, std::uint8_t sub) {
  return hex(index, 4) + ":" + hex(sub, 2).substr(0, 2);
}

// Dispatch entries: joint index << 3 | kind.
enum Kind : std::int32_t { kTpdo0 = 0, kEmcy = 4, kHeartbeat = 5, kSdoResponse = 6, kMitReply = 7 };
constexpr std::int32_t kNoEntry = -1;
constexpr std::int32_t kMitAnyJoint = 0x7FFFFFF;  // joint found from the reply's motor id

std::uint16_t heartbeat_ms(double s) {
  const long ms = std::lround(s * 1000.0);
  return static_cast<std::uint16_t>(std::clamp<long>(ms, 1, 65535));
}

// Where "disable operation" (transition 5) leads, or the state a drive is in until it has
// done it (605Ch = 1 slows down in Operation enabled first).
bool leaves_operation(ds::State s) noexcept {
  return s == ds::State::kSwitchedOn || s == ds::State::kOperationEnabled;
}

// One step of the power state machine toward Operation enabled (powered) or toward Switched on
// (unpowered: the drive is configured and ready, the power stage off, the brake closed).
std::uint16_t controlword_toward(ds::State s, std::uint16_t previous, bool allow_fault_reset,
                                 bool powered) noexcept {
  if (!powered) {
    if (s == ds::State::kSwitchedOn || s == ds::State::kOperationEnabled)
      return ds::cw::kDisableOperation;                              // 5 (or stay)
    if (s == ds::State::kReadyToSwitchOn) return ds::cw::kSwitchOn;  // 3, not on to 4
  }
  return ds::next_controlword(s, previous, allow_fault_reset);
}

}  // namespace

const char* to_string(DriveProtocol protocol) noexcept {
  switch (protocol) {
    case DriveProtocol::kCia402:
      return "cia402";
    case DriveProtocol::kMit:
      return "mit";
  }
  return "unknown";
}

struct SocketCanBus::Interface {
  std::string name;
  SocketCanInterfaceOptions options;
  std::size_t transport_index = 0;
  bool has_cia = false;
  std::vector<std::int32_t> by_id = std::vector<std::int32_t>(2048, kNoEntry);
  std::array<std::int32_t, 256> mit_by_motor{};
  std::vector<std::uint32_t> filter_ids;
};

struct SocketCanBus::Joint {
  SocketCanJointOptions o;
  std::size_t index = 0;
  std::size_t iface = 0;
  protocol::JointScaling scaling;
  double rated_Nm = 0.0;
  // CiA 402 process data.
  std::array<ds::PdoMap, 4> rpdo{}, tpdo{};
  std::size_t n_rpdo = 0, n_tpdo = 0;
  bool velocity_mapped = false, torque_mapped = false;
  std::int64_t heartbeat_timeout_ns = 0;
  // Runtime (loop thread, or start()).
  ds::ObjectValues values;
  std::uint16_t controlword = ds::cw::kDisableVoltage;
  std::uint32_t emcy_code = 0;
  bool restarted = false, not_operational = false, boot_seen = false;
  // request_fault_reset(): on the way back to Operation Enabled until this time (0 = not).
  std::int64_t recover_until_ns = 0;
  // request_power(): false = held in Switched on (disable operation), its brake closed.
  bool powered = true;
  // The way back to Operation enabled may reset a fault (request_fault_reset), or not (power on).
  bool reset_allowed = true;
  std::int64_t last_heartbeat_ns = 0;
  bool position_fresh = false, velocity_fresh = false, torque_fresh = false;
  std::int64_t position_stamp_ns = 0;
  double q = 0.0, dq = 0.0, tau = std::numeric_limits<double>::quiet_NaN();
  std::int64_t stamp_ns = 0;
  double q_prev = 0.0;
  std::int64_t stamp_prev_ns = 0;
  bool have_prev = false;
  std::uint32_t tpdo_seen = 0;  // bit per TPDO received since the last reset (start-up)
  bool sdo_pending = false, sdo_done = false;
  co::SdoMessage sdo_reply;
  // MIT.
  mit::PositionUnwrapper unwrap;
  double mit_q = 0.0, mit_dq = 0.0, mit_tau = 0.0;
};

std::string SocketCanBus::where(const Joint& j) const {
  const bool cia = j.o.protocol == DriveProtocol::kCia402;
  return "joint '" + j.o.name + "' (" + (cia ? "node " : "MIT motor ") +
         std::to_string(j.o.node_id) + " on " + j.o.interface + ")";
}

SocketCanBus::SocketCanBus(Options options) : SocketCanBus(std::move(options), nullptr, nullptr) {}

SocketCanBus::SocketCanBus(Options options, std::unique_ptr<can::CanTransport> transport,
                           Clock clock)
    : options_(std::move(options)),
      transport_(std::move(transport)),
      clock_(clock != nullptr ? clock : &monotonic_ns) {
  build();
}

SocketCanBus::~SocketCanBus() {
  stop();
}

void SocketCanBus::build() {
  const Options& o = options_;
  if (o.joints.empty()) throw HalError("SocketCAN bus: no joints configured");
  if (o.joints.size() > 255) throw HalError("SocketCAN bus: more than 255 joints");
  if (!co::is_valid_node_id(o.host_node_id)) {
    throw HalError("SocketCAN bus: host_node_id " + std::to_string(o.host_node_id) +
                   " must be 1..127");
  }
  if (!(o.response_timeout_s > 0) || !(o.enable_timeout_s > 0)) {
    throw HalError("SocketCAN bus: response_timeout_s and enable_timeout_s must be > 0");
  }
  if (!(o.loop_rate_hz > 0)) throw HalError("SocketCAN bus: loop_rate_hz must be > 0");
  if (o.host_heartbeat_period_s < 0) throw HalError("SocketCAN bus: host_heartbeat_period_s < 0");

  // Per interface: who uses which CAN-ID (collisions are configuration errors).
  std::map<std::string, std::map<std::uint32_t, std::string>> ids;
  const auto claim = [&](const std::string& iface, std::uint32_t id, const std::string& owner,
                         bool shared) {
    auto& m = ids[iface];
    auto [it, inserted] = m.emplace(id, owner);
    if (!inserted && !(shared && it->second == owner)) {
      std::string msg = "SocketCAN bus: CAN-ID " + hex(id, 3) + " on " + iface + " is used by " +
                        it->second + " and by " + owner;
      if (id == co::kNmtId) {
        // 0x000 is also the default MIT master id.
        msg += " (an MIT reply there would be an NMT command to every CANopen drive on " + iface +
               "; give the MIT joints another master_id or their own interface)";
      }
      throw HalError(msg);
    }
  };

  for (std::size_t k = 0; k < o.joints.size(); ++k) {
    auto j = std::make_unique<Joint>();
    j->o = o.joints[k];
    j->index = k;
    if (j->o.name.empty()) j->o.name = "joint" + std::to_string(k + 1);
    const std::string at = where(*j);
    try {
      protocol::validate(j->o.units);
    } catch (const std::invalid_argument& e) {
      throw HalError(at + ": units: " + e.what());
    }
    if (j->o.interface.empty()) throw HalError(at + ": no CAN interface");
    auto it = std::find(interface_names_.begin(), interface_names_.end(), j->o.interface);
    if (it == interface_names_.end()) {
      interface_names_.push_back(j->o.interface);
      auto ifc = std::make_unique<Interface>();
      ifc->name = j->o.interface;
      ifc->options.name = j->o.interface;
      for (const auto& io : o.interfaces) {
        if (io.name == j->o.interface) ifc->options = io;
      }
      ifc->mit_by_motor.fill(kNoEntry);
      ifaces_.push_back(std::move(ifc));
      it = interface_names_.end() - 1;
    }
    j->iface = static_cast<std::size_t>(it - interface_names_.begin());
    Interface& ifc = *ifaces_[j->iface];
    const auto entry = [&](std::uint32_t id, std::int32_t kind) {
      ifc.by_id[id] = static_cast<std::int32_t>(k) << 3 | kind;
      ifc.filter_ids.push_back(id);
    };

    if (j->o.protocol == DriveProtocol::kCia402) {
      const std::uint8_t n = j->o.node_id;
      if (!co::is_valid_node_id(n)) throw HalError(at + ": CANopen node-ID must be 1..127");
      if (n == o.host_node_id) {
        throw HalError(at + ": node-ID equals host_node_id " + std::to_string(o.host_node_id));
      }
      const Cia402Options& c = j->o.cia402;
      if (c.heartbeat_period_s < 0 || c.heartbeat_timeout_s < 0 || c.host_heartbeat_timeout_s < 0) {
        throw HalError(at + ": heartbeat times must be >= 0");
      }
      if (c.host_heartbeat_timeout_s > 0 &&
          !(o.host_heartbeat_period_s > 0 &&
            c.host_heartbeat_timeout_s > o.host_heartbeat_period_s)) {
        throw HalError(at + ": host_heartbeat_timeout_s " +
                       std::to_string(c.host_heartbeat_timeout_s) +
                       " s needs a host heartbeat with a shorter period (host_heartbeat_period_s " +
                       std::to_string(o.host_heartbeat_period_s) + " s)");
      }
      if (c.consumer_subindex == 0) throw HalError(at + ": consumer_subindex must be >= 1");
      if (c.pdo.rpdos.size() > 4 || c.pdo.tpdos.size() > 4) {
        throw HalError(at + ": at most 4 RPDOs and 4 TPDOs");
      }
      std::uint32_t rx_objects = 0, tx_objects = 0;
      try {
        for (const auto& p : c.pdo.rpdos) {
          j->rpdo[j->n_rpdo] = ds::make_pdo_map(p, false, n);
          for (std::size_t e = 0; e < j->rpdo[j->n_rpdo].count; ++e) {
            rx_objects |= ds::ObjectValues::bit(j->rpdo[j->n_rpdo].entries[e].object);
          }
          ++j->n_rpdo;
        }
        for (const auto& p : c.pdo.tpdos) {
          j->tpdo[j->n_tpdo] = ds::make_pdo_map(p, true, n);
          for (std::size_t e = 0; e < j->tpdo[j->n_tpdo].count; ++e) {
            tx_objects |= ds::ObjectValues::bit(j->tpdo[j->n_tpdo].entries[e].object);
          }
          ++j->n_tpdo;
        }
      } catch (const std::invalid_argument& e) {
        throw HalError(at + ": " + e.what());
      }
      using O = ds::Object;
      const auto has = [](std::uint32_t set, O obj) {
        return (set & ds::ObjectValues::bit(obj)) != 0;
      };
      if (!has(rx_objects, O::kControlword) || !has(rx_objects, O::kTargetTorque)) {
        throw HalError(at + ": the RPDOs must map controlword (6040h) and target torque (6071h)");
      }
      if (!has(tx_objects, O::kStatusword) || !has(tx_objects, O::kPositionActual)) {
        throw HalError(at + ": the TPDOs must map statusword (6041h) and position actual (6064h)");
      }
      j->velocity_mapped = has(tx_objects, O::kVelocityActual);
      j->torque_mapped = has(tx_objects, O::kTorqueActual);
      j->heartbeat_timeout_ns = c.heartbeat_period_s > 0
                                    ? to_ns(c.heartbeat_timeout_s > 0 ? c.heartbeat_timeout_s
                                                                      : 2.5 * c.heartbeat_period_s)
                                    : 0;

      const std::string& owner = at;
      claim(ifc.name, co::kNmtId, "NMT", true);
      claim(ifc.name, co::kSyncId, "SYNC", true);
      claim(ifc.name, co::kHeartbeatBase + o.host_node_id, "the host heartbeat", true);
      claim(ifc.name, co::kEmcyBase + n, owner + " EMCY", false);
      claim(ifc.name, co::kSdoResponseBase + n, owner + " SDO", false);
      claim(ifc.name, co::kSdoRequestBase + n, owner + " SDO", false);
      claim(ifc.name, co::kHeartbeatBase + n, owner + " heartbeat", false);
      for (std::size_t p = 0; p < j->n_rpdo; ++p)
        claim(ifc.name, j->rpdo[p].cob_id, owner + " RPDO", false);
      for (std::size_t p = 0; p < j->n_tpdo; ++p) {
        claim(ifc.name, j->tpdo[p].cob_id, owner + " TPDO", false);
        entry(j->tpdo[p].cob_id, kTpdo0 + static_cast<std::int32_t>(p));
      }
      entry(co::kEmcyBase + n, kEmcy);
      entry(co::kHeartbeatBase + n, kHeartbeat);
      entry(co::kSdoResponseBase + n, kSdoResponse);
      ifc.has_cia = true;
    } else {
      const std::uint8_t n = j->o.node_id;
      if (n == 0) throw HalError(at + ": MIT motor CAN-ID must be 1..255");
      try {
        mit::validate(j->o.mit.ranges);
      } catch (const std::invalid_argument& e) {
        throw HalError(at + ": " + e.what());
      }
      const std::uint32_t master = j->o.mit.master_id;
      if (master > can::kStandardIdMask) throw HalError(at + ": master_id exceeds 11 bits");
      if (master == n) throw HalError(at + ": master_id equals the motor CAN-ID");
      if (ifc.mit_by_motor[n] != kNoEntry)
        throw HalError(at + ": two MIT joints with motor CAN-ID " + std::to_string(n));
      ifc.mit_by_motor[n] = static_cast<std::int32_t>(k);
      claim(ifc.name, n, at + " command", false);
      claim(ifc.name, master, "MIT replies to master " + hex(master, 3), true);
      if (ifc.by_id[master] == kNoEntry) {
        ifc.by_id[master] = kMitAnyJoint << 3 | kMitReply;
        ifc.filter_ids.push_back(master);
      }
    }
    joints_.push_back(std::move(j));
  }

  if (transport_) {
    for (auto& ifc : ifaces_) {
      bool found = false;
      for (std::size_t t = 0; t < transport_->interface_count(); ++t) {
        if (transport_->interface_name(t) == ifc->name) {
          ifc->transport_index = t;
          found = true;
        }
      }
      if (!found)
        throw HalError("SocketCAN bus: the transport has no interface '" + ifc->name + "'");
    }
  }

  // Frame buffers sized once: every command frame of a tick plus SYNC and heartbeat per
  // interface, and room to drain a few ticks of feedback per call.
  tx_.resize(joints_.size() * 6 + ifaces_.size() * 3 + 8);
  rx_.resize(std::max<std::size_t>(256, joints_.size() * 16));
}

std::vector<BusLoadCheck> SocketCanBus::estimate_bus_load(const Options& o) {
  std::vector<std::string> names;
  std::vector<std::vector<ScheduledFrame>> sched;
  std::vector<double> bitrate;
  std::vector<bool> has_cia;
  for (std::size_t k = 0; k < o.joints.size(); ++k) {
    const SocketCanJointOptions& j = o.joints[k];
    auto it = std::find(names.begin(), names.end(), j.interface);
    if (it == names.end()) {
      names.push_back(j.interface);
      sched.emplace_back();
      double b = 1e6;
      for (const auto& io : o.interfaces) {
        if (io.name == j.interface) b = io.bitrate_bps;
      }
      bitrate.push_back(b);
      has_cia.push_back(false);
      it = names.end() - 1;
    }
    const auto i = static_cast<std::size_t>(it - names.begin());
    auto& s = sched[i];
    if (j.protocol == DriveProtocol::kCia402) {
      has_cia[i] = true;
      try {
        for (const auto& p : j.cia402.pdo.rpdos) {
          s.push_back({ds::make_pdo_map(p, false, j.node_id).length, false, 1.0});
        }
        for (const auto& p : j.cia402.pdo.tpdos) {
          s.push_back({ds::make_pdo_map(p, true, j.node_id).length, false, 1.0});
        }
      } catch (const std::invalid_argument& e) {
        throw HalError("joint '" + j.name + "': " + e.what());
      }
      if (j.cia402.heartbeat_period_s > 0) {
        s.push_back({1, false, 1.0 / (j.cia402.heartbeat_period_s * o.loop_rate_hz)});
      }
    } else {
      s.push_back({8, false, 1.0});  // command
      s.push_back({6, false, 1.0});  // reply
    }
  }
  std::vector<BusLoadCheck> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (has_cia[i]) {
      sched[i].push_back({0, false, 1.0});  // SYNC
      if (o.host_heartbeat_period_s > 0) {
        sched[i].push_back({1, false, 1.0 / (o.host_heartbeat_period_s * o.loop_rate_hz)});
      }
    }
    out.push_back(
        check_bus_load(names[i], sched[i], bitrate[i], o.loop_rate_hz, o.max_bus_utilization));
  }
  return out;
}

void SocketCanBus::open_transport() {
  if (transport_) return;
  can::SocketCanTransport::Options t;
  t.receive_buffer_bytes = options_.receive_buffer_bytes;
  t.kernel_timestamps = options_.kernel_timestamps;
  for (std::size_t i = 0; i < ifaces_.size(); ++i) {
    Interface& ifc = *ifaces_[i];
    can::SocketCanInterface si;
    si.name = ifc.name;
    for (std::uint32_t id : ifc.filter_ids) si.filters.push_back({id, can::kStandardIdMask, false});
    t.fd_frames = t.fd_frames || ifc.options.fd_frames;
    t.interfaces.push_back(std::move(si));
    ifc.transport_index = i;
  }
  transport_ = std::make_unique<can::SocketCanTransport>(std::move(t));
}

void SocketCanBus::send_or_throw(const can::CanFrame& frame, const std::string& context) {
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(&frame, 1));
  if (r.sent != 1) {
    ++send_errors_;
    throw HalError(context + ": could not send " + hex(frame.id, 3) + " (" +
                   can::to_string(r.status) + ")");
  }
  ++frames_sent_;
}

void SocketCanBus::pump(std::int64_t timeout_ns) noexcept {
  transport_->wait_readable(timeout_ns);
  for (;;) {
    const can::ReceiveResult r = transport_->receive(rx_);
    const std::int64_t now = clock_();
    for (std::size_t k = 0; k < r.received; ++k) dispatch(rx_[k], now);
    if (!r.more) break;
  }
}

void SocketCanBus::maybe_send_heartbeat(std::int64_t now, can::CanFrame* out,
                                        std::size_t& n) noexcept {
  if (!(options_.host_heartbeat_period_s > 0)) return;
  if (last_heartbeat_ns_ != 0 &&
      now - last_heartbeat_ns_ < to_ns(options_.host_heartbeat_period_s)) {
    return;
  }
  last_heartbeat_ns_ = now;
  for (std::size_t i = 0; i < ifaces_.size(); ++i) {
    if (!ifaces_[i]->has_cia) continue;
    can::CanFrame f = co::encode_heartbeat(options_.host_node_id, co::NmtState::kOperational);
    f.interface = static_cast<std::uint8_t>(ifaces_[i]->transport_index);
    out[n++] = f;
  }
}

std::uint32_t SocketCanBus::sdo(Joint& j, const co::SdoMessage& request, const char* what) {
  const std::string context =
      where(j) + ": SDO " +
      (request.command == co::SdoCommand::kUploadRequest ? "read " : "write ") +
      object_name(request.index, request.subindex) +
      (request.command == co::SdoCommand::kDownloadRequest ? " = " + std::to_string(request.value)
                                                           : std::string()) +
      " (" + what + ")";
  j.sdo_pending = true;
  j.sdo_done = false;
  can::CanFrame f = co::encode_sdo_request(j.o.node_id, request);
  f.interface = static_cast<std::uint8_t>(ifaces_[j.iface]->transport_index);
  send_or_throw(f, context);
  const std::int64_t deadline = clock_() + to_ns(options_.response_timeout_s);
  for (;;) {
    const std::int64_t now = clock_();
    std::size_t n = 0;
    maybe_send_heartbeat(now, tx_.data(), n);
    if (n > 0) frames_sent_ += transport_->send(std::span<const can::CanFrame>(tx_.data(), n)).sent;
    if (j.sdo_done) break;
    if (now >= deadline) {
      j.sdo_pending = false;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%g s", options_.response_timeout_s);
      throw HalError(context + ": no answer within " + buf);
    }
    pump(std::min<std::int64_t>(deadline - now, 5'000'000));
  }
  j.sdo_pending = false;
  const co::SdoMessage& r = j.sdo_reply;
  if (r.command == co::SdoCommand::kAbort) {
    throw HalError(context + ": aborted by the drive with " + hex(r.value, 8) + " (" +
                   co::abort_code_text(r.value) + ")");
  }
  const bool upload = request.command == co::SdoCommand::kUploadRequest;
  if ((upload && r.command != co::SdoCommand::kUploadResponse) ||
      (!upload && r.command != co::SdoCommand::kDownloadResponse)) {
    throw HalError(context + ": unexpected SDO answer");
  }
  return r.value;
}

void SocketCanBus::dispatch(const can::CanFrame& f, std::int64_t now) noexcept {
  ++frames_received_;
  if (f.interface >= transport_->interface_count() || f.is_extended() ||
      f.id > can::kStandardIdMask) {
    ++malformed_;
    return;
  }
  // Map the transport interface back to ours.
  Interface* ifc = nullptr;
  for (auto& i : ifaces_) {
    if (i->transport_index == f.interface) ifc = i.get();
  }
  if (ifc == nullptr) {
    ++malformed_;
    return;
  }
  const std::int32_t e = ifc->by_id[f.id];
  if (e == kNoEntry) {
    ++malformed_;  // unknown identifier
    return;
  }
  const std::int32_t kind = e & 7;
  const std::int64_t stamp = f.stamp_ns != 0 ? f.stamp_ns : now;

  if (kind == kMitReply) {
    if (f.len < 1) {
      ++malformed_;
      return;
    }
    const std::int32_t jk = ifc->mit_by_motor[f.data[0]];
    if (jk == kNoEntry) {
      ++malformed_;
      return;
    }
    Joint& j = *joints_[static_cast<std::size_t>(jk)];
    mit::Reply r;
    if (mit::decode_reply(f, j.o.mit.master_id, j.o.mit.ranges, r) != DecodeStatus::kOk) {
      ++malformed_;
      return;
    }
    if (j.position_fresh) ++late_replies_;
    j.mit_q = j.unwrap.update(r.position_code, j.o.mit.ranges);
    j.mit_dq = r.velocity_rad_s;
    j.mit_tau = r.torque_Nm;
    j.position_fresh = j.velocity_fresh = j.torque_fresh = true;
    j.position_stamp_ns = stamp;
    return;
  }

  Joint& j = *joints_[static_cast<std::size_t>(e >> 3)];
  switch (kind) {
    case kEmcy: {
      std::uint8_t node = 0;
      co::EmcyMessage m;
      if (co::decode_emcy(f, node, m) != DecodeStatus::kOk) {
        ++malformed_;
        return;
      }
      j.emcy_code = m.error_code;  // 0000h: error reset / no error
      // A new error while recovering: the recovery has failed, report it at once.
      if (m.error_code != 0) j.recover_until_ns = 0;
      return;
    }
    case kHeartbeat: {
      std::uint8_t node = 0;
      co::NmtState s{};
      if (co::decode_heartbeat(f, node, s) != DecodeStatus::kOk) {
        ++malformed_;
        return;
      }
      j.last_heartbeat_ns = stamp;
      if (s == co::NmtState::kBootUp) {
        j.boot_seen = true;
        if (started_) j.restarted = true;
      } else if (started_) {
        j.not_operational = s != co::NmtState::kOperational;
      }
      return;
    }
    case kSdoResponse: {
      std::uint8_t node = 0;
      co::SdoMessage m;
      if (co::decode_sdo_response(f, node, m) != DecodeStatus::kOk) {
        ++malformed_;
        return;
      }
      if (j.sdo_pending && !j.sdo_done) {
        j.sdo_reply = m;
        j.sdo_done = true;
      } else {
        ++late_replies_;
      }
      return;
    }
    default: {
      const ds::PdoMap& map = j.tpdo[static_cast<std::size_t>(kind - kTpdo0)];
      ds::ObjectValues v = j.values;
      v.present = 0;
      if (ds::decode_pdo(map, f, v) != DecodeStatus::kOk) {
        ++malformed_;
        return;
      }
      const std::uint32_t present = v.present;
      v.present |= j.values.present;
      j.values = v;
      j.tpdo_seen |= 1u << (kind - kTpdo0);
      if ((present & ds::ObjectValues::bit(ds::Object::kPositionActual)) != 0) {
        if (j.position_fresh) ++late_replies_;
        j.position_fresh = true;
        j.position_stamp_ns = stamp;
      }
      if ((present & ds::ObjectValues::bit(ds::Object::kVelocityActual)) != 0)
        j.velocity_fresh = true;
      if ((present & ds::ObjectValues::bit(ds::Object::kTorqueActual)) != 0) j.torque_fresh = true;
      return;
    }
  }
}

void SocketCanBus::start_cia402(Joint& j) {
  const std::string at = where(j);
  const Cia402Options& c = j.o.cia402;
  const std::uint8_t n = j.o.node_id;
  const auto iface = static_cast<std::uint8_t>(ifaces_[j.iface]->transport_index);
  const auto nmt = [&](co::NmtCommand cmd) {
    can::CanFrame f = co::encode_nmt(cmd, n);
    f.interface = iface;
    send_or_throw(f, at + ": NMT " + co::to_string(cmd));
  };

  if (c.reset_communication) {
    j.boot_seen = false;
    nmt(co::NmtCommand::kResetCommunication);
    const std::int64_t deadline = clock_() + to_ns(options_.response_timeout_s);
    while (!j.boot_seen) {
      const std::int64_t now = clock_();
      if (now >= deadline)
        throw HalError(at + ": no boot-up message after NMT reset communication");
      pump(std::min<std::int64_t>(deadline - now, 5'000'000));
    }
  }
  nmt(co::NmtCommand::kEnterPreOperational);

  // Every node must answer: the device type is mandatory (CiA 301 1000h).
  const std::uint32_t device_type = sdo(j, co::sdo_upload(ds::kDeviceType, 0), "device type");
  if (c.check_device_type && (device_type & 0xFFFF) != ds::kDeviceProfile402) {
    throw HalError(at + ": device type " + hex(device_type, 8) +
                   " does not name the CiA 402 drive profile (low word 0192h)");
  }
  sdo(j,
      co::sdo_download(ds::kModesOfOperation, 0,
                       static_cast<std::uint8_t>(ds::kModeCyclicSynchronousTorque), 1),
      "modes of operation: cyclic synchronous torque");
  const std::uint32_t rated_mNm =
      sdo(j, co::sdo_upload(ds::kMotorRatedTorque, 0), "motor rated torque, mN·m");
  j.rated_Nm = j.o.units.rated_torque_Nm > 0 ? j.o.units.rated_torque_Nm : rated_mNm / 1000.0;
  if (!(j.rated_Nm > 0)) {
    throw HalError(at + ": motor rated torque 6076h is 0 and units.rated_torque_Nm is not set");
  }
  j.scaling = protocol::JointScaling(j.o.units, j.rated_Nm);

  if (c.heartbeat_period_s > 0) {
    sdo(j, co::sdo_download(ds::kProducerHeartbeat, 0, heartbeat_ms(c.heartbeat_period_s), 2),
        "producer heartbeat time, ms");
  }
  if (c.host_heartbeat_timeout_s > 0) {
    const std::uint32_t v =
        std::uint32_t{options_.host_node_id} << 16 | heartbeat_ms(c.host_heartbeat_timeout_s);
    sdo(j, co::sdo_download(ds::kConsumerHeartbeat, c.consumer_subindex, v, 4),
        "consumer heartbeat time of the host, node << 16 | ms");
  }
  if (c.configure_pdos) {
    for (std::size_t p = 0; p < j.n_rpdo + j.n_tpdo; ++p) {
      const ds::PdoMap& map = p < j.n_rpdo ? j.rpdo[p] : j.tpdo[p - j.n_rpdo];
      for (const co::SdoMessage& m : ds::pdo_configuration_sdos(map, 1)) {
        sdo(j, m, "PDO mapping");
      }
    }
  }
  if (c.quick_stop_option_code) {
    sdo(j,
        co::sdo_download(ds::kQuickStopOptionCode, 0,
                         static_cast<std::uint16_t>(*c.quick_stop_option_code), 2),
        "quick stop option code 605Ah");
  }
  if (c.disable_operation_option_code) {
    sdo(j,
        co::sdo_download(ds::kDisableOperationOptionCode, 0,
                         static_cast<std::uint16_t>(*c.disable_operation_option_code), 2),
        "disable operation option code 605Ch");
  }
  // No torque before the drive is enabled.
  sdo(j, co::sdo_download(ds::kTargetTorqueIndex, 0, 0, 2), "target torque 0");
  nmt(co::NmtCommand::kStart);

  // Power state machine to Operation Enabled (CiA 402), with fault reset if allowed.
  const std::int64_t deadline = clock_() + to_ns(options_.enable_timeout_s);
  std::uint16_t last = ds::cw::kDisableVoltage;
  for (;;) {
    const auto sw =
        static_cast<std::uint16_t>(sdo(j, co::sdo_upload(ds::kStatuswordIndex, 0), "statusword"));
    const ds::State s = ds::state_from_statusword(sw);
    if (s == (options_.enable_at_start ? ds::State::kOperationEnabled : ds::State::kSwitchedOn))
      break;
    if (s == ds::State::kFault && !c.fault_reset) {
      std::uint32_t code = 0;
      try {
        code = sdo(j, co::sdo_upload(ds::kErrorCodeIndex, 0), "error code");
      } catch (const HalError&) {
      }
      throw HalError(at + ": drive is in Fault (statusword " + hex(sw, 4) +
                     ", error code 603Fh = " + hex(code, 4) +
                     "); set cia402.fault_reset to reset it at start");
    }
    if (clock_() >= deadline) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%g s", options_.enable_timeout_s);
      throw HalError(at + ": not in " +
                     (options_.enable_at_start ? "Operation enabled" : "Switched on") + " after " +
                     buf + " (state " + ds::to_string(s) + ", statusword " + hex(sw, 4) + ")");
    }
    const std::uint16_t next = controlword_toward(s, last, c.fault_reset, options_.enable_at_start);
    sdo(j, co::sdo_download(ds::kControlwordIndex, 0, next, 2), "controlword");
    if (next == last) pump(2'000'000);  // the drive is busy (not ready, fault reaction): wait
    last = next;
  }
  j.powered = options_.enable_at_start;
  j.controlword = j.powered ? ds::cw::kEnableOperation : ds::cw::kDisableOperation;
  const auto mode = static_cast<std::int8_t>(
      sdo(j, co::sdo_upload(ds::kModesOfOperationDisplayIndex, 0), "modes of operation display"));
  if (mode != ds::kModeCyclicSynchronousTorque) {
    throw HalError(at + ": modes of operation display 6061h is " + std::to_string(mode) +
                   ", not 10 (cyclic synchronous torque)");
  }
  j.emcy_code = 0;
  j.restarted = j.not_operational = false;
}

void SocketCanBus::start_mit(Joint& j) {
  const std::string at = where(j);
  const auto iface = static_cast<std::uint8_t>(ifaces_[j.iface]->transport_index);
  j.scaling = protocol::JointScaling(j.o.units, 0.0);
  j.unwrap.reset();
  const auto special = [&](mit::Special s, const char* what) {
    j.position_fresh = false;
    can::CanFrame f = mit::encode_special(j.o.node_id, s);
    f.interface = iface;
    send_or_throw(f, at + ": " + what);
    const std::int64_t deadline = clock_() + to_ns(options_.response_timeout_s);
    while (!j.position_fresh) {
      const std::int64_t now = clock_();
      if (now >= deadline) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%g s", options_.response_timeout_s);
        throw HalError(at + ": no reply to " + what + " within " + buf);
      }
      pump(std::min<std::int64_t>(deadline - now, 5'000'000));
    }
  };
  special(mit::Special::kEnterMotorMode, "enter motor mode");
  if (j.o.mit.set_zero_on_start) {
    special(mit::Special::kSetZero, "set zero");
    j.unwrap.reset();
  }
}

void SocketCanBus::wait_first_feedback() {
  // One SYNC per CANopen interface: every drive answers with its TPDOs; MIT motors answered the
  // start-up commands already (and answer every command).
  std::size_t n = 0;
  for (auto& j : joints_) {
    if (j->o.protocol == DriveProtocol::kCia402) {
      j->position_fresh = false;
      j->tpdo_seen = 0;
    }
  }
  for (const auto& ifc : ifaces_) {
    if (!ifc->has_cia) continue;
    can::CanFrame f = co::encode_sync();
    f.interface = static_cast<std::uint8_t>(ifc->transport_index);
    tx_[n++] = f;
  }
  if (n == 0) return;
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(tx_.data(), n));
  frames_sent_ += r.sent;
  if (r.sent != n)
    throw HalError("SocketCAN bus: could not send SYNC (" + std::string(can::to_string(r.status)) +
                   ")");
  const std::int64_t deadline = clock_() + to_ns(options_.response_timeout_s);
  for (;;) {
    const Joint* missing = nullptr;
    std::size_t pdo = 0;
    for (const auto& j : joints_) {
      if (j->o.protocol != DriveProtocol::kCia402) continue;
      for (std::size_t p = 0; p < j->n_tpdo && missing == nullptr; ++p) {
        if ((j->tpdo_seen & (1u << p)) == 0) {
          missing = j.get();
          pdo = p;
        }
      }
    }
    if (missing == nullptr) break;
    const std::int64_t now = clock_();
    if (now >= deadline) {
      throw HalError(where(*missing) + ": no " + ds::describe(missing->tpdo[pdo]) +
                     " after SYNC; check the drive's PDO mapping and NMT state");
    }
    pump(std::min<std::int64_t>(deadline - now, 5'000'000));
  }
}

void SocketCanBus::start() {
  if (started_) return;
  for (const BusLoadCheck& c : estimate_bus_load(options_)) {
    if (!c.ok) throw HalError("SocketCAN bus: " + c.message);
  }
  load_ = estimate_bus_load(options_);
  open_transport();
  in_start_ = true;
  try {
    // Forget whatever is queued from before (answers to an earlier stop()).
    for (int k = 0; k < 16; ++k) {
      const can::ReceiveResult r = transport_->receive(rx_);
      if (r.received == 0) break;
    }
    last_heartbeat_ns_ = 0;
    for (auto& j : joints_) {
      j->position_fresh = j->velocity_fresh = j->torque_fresh = false;
      j->have_prev = false;
      j->values = {};
      j->emcy_code = 0;
      if (j->o.protocol == DriveProtocol::kCia402) {
        start_cia402(*j);
      } else {
        start_mit(*j);
      }
    }
    wait_first_feedback();
  } catch (...) {
    in_start_ = false;
    shutdown_drives();
    throw;
  }
  in_start_ = false;
  const std::int64_t now = clock_();
  for (auto& j : joints_) j->last_heartbeat_ns = now;
  started_ = true;
}

BusStatus SocketCanBus::read(JointState& state) noexcept {
  if (!started_) return BusStatus::kNotStarted;
  if (state.dof() != joints_.size() || static_cast<std::size_t>(state.q.size()) != joints_.size() ||
      static_cast<std::size_t>(state.dq.size()) != joints_.size() ||
      static_cast<std::size_t>(state.tau.size()) != joints_.size()) {
    return BusStatus::kBusError;
  }
  bool bus_error = false;
  for (;;) {
    const can::ReceiveResult r = transport_->receive(rx_);
    const std::int64_t now = clock_();
    for (std::size_t k = 0; k < r.received; ++k) dispatch(rx_[k], now);
    if (r.status != can::TransportStatus::kOk) bus_error = true;
    if (!r.more) break;
  }
  const std::int64_t now = clock_();
  std::uint64_t error_frames = 0;
  for (const auto& ifc : ifaces_) {
    error_frames += transport_->counters(ifc->transport_index).error_frames;
    if (transport_->link_state(ifc->transport_index) == can::LinkState::kBusOff) bus_error = true;
  }
  bus_errors_.store(error_frames, std::memory_order_relaxed);

  bool partial = false, fault = false;
  for (auto& jp : joints_) {
    Joint& j = *jp;
    const auto k = static_cast<Eigen::Index>(j.index);
    if (!j.position_fresh) partial = true;
    std::uint32_t code = 0;
    if (j.o.protocol == DriveProtocol::kCia402) {
      if (j.position_fresh) {
        j.q = j.scaling.position_rad(j.values.position_actual);
        j.stamp_ns = j.position_stamp_ns;
        if (j.velocity_mapped) {
          if (j.velocity_fresh) j.dq = j.scaling.velocity_rad_s(j.values.velocity_actual);
        } else if (j.have_prev && j.stamp_ns > j.stamp_prev_ns) {
          j.dq = (j.q - j.q_prev) / (static_cast<double>(j.stamp_ns - j.stamp_prev_ns) * 1e-9);
        }
        j.q_prev = j.q;
        j.stamp_prev_ns = j.stamp_ns;
        j.have_prev = true;
      }
      if (j.torque_mapped && j.torque_fresh) j.tau = j.scaling.torque_Nm(j.values.torque_actual);
      const bool heartbeat_lost =
          j.heartbeat_timeout_ns > 0 && now - j.last_heartbeat_ns > j.heartbeat_timeout_ns;
      const std::uint16_t sw = j.values.statusword;
      bool recovering = false;
      if (j.recover_until_ns != 0) {
        // Back: in Operation enabled, or (unpowered) in Switched on with the brake closed.
        const ds::State st = ds::state_from_statusword(sw);
        const bool back = j.emcy_code == 0 && (st == ds::State::kOperationEnabled ||
                                               (!j.powered && st == ds::State::kSwitchedOn));
        // A reboot, a lost heartbeat or NMT state other than Operational cannot be recovered
        // through the RPDO: reported at once.
        // A power-on (request_power) does not reset faults: a drive in Fault is reported.
        const bool unrecoverable =
            j.restarted || heartbeat_lost || j.not_operational ||
            (!j.reset_allowed && (j.emcy_code != 0 || (sw & ds::sw::kFault) != 0));
        if (!back && !unrecoverable && now < j.recover_until_ns) {
          recovering = true;  // on its way: the old fault is not reported again
        } else {
          // Back in operation, or given up (then it reports its fault again): the cyclic
          // controlword is the usual one again.
          j.recover_until_ns = 0;
          j.controlword = j.powered ? ds::cw::kEnableOperation : ds::cw::kDisableOperation;
        }
      }
      if (recovering) {
        code = 0;
      } else if (j.emcy_code != 0) {
        code = j.emcy_code;
      } else if ((sw & ds::sw::kFault) != 0) {
        code = kDriveFaultStatusword;
      } else if (j.restarted) {
        code = kDriveFaultRestarted;
      } else if (heartbeat_lost) {
        code = kDriveFaultHeartbeatLost;
      } else if (j.not_operational) {
        code = kDriveFaultNotOperational;
      } else if (ds::state_from_statusword(sw) != ds::State::kOperationEnabled &&
                 !(!j.powered && leaves_operation(ds::state_from_statusword(sw)))) {
        // Unpowered (request_power(false)), the drive is in Switched on or still in
        // Operation enabled on its way there (605Ch = 1 slows down first): both as asked.
        code = kDriveFaultNotEnabled;
      }
    } else if (j.position_fresh) {
      j.q = j.scaling.mit_position_rad(j.mit_q);
      j.dq = j.scaling.mit_velocity_rad_s(j.mit_dq);
      j.tau = j.scaling.mit_torque_Nm(j.mit_tau);
      j.stamp_ns = j.position_stamp_ns;
    }
    state.q[k] = j.q;
    state.dq[k] = j.dq;
    state.tau[k] = j.tau;
    state.stamp_ns[j.index] = j.stamp_ns;
    state.drive_fault[j.index] = code;
    if (code != 0) fault = true;
    j.position_fresh = j.velocity_fresh = j.torque_fresh = false;
  }
  if (bus_error) return BusStatus::kBusError;
  if (fault) return BusStatus::kDriveFault;
  if (partial) return BusStatus::kPartialFeedback;
  return BusStatus::kOk;
}

BusStatus SocketCanBus::write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept {
  if (!started_) return BusStatus::kNotStarted;
  if (static_cast<std::size_t>(tau.size()) != joints_.size()) return BusStatus::kBusError;
  std::size_t n = 0;
  for (auto& jp : joints_) {
    Joint& j = *jp;
    const auto iface = static_cast<std::uint8_t>(ifaces_[j.iface]->transport_index);
    const double t = tau[static_cast<Eigen::Index>(j.index)];
    if (j.o.protocol == DriveProtocol::kCia402) {
      ds::ObjectValues v;
      if (j.recover_until_ns != 0) {
        // One step of the power state machine per tick, from the last statusword: fault reset
        // (15, only after request_fault_reset), shutdown (2), switch on (3), enable operation
        // (4); no torque on the way.
        j.controlword = controlword_toward(ds::state_from_statusword(j.values.statusword),
                                           j.controlword, j.reset_allowed, j.powered);
      }
      v.controlword = j.controlword;
      v.target_torque = j.recover_until_ns != 0 || !j.powered ? 0 : j.scaling.torque_per_mille(t);
      for (std::size_t p = 0; p < j.n_rpdo; ++p) {
        tx_[n] = ds::encode_pdo(j.rpdo[p], v);
        tx_[n++].interface = iface;
      }
    } else {
      mit::Command c;  // kp = kd = 0: the torque is the controller's
      c.torque_Nm = j.scaling.mit_actuator_torque_Nm(t);
      tx_[n] = mit::encode_command(j.o.node_id, c, j.o.mit.ranges);
      tx_[n++].interface = iface;
    }
  }
  // SYNC after the RPDOs: the drives apply the set-points and sample their feedback on it.
  for (const auto& ifc : ifaces_) {
    if (!ifc->has_cia) continue;
    tx_[n] = co::encode_sync();
    tx_[n++].interface = static_cast<std::uint8_t>(ifc->transport_index);
  }
  maybe_send_heartbeat(clock_(), tx_.data(), n);
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(tx_.data(), n));
  frames_sent_.fetch_add(r.sent, std::memory_order_relaxed);
  if (r.sent != n || r.status != can::TransportStatus::kOk) {
    send_errors_.fetch_add(n - r.sent, std::memory_order_relaxed);
    return BusStatus::kBusError;
  }
  return BusStatus::kOk;
}

void SocketCanBus::shutdown_drives() noexcept {
  if (!transport_) return;
  std::size_t n = 0;
  for (auto& jp : joints_) {
    Joint& j = *jp;
    const auto iface = static_cast<std::uint8_t>(ifaces_[j.iface]->transport_index);
    if (j.o.protocol == DriveProtocol::kCia402) {
      j.controlword = ds::cw::kShutdown;  // Operation enabled -> Ready to switch on (8)
      ds::ObjectValues v;
      v.controlword = ds::cw::kShutdown;
      v.target_torque = 0;
      for (std::size_t p = 0; p < j.n_rpdo; ++p) {
        tx_[n] = ds::encode_pdo(j.rpdo[p], v);
        tx_[n++].interface = iface;
      }
    } else {
      tx_[n] = mit::encode_command(j.o.node_id, mit::Command{}, j.o.mit.ranges);  // zero torque
      tx_[n++].interface = iface;
      tx_[n] = mit::encode_special(j.o.node_id, mit::Special::kExitMotorMode);
      tx_[n++].interface = iface;
    }
  }
  for (const auto& ifc : ifaces_) {
    if (!ifc->has_cia) continue;
    tx_[n] = co::encode_sync();
    tx_[n++].interface = static_cast<std::uint8_t>(ifc->transport_index);
  }
  // The same by SDO, in case the PDOs are not running (drive not operational, mapping failed).
  for (auto& jp : joints_) {
    if (jp->o.protocol != DriveProtocol::kCia402 || n >= tx_.size()) continue;
    tx_[n] = co::encode_sdo_request(
        jp->o.node_id, co::sdo_download(ds::kControlwordIndex, 0, ds::cw::kShutdown, 2));
    tx_[n++].interface = static_cast<std::uint8_t>(ifaces_[jp->iface]->transport_index);
  }
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(tx_.data(), n));
  frames_sent_.fetch_add(r.sent, std::memory_order_relaxed);
  if (r.sent != n) send_errors_.fetch_add(n - r.sent, std::memory_order_relaxed);
}

bool SocketCanBus::request_fault_reset() noexcept {
  if (!started_) return false;
  const std::int64_t until = clock_() + to_ns(options_.enable_timeout_s);
  bool any = false;
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (j.o.protocol != DriveProtocol::kCia402) continue;
    if (j.restarted || j.not_operational) continue;
    j.recover_until_ns = until;
    j.reset_allowed = true;
    any = true;
  }
  return any;
}

bool SocketCanBus::request_power(bool on) noexcept {
  if (!started_) return false;
  for (const auto& jp : joints_)
    if (jp->o.protocol != DriveProtocol::kCia402) return false;
  const std::int64_t until = clock_() + to_ns(options_.enable_timeout_s);
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (j.powered == on) continue;
    j.powered = on;
    if (on) {
      // Switched on -> Operation enabled (transition 4), by the power state machine from
      // wherever the drive is; a drive in Fault stays there (a fault needs `reset`).
      j.recover_until_ns = until;
      j.reset_allowed = false;
    } else if (j.recover_until_ns == 0) {
      j.controlword = ds::cw::kDisableOperation;  // transition 5; 605Ch says how
    }  // else: a fault reset on its way now ends in Switched on (controlword_toward)
  }
  return true;
}

void SocketCanBus::stop() noexcept {
  if (!started_) return;
  started_ = false;
  shutdown_drives();
}

BusCounters SocketCanBus::counters() const noexcept {
  BusCounters c;
  c.frames_sent = frames_sent_.load(std::memory_order_relaxed);
  c.frames_received = frames_received_.load(std::memory_order_relaxed);
  c.malformed_frames = malformed_.load(std::memory_order_relaxed);
  c.send_errors = send_errors_.load(std::memory_order_relaxed);
  c.bus_errors = bus_errors_.load(std::memory_order_relaxed);
  c.late_replies = late_replies_.load(std::memory_order_relaxed);
  return c;
}

std::vector<std::string> SocketCanBus::describe() const {
  std::vector<std::string> lines;
  for (const BusLoadCheck& c : estimate_bus_load(options_)) lines.push_back(c.message);
  for (const auto& jp : joints_) {
    const Joint& j = *jp;
    std::string s = where(j) + ": " + to_string(j.o.protocol);
    if (j.o.protocol == DriveProtocol::kCia402) {
      char buf[64];
      std::snprintf(buf, sizeof buf, ", rated torque %.3f N·m", j.rated_Nm);
      s += buf;
      for (std::size_t p = 0; p < j.n_rpdo; ++p) s += "; " + ds::describe(j.rpdo[p]);
      for (std::size_t p = 0; p < j.n_tpdo; ++p) s += "; " + ds::describe(j.tpdo[p]);
      if (!j.velocity_mapped) s += "; velocity derived from position";
    } else {
      s += ", replies to " + hex(j.o.mit.master_id, 3);
    }
    lines.push_back(s);
  }
  return lines;
}

double SocketCanBus::rated_torque_Nm(std::size_t joint) const {
  if (joint >= joints_.size()) throw HalError("SocketCAN bus: joint index out of range");
  return joints_[joint]->rated_Nm;
}

can::LinkState SocketCanBus::link_state(std::size_t index) const noexcept {
  if (!transport_ || index >= ifaces_.size()) return can::LinkState::kErrorActive;
  return transport_->link_state(ifaces_[index]->transport_index);
}

}  // namespace ctracc::hal
