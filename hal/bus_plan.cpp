#include "ctracc/hal/bus_plan.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <stdexcept>

#include "bus_text.hpp"
#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/nmt.hpp"

namespace ctracc::hal {

namespace canopen = protocol::canopen;
namespace cia402 = protocol::cia402;
namespace mit = protocol::mit;
using detail::hex;

namespace {

// Who uses which CAN-ID, per interface. A shared claim (NMT, SYNC, the host heartbeat, an MIT
// master id) may be made again by the same owner; anything else twice is a collision.
class IdClaims {
 public:
  void claim(const std::string& iface, std::uint32_t id, const std::string& owner, bool shared) {
    auto& m = ids_[iface];
    auto [it, inserted] = m.emplace(id, owner);
    if (inserted || (shared && it->second == owner)) return;
    std::string msg = "SocketCAN bus: CAN-ID " + hex(id, 3) + " on " + iface + " is used by " +
                      it->second + " and by " + owner;
    if (id == canopen::kNmtId) {
      // 0x000 is also the default MIT master id.
      msg += " (an MIT reply there would be an NMT command to every CANopen drive on " + iface +
             "; give the MIT joints another master_id or their own interface)";
    }
    throw HalError(msg);
  }

 private:
  std::map<std::string, std::map<std::uint32_t, std::string>> ids_;
};

void check_bus_options(const SocketCanBusOptions& o) {
  if (o.joints.empty()) throw HalError("SocketCAN bus: no joints configured");
  if (o.joints.size() > 255) throw HalError("SocketCAN bus: more than 255 joints");
  if (!canopen::is_valid_node_id(o.host_node_id)) {
    throw HalError("SocketCAN bus: host_node_id " + std::to_string(o.host_node_id) +
                   " must be 1..127");
  }
  if (!(o.response_timeout_s > 0) || !(o.enable_timeout_s > 0)) {
    throw HalError("SocketCAN bus: response_timeout_s and enable_timeout_s must be > 0");
  }
  if (!(o.loop_rate_hz > 0)) throw HalError("SocketCAN bus: loop_rate_hz must be > 0");
  if (o.host_heartbeat_period_s < 0) throw HalError("SocketCAN bus: host_heartbeat_period_s < 0");
}

void add_entry(InterfacePlan& ifc, std::uint32_t id, DispatchEntry e) {
  ifc.by_id[id] = e;
  ifc.receive_ids.push_back(id);
}

// PDO maps, heartbeat watch, CAN-ID claims and dispatch entries of one CiA 402 joint; its
// cyclic frames go into `schedule` (bus load).
void plan_cia402(const SocketCanBusOptions& o, std::uint16_t k, JointPlan& j, InterfacePlan& ifc,
                 IdClaims& ids, std::vector<ScheduledFrame>& schedule) {
  const std::string& at = j.where;
  const std::uint8_t n = j.options.node_id;
  if (!canopen::is_valid_node_id(n)) throw HalError(at + ": CANopen node-ID must be 1..127");
  if (n == o.host_node_id) {
    throw HalError(at + ": node-ID equals host_node_id " + std::to_string(o.host_node_id));
  }
  const Cia402Options& c = j.options.cia402;
  if (c.heartbeat_period_s < 0 || c.heartbeat_timeout_s < 0 || c.host_heartbeat_timeout_s < 0) {
    throw HalError(at + ": heartbeat times must be >= 0");
  }
  if (c.host_heartbeat_timeout_s > 0 &&
      !(o.host_heartbeat_period_s > 0 && c.host_heartbeat_timeout_s > o.host_heartbeat_period_s)) {
    throw HalError(at + ": host_heartbeat_timeout_s " + std::to_string(c.host_heartbeat_timeout_s) +
                   " s needs a host heartbeat with a shorter period (host_heartbeat_period_s " +
                   std::to_string(o.host_heartbeat_period_s) + " s)");
  }
  if (c.consumer_subindex == 0) throw HalError(at + ": consumer_subindex must be >= 1");
  if (c.pdo.rpdos.size() > 4 || c.pdo.tpdos.size() > 4) {
    throw HalError(at + ": at most 4 RPDOs and 4 TPDOs");
  }
  std::uint32_t rx_objects = 0, tx_objects = 0;
  const auto objects = [](const cia402::PdoMap& m) {
    std::uint32_t set = 0;
    for (std::size_t e = 0; e < m.count; ++e) set |= cia402::ObjectValues::bit(m.entries[e].object);
    return set;
  };
  try {
    for (const auto& p : c.pdo.rpdos) {
      j.rpdos.push_back(cia402::make_pdo_map(p, false, n));
      rx_objects |= objects(j.rpdos.back());
    }
    for (const auto& p : c.pdo.tpdos) {
      j.tpdos.push_back(cia402::make_pdo_map(p, true, n));
      tx_objects |= objects(j.tpdos.back());
    }
  } catch (const std::invalid_argument& e) {
    throw HalError(at + ": " + e.what());
  }
  using O = cia402::Object;
  const auto has = [](std::uint32_t set, O obj) {
    return (set & cia402::ObjectValues::bit(obj)) != 0;
  };
  if (!has(rx_objects, O::kControlword) || !has(rx_objects, O::kTargetTorque)) {
    throw HalError(at + ": the RPDOs must map controlword (6040h) and target torque (6071h)");
  }
  if (!has(tx_objects, O::kStatusword) || !has(tx_objects, O::kPositionActual)) {
    throw HalError(at + ": the TPDOs must map statusword (6041h) and position actual (6064h)");
  }
  j.velocity_mapped = has(tx_objects, O::kVelocityActual);
  j.torque_mapped = has(tx_objects, O::kTorqueActual);
  j.heartbeat_timeout_s =
      c.heartbeat_period_s > 0
          ? (c.heartbeat_timeout_s > 0 ? c.heartbeat_timeout_s : 2.5 * c.heartbeat_period_s)
          : 0.0;

  ids.claim(ifc.name, canopen::kNmtId, "NMT", true);
  ids.claim(ifc.name, canopen::kSyncId, "SYNC", true);
  ids.claim(ifc.name, canopen::kHeartbeatBase + o.host_node_id, "the host heartbeat", true);
  ids.claim(ifc.name, canopen::kEmcyBase + n, at + " EMCY", false);
  ids.claim(ifc.name, canopen::kSdoResponseBase + n, at + " SDO", false);
  ids.claim(ifc.name, canopen::kSdoRequestBase + n, at + " SDO", false);
  ids.claim(ifc.name, canopen::kHeartbeatBase + n, at + " heartbeat", false);
  for (const cia402::PdoMap& m : j.rpdos) {
    ids.claim(ifc.name, m.cob_id, at + " RPDO", false);
    schedule.push_back({m.length, false, 1.0});
  }
  for (std::size_t p = 0; p < j.tpdos.size(); ++p) {
    ids.claim(ifc.name, j.tpdos[p].cob_id, at + " TPDO", false);
    add_entry(ifc, j.tpdos[p].cob_id, {FrameKind::kTpdo, static_cast<std::uint8_t>(p), k});
    schedule.push_back({j.tpdos[p].length, false, 1.0});
  }
  add_entry(ifc, canopen::kEmcyBase + n, {FrameKind::kEmcy, 0, k});
  add_entry(ifc, canopen::kHeartbeatBase + n, {FrameKind::kHeartbeat, 0, k});
  add_entry(ifc, canopen::kSdoResponseBase + n, {FrameKind::kSdoResponse, 0, k});
  if (c.heartbeat_period_s > 0) {
    schedule.push_back({1, false, 1.0 / (c.heartbeat_period_s * o.loop_rate_hz)});
  }
  ifc.has_cia402 = true;
}

void plan_mit(std::uint16_t k, JointPlan& j, InterfacePlan& ifc, IdClaims& ids,
              std::vector<ScheduledFrame>& schedule) {
  const std::string& at = j.where;
  const std::uint8_t n = j.options.node_id;
  if (n == 0) throw HalError(at + ": MIT motor CAN-ID must be 1..255");
  try {
    mit::validate(j.options.mit.ranges);
  } catch (const std::invalid_argument& e) {
    throw HalError(at + ": " + e.what());
  }
  const std::uint32_t master = j.options.mit.master_id;
  if (master > can::kStandardIdMask) throw HalError(at + ": master_id exceeds 11 bits");
  if (master == n) throw HalError(at + ": master_id equals the motor CAN-ID");
  if (ifc.mit_by_motor[n] != InterfacePlan::kNoMotor) {
    throw HalError(at + ": two MIT joints with motor CAN-ID " + std::to_string(n));
  }
  ifc.mit_by_motor[n] = static_cast<std::int16_t>(k);
  ids.claim(ifc.name, n, at + " command", false);
  ids.claim(ifc.name, master, "MIT replies to master " + hex(master, 3), true);
  if (ifc.by_id[master].kind == FrameKind::kNone) {
    add_entry(ifc, master, {FrameKind::kMitReply, 0, 0});
  }
  schedule.push_back({8, false, 1.0});  // command
  schedule.push_back({6, false, 1.0});  // reply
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

std::string describe_joint_location(const SocketCanJointOptions& joint) {
  const bool cia = joint.protocol == DriveProtocol::kCia402;
  return "joint '" + joint.name + "' (" + (cia ? "node " : "MIT motor ") +
         std::to_string(joint.node_id) + " on " + joint.interface + ")";
}

BusPlan plan_bus(SocketCanBusOptions options) {
  check_bus_options(options);
  BusPlan plan;
  plan.options = std::move(options);
  const SocketCanBusOptions& o = plan.options;
  IdClaims ids;
  std::vector<std::vector<ScheduledFrame>> schedules;
  for (std::size_t k = 0; k < o.joints.size(); ++k) {
    JointPlan j;
    j.options = o.joints[k];
    if (j.options.name.empty()) j.options.name = "joint" + std::to_string(k + 1);
    j.where = describe_joint_location(j.options);
    try {
      protocol::validate(j.options.units);
    } catch (const std::invalid_argument& e) {
      throw HalError(j.where + ": units: " + e.what());
    }
    if (j.options.interface.empty()) throw HalError(j.where + ": no CAN interface");
    auto it = std::find_if(plan.interfaces.begin(), plan.interfaces.end(),
                           [&](const InterfacePlan& i) { return i.name == j.options.interface; });
    if (it == plan.interfaces.end()) {
      InterfacePlan ifc;
      ifc.name = j.options.interface;
      ifc.options.name = ifc.name;
      for (const auto& io : o.interfaces) {
        if (io.name == ifc.name) ifc.options = io;
      }
      plan.interfaces.push_back(std::move(ifc));
      schedules.emplace_back();
      it = plan.interfaces.end() - 1;
    }
    j.interface = static_cast<std::size_t>(it - plan.interfaces.begin());
    const auto index = static_cast<std::uint16_t>(k);
    if (j.options.protocol == DriveProtocol::kCia402) {
      plan_cia402(o, index, j, *it, ids, schedules[j.interface]);
    } else {
      plan_mit(index, j, *it, ids, schedules[j.interface]);
    }
    plan.joints.push_back(std::move(j));
  }
  for (std::size_t i = 0; i < plan.interfaces.size(); ++i) {
    InterfacePlan& ifc = plan.interfaces[i];
    auto& s = schedules[i];
    if (ifc.has_cia402) {
      s.push_back({0, false, 1.0});  // SYNC
      if (o.host_heartbeat_period_s > 0) {
        s.push_back({1, false, 1.0 / (o.host_heartbeat_period_s * o.loop_rate_hz)});
      }
    }
    ifc.load =
        check_bus_load(ifc.name, s, ifc.options.bitrate_bps, o.loop_rate_hz, o.max_bus_utilization);
  }
  return plan;
}

}  // namespace ctracc::hal
