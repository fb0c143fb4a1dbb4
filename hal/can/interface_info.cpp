#include "ctracc/hal/can/interface_info.hpp"

#include <libsocketcan.h>

#include <cstdio>

namespace ctracc::hal::can {

namespace {

const char* state_name(int state) noexcept {
  // linux/can/netlink.h, enum can_state.
  switch (state) {
    case CAN_STATE_ERROR_ACTIVE:
      return "error-active";
    case CAN_STATE_ERROR_WARNING:
      return "error-warning";
    case CAN_STATE_ERROR_PASSIVE:
      return "error-passive";
    case CAN_STATE_BUS_OFF:
      return "bus-off";
    case CAN_STATE_STOPPED:
      return "stopped";
    case CAN_STATE_SLEEPING:
      return "sleeping";
    default:
      return "unknown";
  }
}

}  // namespace

std::string CanInterfaceInfo::describe() const {
  std::string s = name + ": ";
  if (!bittiming_known) {
    s += "no bit timing (a virtual interface, e.g. vcan, has none)";
  } else {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%u bit/s (sample point %.1f %%)", bitrate_bps,
                  sample_point_permille / 10.0);
    s += buf;
  }
  if (state_known) s += ", " + state;
  if (counters_known) {
    s += ", tx errors " + std::to_string(tx_errors) + ", rx errors " + std::to_string(rx_errors);
  }
  return s;
}

CanInterfaceInfo read_can_interface(const std::string& name) {
  CanInterfaceInfo info;
  info.name = name;
  can_bittiming bt{};
  if (can_get_bittiming(name.c_str(), &bt) == 0 && bt.bitrate != 0) {
    info.bittiming_known = true;
    info.bitrate_bps = bt.bitrate;
    info.sample_point_permille = bt.sample_point;
  }
  int state = 0;
  if (can_get_state(name.c_str(), &state) == 0) {
    info.state_known = true;
    info.state = state_name(state);
  }
  can_berr_counter bc{};
  if (can_get_berr_counter(name.c_str(), &bc) == 0) {
    info.counters_known = true;
    info.tx_errors = bc.txerr;
    info.rx_errors = bc.rxerr;
  }
  return info;
}

}  // namespace ctracc::hal::can
