#pragma once
// The SocketCAN JointBus backend: servo drives on one or more CAN interfaces, each joint with its
// own drive protocol (CiA 402 cyclic synchronous torque over CANopen, or the MIT actuator
// protocol). start() configures and enables the drives off the loop thread; read() drains and
// decodes the feedback; write() encodes every command and sends one batch per tick (RPDOs, then
// one SYNC per CANopen interface; MIT commands), plus the host's own heartbeat.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/hal/bus_load.hpp"
#include "ctracc/hal/can/transport.hpp"
#include "ctracc/hal/joint_bus.hpp"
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
  double bitrate_bps =
      1e6;                 ///< for the bus-load check (the kernel's bit timing is set by `ip link`)
  bool fd_frames = false;  ///< open the socket with CAN_RAW_FD_FRAMES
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
};

/// JointBus over SocketCAN (or any CanTransport).
class SocketCanBus final : public JointBus {
 public:
  using Options = SocketCanBusOptions;
  /// CLOCK_MONOTONIC ns; replaceable for tests.
  using Clock = std::int64_t (*)() noexcept;

  /// Validates the options; throws HalError naming the joint, node and interface at fault.
  /// start() opens PF_CAN sockets on the interfaces of the joints.
  explicit SocketCanBus(Options options);
  /// The same over a given transport (in-memory tests, in-process emulation). Its interface
  /// names must include every interface of the joints.
  SocketCanBus(Options options, std::unique_ptr<can::CanTransport> transport,
               Clock clock = nullptr);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  std::size_t dof() const noexcept override { return joints_.size(); }
  void start() override;
  BusStatus read(JointState& state) noexcept override;                              // rt-safe
  BusStatus write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept override;  // rt-safe
  void stop() noexcept override;
  BusCounters counters() const noexcept override;
  /// rt-safe. CiA 402 drives: fault reset (controlword bit 7, rising edge) and the power state
  /// machine back to Operation Enabled through the cyclic RPDO, within enable_timeout_s; EMCY
  /// 0000h from the drive clears its EMCY code. Not for a drive that rebooted, left NMT
  /// Operational or lost its heartbeat (those need start() again), nor for MIT actuators:
  /// false when no joint can be recovered this way.
  bool request_fault_reset() noexcept override;
  /// CiA 402 joints only (false when the bus has an MIT joint: MIT actuators have no brake).
  /// false: every drive gets "disable operation" (transition 5, Operation enabled -> Switched
  /// on: the drive does what 605Ch says and closes its holding brake) and target torque 0 from
  /// the next write(); a drive in Switched on is then not a fault. true: the power state
  /// machine back to Operation enabled, one step per tick, zero torque on the way; a drive not
  /// back within enable_timeout_s reports "not enabled" again.
  bool request_power(bool on) noexcept override;

  /// Worst-case bus load per interface for these options (what start() checks).
  static std::vector<BusLoadCheck> estimate_bus_load(const Options& options);
  /// Lines describing the configuration in use after start(): per interface the bus load, per
  /// joint the protocol, PDO maps and rated torque (for the daemon's start-up log).
  std::vector<std::string> describe() const;

  /// Interfaces in use, in the order of first appearance among the joints.
  const std::vector<std::string>& interfaces() const noexcept { return interface_names_; }
  /// Motor rated torque in use for a CiA 402 joint (after start()), N·m.
  double rated_torque_Nm(std::size_t joint) const;
  /// CAN controller state of interface `index` (of interfaces()). Loop thread (or while stopped)
  /// only: it reads the transport's state, which read() updates.
  can::LinkState link_state(std::size_t index) const noexcept;

 private:
  struct Joint;
  struct Interface;
  void build();
  void open_transport();
  void start_cia402(Joint& j);
  void start_mit(Joint& j);
  void wait_first_feedback();
  std::uint32_t sdo(Joint& j, const protocol::canopen::SdoMessage& request, const char* what);
  void send_or_throw(const can::CanFrame& frame, const std::string& context);
  void pump(std::int64_t timeout_ns) noexcept;
  void dispatch(const can::CanFrame& frame, std::int64_t now) noexcept;
  void maybe_send_heartbeat(std::int64_t now, can::CanFrame* out, std::size_t& n) noexcept;
  void shutdown_drives() noexcept;
  std::string where(const Joint& j) const;

  Options options_;
  std::unique_ptr<can::CanTransport> transport_;
  Clock clock_;
  std::vector<std::string> interface_names_;
  std::vector<std::unique_ptr<Joint>> joints_;
  std::vector<std::unique_ptr<Interface>> ifaces_;
  std::vector<can::CanFrame> rx_, tx_;
  bool started_ = false;
  bool in_start_ = false;
  std::int64_t last_heartbeat_ns_ = 0;
  std::vector<BusLoadCheck> load_;

  std::atomic<std::uint64_t> frames_sent_{0}, frames_received_{0}, malformed_{0}, send_errors_{0},
      bus_errors_{0}, late_replies_{0};
};

}  // namespace ctracc::hal
