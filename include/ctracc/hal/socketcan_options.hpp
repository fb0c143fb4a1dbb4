#pragma once
// Settings of the SocketCAN joint bus: per joint its drive protocol and node, per interface its
// bit rate, and the bus-wide timeouts (docs/CONFIG.md, "hal.socketcan"). Plain data: the config
// module fills them, plan_bus() checks them, SocketCanBus runs them.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/hal/can/interface_info.hpp"
#include "ctracc/hal/protocol/joint_units.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/hal/protocol/pdo.hpp"

namespace ctracc::hal {

enum class DriveProtocol : std::uint8_t { kCia402, kMit };

const char* to_string(DriveProtocol protocol) noexcept;

/// CiA 402 (CANopen) settings of one joint.
struct Cia402Options {
  protocol::cia402::PdoLayout pdo = protocol::cia402::PdoLayout::full();
  /// Write the PDO mapping by SDO at start; false: the drive's stored mapping must equal `pdo`.
  bool configure_pdos = true;
  /// 1000h must name device profile 402 (low 16 bits).
  bool check_device_type = true;
  /// NMT reset communication first and wait for the boot-up message.
  bool reset_communication = false;
  /// A drive found in Fault at start is reset (controlword bit 7 rising edge); else start fails.
  bool fault_reset = false;
  /// Drive heartbeat producer time written to 1017h (0: leave the drive's setting); the host
  /// watches it.
  double heartbeat_period_s = 0.1;
  /// Heartbeat loss is reported after this long without one; 0: 2.5 x heartbeat_period_s.
  double heartbeat_timeout_s = 0.0;
  /// Drive's consumer time for the host heartbeat, written to 1016h:consumer_subindex (0: not
  /// written). The drive stops (its heartbeat-loss reaction) when the host stops producing.
  double host_heartbeat_timeout_s = 0.3;
  std::uint8_t consumer_subindex = 1;
  /// Written to 605Ah / 605Ch at start when set (protocol/cia402_objects.hpp for the codes):
  /// what the drive does on Quick stop, and on leaving Operation enabled (request_power(false)).
  std::optional<std::int16_t> quick_stop_option_code;
  std::optional<std::int16_t> disable_operation_option_code;
};

/// MIT actuator settings of one joint.
struct MitOptions {
  protocol::mit::Ranges ranges;
  std::uint32_t master_id = 0x000;  ///< CAN-ID the actuator replies to
  bool set_zero_on_start = false;   ///< send "set zero" after entering motor mode (moves the zero!)
};

/// One joint's drive.
struct SocketCanJointOptions {
  std::string name;  ///< joint name used in messages
  std::string interface = "can0";
  std::uint8_t node_id = 1;  ///< CANopen node-ID (1..127) or MIT motor CAN-ID (1..255)
  DriveProtocol protocol = DriveProtocol::kCia402;
  protocol::JointUnits units;
  Cia402Options cia402;
  MitOptions mit;
};

/// Settings of one CAN interface (interfaces not listed use the defaults).
struct SocketCanInterfaceOptions {
  std::string name;
  double bitrate_bps = 1e6;  ///< bus-load check; the interface must run at it (checked at start)
  bool fd_frames = false;    ///< open the socket with CAN_RAW_FD_FRAMES
};

struct SocketCanBusOptions {
  std::vector<SocketCanJointOptions> joints;  ///< in JointState order
  std::vector<SocketCanInterfaceOptions> interfaces;
  double loop_rate_hz = 1000.0;           ///< the rate write() is called at (bus-load check)
  double max_bus_utilization = 0.8;       ///< start() fails when the worst-case load exceeds this
  std::uint8_t host_node_id = 127;        ///< the host's own heartbeat: 0x700 + host_node_id
  double host_heartbeat_period_s = 0.05;  ///< 0: no heartbeat (then no consumer timeouts)
  double response_timeout_s = 0.5;        ///< every SDO answer, boot-up, first feedback, MIT reply
  double enable_timeout_s = 2.0;          ///< power state machine to Operation Enabled, per drive
  /// false: start() takes CiA 402 drives only to Switched on (configured, power stage off, their
  /// brakes closed) and they stay unpowered until request_power(true); with brakes, an arm
  /// that is enabled at start with zero torque would fall while the daemon starts.
  bool enable_at_start = true;
  int receive_buffer_bytes = 256 * 1024;
  bool kernel_timestamps = true;
  /// How the interfaces' bit rate and state are read (the kernel's, by default, when the bus
  /// opens SocketCAN itself; over a given transport only when set).
  can::CanInterfaceReader interface_reader;
};

}  // namespace ctracc::hal
