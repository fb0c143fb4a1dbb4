#pragma once
// One joint's drive as SocketCanBus sees it, whatever its protocol (Cia402Channel,
// MitChannel): start-up off the loop, then per tick the frames it receives, the sample it gives
// and the command frames it encodes. Private to the hal module (docs/ARCHITECTURE.md, "hal").
//
// Frames a channel encodes carry no interface index: the bus sets it (a channel does not know
// the transport's numbering).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "bus_event_queue.hpp"
#include "ctracc/hal/bus_plan.hpp"
#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/protocol/sdo_transfer.hpp"

namespace ctracc::hal {

/// What a channel may do on the bus while it starts (not real-time; the bus implements it).
class ChannelLink {
 public:
  virtual ~ChannelLink() = default;
  /// Sends one frame on the channel's interface; throws HalError "context: could not send ...".
  virtual void send(const can::CanFrame& frame, const std::string& context) = 0;
  /// Receives and dispatches frames (to every channel), keeping the host heartbeat going, until
  /// `done()` or `timeout_s` has passed; returns done().
  virtual bool wait_until(const std::function<bool()>& done, double timeout_s) = 0;
  /// CLOCK_MONOTONIC, ns (the bus's clock).
  virtual std::int64_t now_ns() const noexcept = 0;
};

/// What a received frame was to its channel (the bus counts the last two).
enum class FrameUse : std::uint8_t { kUsed, kMalformed, kLate };

/// A joint's feedback after read(), in SI units (JointState's fields for one joint).
struct ChannelSample {
  double q = 0.0, dq = 0.0, tau = 0.0;
  std::int64_t stamp_ns = 0;
  bool fresh = false;       ///< the position was refreshed since the last sample
  std::uint32_t fault = 0;  ///< drive_fault code, 0: none
};

class DriveChannel {
 public:
  virtual ~DriveChannel() = default;

  /// Configures the drive and brings it to operation (or to Switched on, per the bus's
  /// enable_at_start). Throws HalError naming the joint.
  virtual void start(ChannelLink& link) = 0;
  /// After every channel has started: the first feedback is expected from the next SYNC on.
  virtual void expect_first_feedback() noexcept {}
  /// Whether the feedback expected since expect_first_feedback() is all in; when not,
  /// first_feedback_missing() says what is not.
  virtual bool has_first_feedback() const noexcept { return true; }
  virtual std::string first_feedback_missing() const { return {}; }
  /// The bus is running from `now` (time base of the watchdogs).
  virtual void on_started(std::int64_t now) noexcept { (void)now; }

  /// A frame with this channel's dispatch entry, stamped `stamp` (ns). `started`: false while
  /// start() runs (a boot-up message is expected then, not a fault).
  virtual FrameUse on_frame(const DispatchEntry& entry, const can::CanFrame& frame,
                            std::int64_t stamp, bool started) noexcept = 0;
  /// The feedback received since the last call, and the fault the drive reports at `now`.
  virtual ChannelSample sample(std::int64_t now) noexcept = 0;
  /// Frames of one tick commanding `tau` (N·m, or N), at most max_command_frames().
  virtual std::size_t encode_command(double tau, can::CanFrame* out) noexcept = 0;
  /// Frames that take the drive out of operation with zero torque, on the cyclic path.
  virtual std::size_t encode_shutdown(can::CanFrame* out) noexcept = 0;
  /// The same by another path, sent after the SYNC (CiA 402: by SDO, for a drive whose PDOs do
  /// not run).
  virtual std::size_t encode_shutdown_fallback(can::CanFrame* out) noexcept {
    (void)out;
    return 0;
  }
  virtual std::size_t max_command_frames() const noexcept = 0;

  /// Starts a fault reset that must be back by `until` (ns); false: this drive has no such
  /// recovery, or needs start() again.
  virtual bool request_fault_reset(std::int64_t until) noexcept {
    (void)until;
    return false;
  }
  /// Whether the drive can leave power with its holding brake closed (request_power).
  virtual bool can_leave_power() const noexcept { return false; }
  /// Power off (brake closed) or back to operation by `until` (ns); only when can_leave_power().
  virtual void request_power(bool on, std::int64_t until) noexcept {
    (void)on;
    (void)until;
  }

  /// Loop thread: the SDO transfer `t` (begun, owned by the caller until service_frames() says
  /// it has ended) runs on this drive from the next write() on. false: no SDO here.
  virtual bool begin_service(protocol::canopen::SdoClientTransfer* t) noexcept {
    (void)t;
    return false;
  }
  enum class ServiceEnd : std::uint8_t { kRunning, kEnded, kTimedOut };
  /// Loop thread, per write(): the frame the transfer needs now (0 or 1, into `out`) and whether
  /// it has ended. `expired`: the answer awaited did not come in time; the timeout abort goes
  /// out and it ends with kTimedOut.
  virtual std::size_t service_frames(bool expired, can::CanFrame* out, ServiceEnd& end) noexcept {
    (void)expired;
    (void)out;
    end = ServiceEnd::kEnded;
    return 0;
  }

  /// One line for the start-up log (protocol, maps, rated torque).
  virtual std::string describe() const = 0;
  /// Rated torque in use (CiA 402, after start()), N·m; 0 where the protocol has none.
  virtual double rated_torque_Nm() const noexcept { return 0.0; }

  /// Where this channel's events go (the bus's queue), and the joint they name.
  void attach_events(BusEventQueue* queue, std::uint32_t joint) noexcept {
    events_ = queue;
    joint_ = joint;
  }

 protected:
  void report(BusEvent e) noexcept {
    if (events_ == nullptr) return;
    e.joint = joint_;
    events_->push(e);
  }

 private:
  BusEventQueue* events_ = nullptr;
  std::uint32_t joint_ = 0;
};

}  // namespace ctracc::hal
