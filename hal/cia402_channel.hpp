#pragma once
// A CiA 402 servo drive in cyclic synchronous torque over CANopen (CiA 301): SDO set-up at
// start, RPDO command and SYNC-triggered TPDO feedback per tick, EMCY and heartbeat watched,
// and the power state machine walked one step per tick for a fault reset or power on/off.

#include <cstdint>
#include <limits>
#include <string>

#include "ctracc/hal/protocol/joint_units.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/hal/protocol/sdo_transfer.hpp"
#include "drive_channel.hpp"

namespace ctracc::hal {

/// What a drive says it is (CiA 301 1008h, 1009h, 100Ah, 1018h), read at start; empty or
/// absent where the drive does not have the object (all are optional but 1018h:01).
struct DriveIdentity {
  std::string device_name, hardware_version, software_version;
  bool has_vendor = false, has_product = false, has_revision = false, has_serial = false;
  std::uint32_t vendor_id = 0, product_code = 0, revision = 0, serial = 0;
  /// "vendor 0000015Ah, product 402, revision 1, serial 3; 'NAME', hardware 'X', software 'Y'"
  std::string describe() const;
};

class Cia402Channel final : public DriveChannel {
 public:
  Cia402Channel(const JointPlan& plan, const SocketCanBusOptions& bus);

  void start(ChannelLink& link) override;
  void expect_first_feedback() noexcept override;
  bool has_first_feedback() const noexcept override;
  std::string first_feedback_missing() const override;
  void on_started(std::int64_t now) noexcept override;
  FrameUse on_frame(const DispatchEntry& entry, const can::CanFrame& frame, std::int64_t stamp,
                    bool started) noexcept override;
  ChannelSample sample(std::int64_t now) noexcept override;
  std::size_t encode_command(double tau, can::CanFrame* out) noexcept override;
  std::size_t encode_shutdown(can::CanFrame* out) noexcept override;
  std::size_t encode_shutdown_fallback(can::CanFrame* out) noexcept override;
  std::size_t max_command_frames() const noexcept override { return plan_.rpdos.size(); }
  bool request_fault_reset(std::int64_t until) noexcept override;
  bool can_leave_power() const noexcept override { return true; }
  void request_power(bool on, std::int64_t until) noexcept override;
  bool begin_service(protocol::canopen::SdoClientTransfer* t) noexcept override;
  std::size_t service_frames(bool expired, can::CanFrame* out, ServiceEnd& end) noexcept override;
  std::string describe() const override;
  double rated_torque_Nm() const noexcept override { return rated_Nm_; }
  const DriveIdentity& identity() const noexcept { return identity_; }

 private:
  /// One confirmed SDO transfer of a number (expedited, CiA 301 7.2.4.3); throws HalError
  /// with `what`, the object, and the abort code's meaning.
  std::uint32_t sdo(ChannelLink& link, const protocol::canopen::SdoMessage& request,
                    const char* what);
  /// Runs `t` (begun) to its end over the bus, segments included; throws HalError with
  /// `context` on an abort (either side) or a timeout.
  void run_transfer(ChannelLink& link, protocol::canopen::SdoClientTransfer& t,
                    const std::string& context);
  /// An optional object: false (and nothing thrown) when the drive aborts with "object does
  /// not exist" or "sub-index does not exist"; a timeout or another abort still throws.
  bool read_optional(ChannelLink& link, std::uint16_t index, std::uint8_t sub, const char* what,
                     protocol::canopen::SdoClientTransfer& t);
  void read_identity(ChannelLink& link);
  void walk_to_operation(ChannelLink& link);
  std::uint32_t fault_code(std::int64_t now) noexcept;

  JointPlan plan_;
  const SocketCanBusOptions& bus_;
  std::int64_t heartbeat_timeout_ns_ = 0;
  protocol::JointScaling scaling_;
  double rated_Nm_ = 0.0;
  DriveIdentity identity_;

  protocol::cia402::ObjectValues values_;
  std::uint16_t controlword_;
  std::uint32_t emcy_code_ = 0;
  bool restarted_ = false, not_operational_ = false, boot_seen_ = false;
  // What the events have said (each change once): heartbeat lost, the NMT state last reported.
  bool heartbeat_lost_reported_ = false;
  std::uint8_t reported_nmt_ = 0x05;  // operational
  // request_fault_reset() / request_power(true): on the way back until this time (0 = not).
  std::int64_t recover_until_ns_ = 0;
  // request_power(): false = held in Switched on (disable operation), its brake closed.
  bool powered_ = true;
  // The way back to Operation enabled may reset a fault (request_fault_reset), or not (power on).
  bool reset_allowed_ = true;
  std::int64_t last_heartbeat_ns_ = 0;

  bool position_fresh_ = false, velocity_fresh_ = false, torque_fresh_ = false;
  std::int64_t position_stamp_ns_ = 0;
  double q_ = 0.0, dq_ = 0.0, tau_ = std::numeric_limits<double>::quiet_NaN();
  std::int64_t stamp_ns_ = 0;
  double q_prev_ = 0.0;
  std::int64_t stamp_prev_ns_ = 0;
  bool have_prev_ = false;
  std::uint32_t tpdo_seen_ = 0;  // bit per TPDO received since expect_first_feedback()

  bool sdo_pending_ = false, sdo_done_ = false;
  // The transfer of begin_service() (SdoService), driven by write() and the SDO answers.
  enum class ServicePhase : std::uint8_t { kNone, kSendRequest, kWaiting, kSendAbort, kEnded };
  protocol::canopen::SdoClientTransfer* service_ = nullptr;
  ServicePhase service_phase_ = ServicePhase::kNone;
  protocol::canopen::SdoMessage sdo_reply_;
};

}  // namespace ctracc::hal
