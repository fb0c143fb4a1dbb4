#pragma once
// `hal.socketcan` (the drives on the CAN bus) and `hal.plantd` (what ctracc-plantd adds when it
// emulates them) -> typed options. Private to the config module (docs/CONFIG.md).

#include <cstddef>
#include <string>
#include <vector>

#include "ctracc/hal/bus_load.hpp"
#include "ctracc/hal/bus_plan.hpp"
#include "ctracc/hal/socketcan_options.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"
#include "yaml_reader.hpp"

namespace ctracc::config::detail {

/// Reads `hal.socketcan` for `n` joints (one `joints` entry per robot joint, in robot.joints
/// order) at the loop rate `loop_rate_hz`, validates it by hal::plan_bus() (CAN-ID
/// collisions, PDO maps, ranges) and refuses a configuration whose worst-case bus load does not
/// fit. Joint names are left empty (the caller knows them).
hal::SocketCanBusOptions read_socketcan_section(YamlMap m, std::size_t n, double loop_rate_hz);

/// The bus-load estimate per interface of validated options (what --check-config prints).
std::vector<hal::BusLoadCheck> socketcan_bus_load(const hal::SocketCanBusOptions& options);

/// Reads `hal.plantd` for `n` joints; `socketcan` (hal.socketcan, empty when absent) tells which
/// joints are CiA 402 drives, for the faults only those can take.
sim::DriveEmulatorSettings read_plantd_section(YamlMap m, std::size_t n,
                                               const hal::SocketCanBusOptions& socketcan);

}  // namespace ctracc::config::detail
