#pragma once
// What a drive on the bus did that the operator should hear of when it happens (an EMCY, its
// heartbeat lost and back, a reboot, an NMT state it should not be in), or what became of a CAN
// controller (error passive, bus-off, back to error active), as the hal saw it in
// read(). The loop takes them each tick (JointBus::take_events) and passes them on through the
// event ring (docs/OPERATIONS.md, "Events"); the fault itself, if any, reaches the safety
// layer through JointState::drive_fault as before. Fixed size: no allocation on the way.

#include <array>
#include <cstdint>

namespace ctracc::hal {

enum class BusEventKind : std::uint8_t {
  kEmcy = 0,           ///< an EMCY (code 0000h: the drive says its error is reset)
  kHeartbeatLost = 1,  ///< no heartbeat within the consumer time (value: ms since the last)
  kHeartbeatBack = 2,  ///< a heartbeat again after kHeartbeatLost
  kRestarted = 3,      ///< a boot-up message while running: the drive rebooted
  kNmtState = 4,       ///< its heartbeat reports another NMT state (nmt_state, CiA 301 value)
  kLinkState = 5,      ///< interface `link`'s controller changed state (value: can::LinkState)
};

const char* to_string(BusEventKind kind) noexcept;

struct BusEvent {
  BusEventKind kind = BusEventKind::kEmcy;
  std::uint32_t joint = 0;                     ///< 0-based, as configured (not kLinkState)
  std::uint32_t link = 0;                      ///< kLinkState: the interface, 0-based
  std::int64_t stamp_ns = 0;                   ///< CLOCK_MONOTONIC of the frame (or of the check)
  std::uint16_t code = 0;                      ///< kEmcy: the emergency error code
  std::uint8_t error_register = 0;             ///< kEmcy: 1001h
  std::array<std::uint8_t, 5> manufacturer{};  ///< kEmcy: bytes 3..7
  std::uint8_t nmt_state = 0;                  ///< kNmtState: the state in the heartbeat
  /// kHeartbeatLost: ms since the last heartbeat; kLinkState: the can::LinkState now.
  std::uint32_t value = 0;
};

}  // namespace ctracc::hal
