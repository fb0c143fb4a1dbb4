#pragma once
// The SocketCAN JointBus backend: servo drives on one or more CAN interfaces, each joint with its
// own drive protocol (CiA 402 cyclic synchronous torque over CANopen, or the MIT actuator
// protocol). start() configures and enables the drives off the loop thread; read() drains and
// decodes the feedback; write() encodes every command and sends one batch per tick (RPDOs, then
// one SYNC per CANopen interface; MIT commands), plus the host's own heartbeat.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ctracc/hal/bus_load.hpp"
#include "ctracc/hal/bus_plan.hpp"
#include "ctracc/hal/can/transport.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/hal/protocol/sdo_transfer.hpp"
#include "ctracc/hal/sdo_service.hpp"
#include "ctracc/hal/socketcan_options.hpp"

namespace ctracc::hal {

class DriveChannel;
class BusEventQueue;

/// JointBus over SocketCAN (or any CanTransport).
class SocketCanBus final : public JointBus, public SdoService {
 public:
  using Options = SocketCanBusOptions;
  /// CLOCK_MONOTONIC ns; replaceable for tests.
  using Clock = std::int64_t (*)() noexcept;

  /// Plans the bus (plan_bus(): throws HalError naming the joint, node and interface at
  /// fault). start() opens PF_CAN sockets on the interfaces of the joints.
  explicit SocketCanBus(Options options);
  /// The same over a given transport (in-memory tests, in-process emulation). Its interface
  /// names must include every interface of the joints.
  SocketCanBus(Options options, std::unique_ptr<can::CanTransport> transport,
               Clock clock = nullptr);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  std::size_t dof() const noexcept override { return channels_.size(); }
  void start() override;
  BusStatus read(JointState& state) noexcept override;                              // rt-safe
  BusStatus write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept override;  // rt-safe
  void stop() noexcept override;
  BusCounters counters() const noexcept override;
  std::size_t take_events(BusEvent* out, std::size_t max) noexcept override;  // rt-safe
  std::uint64_t events_lost() const noexcept override;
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

  /// SDO transfers to the CiA 402 drives while the bus runs (one request frame per write()).
  SdoService* sdo_service() noexcept override { return this; }
  bool submit_sdo(std::size_t joint, const protocol::canopen::SdoClientTransfer& transfer,
                  double answer_timeout_s) noexcept override;
  bool collect_sdo(protocol::canopen::SdoClientTransfer& out, bool& timed_out) noexcept override;
  bool cancel_sdo() noexcept override;

  /// What the kernel says of each interface now (any thread; reads nothing the loop writes).
  std::vector<std::string> link_report() const override;

  /// The plan the bus runs (interfaces, dispatch tables, PDO maps, bus load per interface).
  const BusPlan& plan() const noexcept { return plan_; }
  /// Lines describing the configuration in use after start(): per interface the bus load, per
  /// joint the protocol, PDO maps, rated torque and (CiA 402) the identity the drive reported.
  std::vector<std::string> describe() const override;
  std::vector<std::string> interface_names() const override { return interface_names_; }

  /// Interfaces in use, in the order of first appearance among the joints.
  const std::vector<std::string>& interfaces() const noexcept { return interface_names_; }
  /// Motor rated torque in use for a CiA 402 joint (after start()), N·m.
  double rated_torque_Nm(std::size_t joint) const;
  /// CAN controller state of interface `index` (of interfaces()). Loop thread (or while stopped)
  /// only: it reads the transport's state, which read() updates.
  can::LinkState link_state(std::size_t index) const noexcept;

 private:
  class Link;
  void open_transport();
  /// The kernel's view of each interface before start: a bit rate other than the configured
  /// one, a controller in bus-off or stopped, refuse the start.
  void check_interfaces();
  can::CanInterfaceReader reader() const;
  void wait_first_feedback();
  /// Receives and dispatches frames, keeping the host heartbeat going, until `done()` or
  /// `timeout_s`; returns done(). Start-up only (the one deadline loop of the bus).
  bool wait_until(const std::function<bool()>& done, double timeout_s);
  void pump(std::int64_t timeout_ns) noexcept;
  void dispatch(const can::CanFrame& frame, std::int64_t now) noexcept;
  void maybe_send_heartbeat(std::int64_t now, can::CanFrame* out, std::size_t& n) noexcept;
  std::uint8_t transport_interface(std::size_t joint) const noexcept;
  void shutdown_drives() noexcept;
  /// write()'s part of the SDO service: takes a submitted transfer, adds its frame (if any).
  std::size_t service_tick(std::int64_t now, can::CanFrame* out) noexcept;

  // The SDO service's hand-over: the control thread writes the transfer while the state is
  // idle or finished and publishes it as pending; the loop takes it (running), and publishes
  // it finished. The atomic orders every access to the rest.
  enum SdoSlotState : int { kSdoIdle, kSdoPending, kSdoRunning, kSdoFinished };
  struct SdoSlot {
    std::atomic<int> state{kSdoIdle};
    protocol::canopen::SdoClientTransfer transfer;
    std::size_t joint = 0;
    std::int64_t timeout_ns = 0;
    bool timed_out = false;
  };
  SdoSlot sdo_;
  std::int64_t sdo_deadline_ns_ = 0;  // loop thread: the answer awaited is due by then

  BusPlan plan_;
  std::unique_ptr<can::CanTransport> transport_;
  Clock clock_;
  /// The interfaces are the kernel's (SocketCAN opened here), or a reader was given.
  const bool reads_kernel_;
  std::vector<std::string> interface_names_;
  std::unique_ptr<BusEventQueue> events_;  ///< the channels' events until take_events()
  std::vector<std::unique_ptr<DriveChannel>> channels_;  ///< one per joint, plan_.joints order
  std::vector<std::size_t> transport_index_;             ///< per plan_.interfaces entry
  std::vector<can::LinkState> link_states_;  ///< per plan_.interfaces entry, as last reported
  std::vector<can::CanFrame> rx_, tx_;
  std::vector<std::string> interface_lines_;  ///< check_interfaces(), for describe()
  bool started_ = false;
  std::int64_t last_heartbeat_ns_ = 0;

  std::atomic<std::uint64_t> frames_sent_{0}, frames_received_{0}, malformed_{0}, send_errors_{0},
      bus_errors_{0}, late_replies_{0};
};

}  // namespace ctracc::hal
