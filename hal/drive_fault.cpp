#include "ctracc/hal/drive_fault.hpp"

#include "ctracc/hal/protocol/emcy_text.hpp"

namespace ctracc::hal {

std::string describe_drive_fault(std::uint32_t code) {
  switch (code) {
    case 0:
      return "none";
    case kDriveFaultStatusword:
      return "statusword fault bit set, no EMCY code";
    case kDriveFaultNotEnabled:
      return "the drive left Operation enabled without a fault (quick stop, STO, voltage lost?)";
    case kDriveFaultHeartbeatLost:
      return "no heartbeat within the consumer time";
    case kDriveFaultRestarted:
      return "the drive restarted (boot-up message) and lost its configuration";
    case kDriveFaultNotOperational:
      return "the drive's heartbeat reports an NMT state other than operational";
    default:
      break;
  }
  if (code <= 0xFFFF) {
    return "EMCY " + protocol::canopen::describe_emcy_code(static_cast<std::uint16_t>(code));
  }
  return "backend code " + std::to_string(code);
}

}  // namespace ctracc::hal
