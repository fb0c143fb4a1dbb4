#pragma once
// Codes the SocketCAN bus reports in JointState::drive_fault besides a drive's own EMCY error
// code (CiA 301 EMCY codes are 16-bit, so codes above 0xFFFF cannot collide with them).

#include <cstdint>
#include <string>

namespace ctracc::hal {

/// Statusword fault bit set (bit 3) without an EMCY code (JointState: "0xFF00 | fault bit").
inline constexpr std::uint32_t kDriveFaultStatusword = 0xFF08;
/// The drive left Operation Enabled without reporting a fault (quick stop, voltage lost, STO,
/// a controlword from elsewhere).
inline constexpr std::uint32_t kDriveFaultNotEnabled = 0x10001;
/// No heartbeat from the drive within its timeout.
inline constexpr std::uint32_t kDriveFaultHeartbeatLost = 0x10002;
/// The drive sent a boot-up message: it restarted and lost its configuration (start() again).
inline constexpr std::uint32_t kDriveFaultRestarted = 0x10003;
/// The drive's heartbeat reports an NMT state other than operational.
inline constexpr std::uint32_t kDriveFaultNotOperational = 0x10004;

/// What a JointState::drive_fault code means: an EMCY code in words (CiA 301/402, see
/// protocol/emcy_text.hpp), or the bus's own codes above. Not real-time.
std::string describe_drive_fault(std::uint32_t code);

}  // namespace ctracc::hal
