#pragma once
// The hardware boundary (docs/ARCHITECTURE.md, "Modules": hal): one interface for every backend
// (in-process simulated plant, SocketCAN drives). Lifecycle calls are kept apart from the
// cyclic read()/write(), which are real-time safe and report through status codes.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "ctracc/common/joint_state.hpp"
#include "ctracc/hal/bus_event.hpp"

namespace ctracc::hal {

// The joints' feedback and a call's status (common/joint_state.hpp), under the hal's names.
using JointState = common::JointState;
using BusStatus = common::BusStatus;
using common::to_string;

/// Monotonic counters every backend keeps; read from any thread (relaxed consistency).
struct BusCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t malformed_frames = 0;  ///< wrong length, unknown identifier, undecodable payload
  std::uint64_t send_errors = 0;
  std::uint64_t bus_errors = 0;  ///< CAN error frames (bus-off, error passive, restarts)
  std::uint64_t late_replies = 0;
};

/// Thrown by start() with a message naming the joint, node and what was seen.
class HalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A set of joint drives read and commanded once per tick.
class JointBus {
 public:
  virtual ~JointBus() = default;

  /// Number of joints, fixed at construction.
  virtual std::size_t dof() const noexcept = 0;

  /// Not real-time: opens devices, configures drives, brings them to operation. Throws HalError.
  virtual void start() = 0;

  /// rt-safe: drains the feedback available now into `state` (never blocks, never allocates).
  virtual BusStatus read(JointState& state) noexcept = 0;

  /// rt-safe: encodes and sends the torque command of every joint, N·m (N).
  virtual BusStatus write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept = 0;

  /// Zero torque, drives disabled. Safe to call twice and from a fault.
  virtual void stop() noexcept = 0;

  /// rt-safe, loop thread (between read() and write() calls): asks the drives that report a
  /// fault to clear it and return to operation over the next ticks, with zero torque until they
  /// are back (the daemon calls it on `ctraccctl reset`). While a drive is on its way its own
  /// fault report is held back, for at most the backend's enable timeout; a drive that is not
  /// back by then reports its fault again. Returns false when the backend has no such
  /// recovery (then only a restart of the bus helps).
  virtual bool request_fault_reset() noexcept { return false; }

  /// rt-safe, loop thread: `false` takes the drives out of operation, and drives with a holding
  /// brake close it (CiA 402: they leave Operation enabled and engage it themselves); their
  /// torque commands are then ignored. `true` brings them back to operation, brakes released.
  /// Returns false when the backend cannot (power stays on: zero torque is the only way it has
  /// to leave power). The daemon calls it when disable or a stop leaves power with
  /// `safety.disable_action: brake`, and on enable.
  virtual bool request_power(bool on) noexcept {
    (void)on;
    return false;
  }

  virtual BusCounters counters() const noexcept = 0;

  /// rt-safe, loop thread (after read()): up to `max` of the drives' events since the last
  /// call (EMCYs, heartbeat lost and back, reboots), oldest first, into `out`; returns how
  /// many. Those of start() come with the first call. A backend without such events has none.
  virtual std::size_t take_events(BusEvent* out, std::size_t max) noexcept {
    (void)out;
    (void)max;
    return 0;
  }
  /// Events the backend dropped because the loop did not take them in time.
  virtual std::uint64_t events_lost() const noexcept { return 0; }

  /// Not real-time, after start(): one line per interface and per drive saying what it is
  /// (protocol, PDO maps, rated torque, the drive's identity), for the start-up log and
  /// `ctraccctl status`. Empty where there is nothing to say.
  virtual std::vector<std::string> describe() const { return {}; }

  /// The bus's interfaces (BusEvent::link indexes them); empty where it has none.
  virtual std::vector<std::string> interface_names() const { return {}; }

  /// Not real-time, any thread: one line per interface with what the kernel says of it now (bit
  /// rate, CAN controller state, error counters), for `ctraccctl status`.
  virtual std::vector<std::string> link_report() const { return {}; }

  /// SDO access to the drives while the bus runs (ctraccctl sdo), or nullptr where the backend
  /// has none.
  virtual class SdoService* sdo_service() noexcept { return nullptr; }
};

}  // namespace ctracc::hal
