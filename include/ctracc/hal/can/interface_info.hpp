#pragma once
// What the kernel says about a CAN interface (rtnetlink, through libsocketcan): its bit rate,
// its CAN controller state and error counters. Read off the loop: at the bus's start (a
// configured bit rate that disagrees refuses it) and for `ctraccctl status`. A virtual
// interface (vcan) has no bit timing and no controller: the fields say so.

#include <cstdint>
#include <functional>
#include <string>

namespace ctracc::hal::can {

struct CanInterfaceInfo {
  std::string name;
  bool bittiming_known = false;  ///< false: no bit timing (vcan, or not a CAN interface)
  std::uint32_t bitrate_bps = 0;
  std::uint32_t sample_point_permille = 0;  ///< tenths of a percent, as the kernel gives it
  bool state_known = false;
  std::string state;  ///< error-active, error-warning, error-passive, bus-off, stopped, sleeping
  bool counters_known = false;
  std::uint16_t tx_errors = 0, rx_errors = 0;

  /// "can0: 1000000 bit/s (sample point 87.5 %), error-active, tx errors 0, rx errors 0" or
  /// "vcan0: no bit timing (a virtual interface, e.g. vcan, has none)".
  std::string describe() const;
};

/// Reads `name` from the kernel; never throws (what it cannot read stays unknown).
CanInterfaceInfo read_can_interface(const std::string& name);

/// Replaceable for tests (SocketCanBus options).
using CanInterfaceReader = std::function<CanInterfaceInfo(const std::string&)>;

}  // namespace ctracc::hal::can
