#pragma once
// Where an emulated drive's frames and events go. PlantDrives implements it per joint and
// applies the faults of the bus (drop, delay, silence, stop) there, so the drive emulators stay
// protocol (a drive's own defects, Cia402DriveDefects, are the emulator's).

#include <cstdint>

#include "ctracc/hal/can/frame.hpp"

namespace ctracc::sim {

/// What an emulated drive reports besides frames (for ctracc-plantd's log and for tests).
enum class DriveEvent : std::uint8_t {
  kBootUp,             ///< boot-up message sent (power on, NMT reset)
  kNmtState,           ///< NMT state changed; value = hal::protocol::canopen::NmtState
  kPowerState,         ///< CiA 402 state changed; value = hal::protocol::cia402::State
  kFault,              ///< drive fault raised; value = error code (EMCY)
  kFaultReset,         ///< fault reset by the host (transition 15)
  kHostHeartbeatLost,  ///< heartbeat consumer timeout; value = the host's node-ID
  kMotorMode,          ///< MIT: value 1 entered, 0 left motor mode
  kSetZero,            ///< MIT: zero moved to the current position
  kCommandTimeout,     ///< MIT: no command within the timeout, torque set to zero
  kMalformed,          ///< a frame addressed to the drive that it could not use
};

const char* to_string(DriveEvent event) noexcept;

/// The output of one emulated drive.
class DriveFrameSink {
 public:
  /// kReply: the cyclic answer to a SYNC (TPDO) or to an MIT command; kService: everything else
  /// (SDO responses, heartbeats, boot-up, EMCY).
  enum class Kind : std::uint8_t { kReply, kService };

  /// rt-safe. Queues a frame on the drive's interface (CanFrame::interface is set by the drive).
  virtual void emit(const hal::can::CanFrame& frame, Kind kind) noexcept = 0;
  /// rt-safe. Records an event.
  virtual void event(DriveEvent event, std::uint32_t value) noexcept = 0;

  virtual ~DriveFrameSink() = default;
};

}  // namespace ctracc::sim
