#pragma once
// ctracc-plantd's set-up: from the daemon's YAML (hal.socketcan: the drives; hal.sim: the true
// plant; hal.plantd: faults) and the command line to a sim::PlantDrives. Not real-time.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ctracc/config/config.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"
#include "ctracc/sim/plant_drives.hpp"

namespace ctracc::app {

/// Bad command-line input of ctracc-plantd (exit status 2).
class PlantdUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlantdOptions {
  std::string config_path;
  /// --interface NAME, repeated: replaces the configuration's interfaces in the order of their
  /// first appearance among the joints (e.g. can0 -> vcan0).
  std::vector<std::string> interfaces;
  /// Fault options in command-line order, applied over hal.plantd.faults: {"drop-replies",
  /// "0.2@1.5"}, {"delay-replies", "0.05@2"}, {"silence", "2@3"}, {"drive-fault", "1:0x2310@3"},
  /// {"stop-after", "4"}, {"seed", "7"}, {"mute-heartbeat", "1@2+0.5"}, {"mode-stuck", "2"},
  /// {"sdo-abort", "2:0x6060:0x06090030"}, {"device-type", "1:0x191"} (see apply_fault_option).
  std::vector<std::pair<std::string, std::string>> faults;
  std::optional<double> duration_s;  ///< exit by itself after this long
  int fifo_priority = 0;             ///< SCHED_FIFO for the emulation thread; 0 = normal
};

/// Applies one fault option to `faults` for a robot of `dof` joints (joints counted from 1):
///   drop-replies FRACTION[@AFTER_S]    delay-replies DELAY_S[@AFTER_S]
///   silence JOINT[@AFTER_S]            silence JOINT@power-on
///   drive-fault JOINT[:CODE][@AFTER_S] stop-after AFTER_S          seed N
///   mute-heartbeat JOINT[@AFTER_S][+FOR_S]                         mode-stuck JOINT
///   sdo-abort JOINT:INDEX[:CODE]       device-type JOINT[:VALUE]
/// Integers are hexadecimal (0x...) or decimal. A time left out is 0; a CODE, VALUE or FOR_S
/// left out keeps what `faults` has (the YAML's, else the default). `protocols` holds the
/// joints' drive protocols where known: mute-heartbeat, mode-stuck, sdo-abort and device-type
/// refuse an MIT joint, as the YAML does. Throws PlantdUsageError naming the option and what is
/// wrong.
void apply_fault_option(sim::InjectedFaults& faults, const std::string& option,
                        const std::string& value, std::size_t dof,
                        std::span<const hal::DriveProtocol> protocols = {});

/// The start-up log's account of the injections in `faults`, one line per injection (empty
/// when there is none); `joints` names them (joint N (NAME)).
std::vector<std::string> describe_faults(const sim::InjectedFaults& faults,
                                         const std::vector<hal::SocketCanJointOptions>& joints);

/// The emulation and what it runs on.
struct PlantdSetup {
  std::vector<std::string> interfaces;  ///< CAN interfaces to open, in PlantDrives order
  std::unique_ptr<sim::PlantDrives> drives;
  std::string description;                  ///< one line per drive, for the start-up log
  std::vector<std::string> fault_schedule;  ///< describe_faults of the effective injections
};

/// Builds the emulation of `config`'s hal.socketcan drives around its hal.sim plant, which
/// starts at rest at hal.sim.initial_position_rad (default: the trajectory's start). Throws
/// config::ConfigError (no hal.socketcan, URDF problems), PlantdUsageError (options) or
/// sim::EmulatorError.
PlantdSetup make_plantd(const config::Config& config, const PlantdOptions& options);

}  // namespace ctracc::app
