#pragma once
// The plan of a SocketCAN joint bus, computed from its options without touching a CAN
// interface: every check of the options (node-IDs, timeouts, PDO maps, MIT ranges), the CAN-ID
// claims per interface (a collision is a configuration error naming both owners), the table
// that maps a received CAN-ID to its joint and meaning, the kernel receive filters, and the
// worst-case bus load per interface. The config module calls plan_bus() to check a
// configuration; SocketCanBus is built from the same plan, so the two cannot disagree.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ctracc/hal/bus_load.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/socketcan_options.hpp"

namespace ctracc::hal {

/// What a frame received with a given CAN-ID is.
enum class FrameKind : std::uint8_t {
  kNone,         ///< nobody's: counted as malformed
  kTpdo,         ///< TPDO number `pdo` (0-based) of a CiA 402 joint
  kEmcy,         ///< CiA 301 EMCY of a CiA 402 joint
  kHeartbeat,    ///< CiA 301 heartbeat (or boot-up) of a CiA 402 joint
  kSdoResponse,  ///< CiA 301 SDO server -> client of a CiA 402 joint
  kMitReply,     ///< an MIT reply to this master id: the joint is named by the reply's byte 0
};

/// One entry of an interface's dispatch table (indexed by the 11-bit CAN-ID).
struct DispatchEntry {
  FrameKind kind = FrameKind::kNone;
  std::uint8_t pdo = 0;     ///< kTpdo: 0..3
  std::uint16_t joint = 0;  ///< index into BusPlan::joints (not for kMitReply)
};

/// One CAN interface of the bus.
struct InterfacePlan {
  static constexpr std::int16_t kNoMotor = -1;
  std::string name;
  SocketCanInterfaceOptions options;  ///< the configured entry, or the defaults
  bool has_cia402 = false;            ///< needs SYNC and the host heartbeat
  std::vector<DispatchEntry> by_id = std::vector<DispatchEntry>(2048);
  /// MIT motor CAN-ID -> joint index, kNoMotor where none.
  std::array<std::int16_t, 256> mit_by_motor = make_no_motors();
  std::vector<std::uint32_t> receive_ids;  ///< every CAN-ID with a dispatch entry (filters)
  BusLoadCheck load;                       ///< worst case at the loop rate

  static std::array<std::int16_t, 256> make_no_motors() noexcept {
    std::array<std::int16_t, 256> a{};
    a.fill(kNoMotor);
    return a;
  }
};

/// One joint of the bus.
struct JointPlan {
  SocketCanJointOptions options;  ///< name filled in ("jointN" where the config had none)
  std::size_t interface = 0;      ///< index into BusPlan::interfaces
  std::string where;              ///< "joint 'j1' (node 3 on can0)", for every message
  // CiA 402 only:
  std::vector<protocol::cia402::PdoMap> rpdos, tpdos;
  bool velocity_mapped = false;    ///< else velocity is derived from position
  bool torque_mapped = false;      ///< else no torque feedback (NaN)
  double heartbeat_timeout_s = 0;  ///< 0: the drive's heartbeat is not watched
};

struct BusPlan {
  SocketCanBusOptions options;
  std::vector<InterfacePlan> interfaces;  ///< in order of first appearance among the joints
  std::vector<JointPlan> joints;          ///< in JointState order
};

/// Checks `options` and plans the bus. Throws HalError naming the joint, node and interface at
/// fault (or both owners of a CAN-ID). A bus load over options.max_bus_utilization is not an
/// error here: it is reported in InterfacePlan::load (SocketCanBus::start() refuses it).
BusPlan plan_bus(SocketCanBusOptions options);

/// "joint 'NAME' (node N on IFACE)" or "(MIT motor N on IFACE)".
std::string describe_joint_location(const SocketCanJointOptions& joint);

}  // namespace ctracc::hal
