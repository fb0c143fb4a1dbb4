#include "ctracc/hal/joint_bus.hpp"

namespace ctracc::hal {

const char* to_string(BusEventKind kind) noexcept {
  switch (kind) {
    case BusEventKind::kEmcy:
      return "emcy";
    case BusEventKind::kHeartbeatLost:
      return "heartbeat_lost";
    case BusEventKind::kHeartbeatBack:
      return "heartbeat_back";
    case BusEventKind::kRestarted:
      return "restarted";
    case BusEventKind::kNmtState:
      return "nmt_state";
    case BusEventKind::kLinkState:
      return "link_state";
  }
  return "unknown";
}

}  // namespace ctracc::hal
