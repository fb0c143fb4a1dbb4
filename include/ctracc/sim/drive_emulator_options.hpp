#pragma once
// What ctracc-plantd adds to the drives it emulates beyond the host's own configuration
// (`hal.socketcan`): the drive-side values the host does not fix, and the faults to inject
// (`hal.plantd` in the YAML, or ctracc-plantd's command line; docs/CONFIG.md).

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace ctracc::sim {

/// Thrown while setting up a drive emulation (options that no drive could have), with the
/// joint or node in the message.
class EmulatorError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Faults the emulated drives inject. Every time is in seconds from the first cyclic exchange
/// (the first SYNC that reaches an operational CiA 402 drive, or the first MIT torque command),
/// so that a schedule does not depend on how long the host's start-up took. Joints are 0-based
/// here (the YAML and the command line count from 1); -1 = none.
struct InjectedFaults {
  static constexpr double kNever = std::numeric_limits<double>::infinity();

  /// Fraction (0..1) of cyclic replies (TPDOs, MIT replies) dropped at random from
  /// drop_after_s on, independently per frame.
  double drop_fraction = 0.0;
  double drop_after_s = 0.0;
  std::uint64_t seed = 1;  ///< of the drop decisions (deterministic per seed)

  /// From delay_after_s on, every cyclic reply leaves delay_s after the SYNC or command it
  /// answers (the first delayed one opens a gap of delay_s in the feedback).
  double delay_s = 0.0;
  double delay_after_s = 0.0;

  /// From silent_after_s on, the drive of this joint transmits nothing (no PDO, heartbeat, SDO,
  /// EMCY or MIT reply); it still receives and applies commands. With silent_from_power_on, it
  /// is silent from power-on instead (not even its boot-up message: a node that is not there).
  int silent_joint = -1;
  double silent_after_s = 0.0;
  bool silent_from_power_on = false;

  /// From mute_heartbeat_after_s on, for mute_heartbeat_for_s, the CiA 402 drive of this joint
  /// produces no heartbeat (1017h); its PDOs, SDO answers and EMCY still go out. After the mute
  /// the next heartbeat goes out at once.
  int mute_heartbeat_joint = -1;
  double mute_heartbeat_after_s = 0.0;
  double mute_heartbeat_for_s = kNever;

  /// From power-on, the CiA 402 drive of this joint does not switch modes: 6061h (and the mode
  /// in effect) stays 0 "no mode" whatever 6060h says.
  int mode_stuck_joint = -1;

  /// From power-on, the CiA 402 drive of this joint aborts every SDO download to
  /// sdo_abort_index with sdo_abort_code.
  int sdo_abort_joint = -1;
  std::uint16_t sdo_abort_index = 0;
  std::uint32_t sdo_abort_code = 0x08000000;  ///< CiA 301: general error

  /// The CiA 402 drive of this joint reports this device type (1000h) instead of a servo drive
  /// of profile 402 (another device at the node-ID).
  int device_type_joint = -1;
  std::uint32_t device_type = 0x00000191;  ///< profile 401: generic I/O module

  /// At fault_after_s the drive of this joint faults: CiA 402: EMCY with fault_code, error
  /// register bit 0 (generic), 603Fh = fault_code, power state machine to Fault, zero torque;
  /// MIT (no fault report in the protocol): the actuator leaves motor mode and stops replying.
  int fault_joint = -1;
  double fault_after_s = 0.0;
  std::uint16_t fault_code = 0x2310;  ///< CiA 402: continuous over-current (device output side)

  /// From stop_after_s on, no drive transmits anything (a dead bus or a hung plantd).
  double stop_after_s = kNever;
};

/// Drive-side settings of the emulation.
struct DriveEmulatorSettings {
  /// Motor rated torque (6076h) each CiA 402 drive reports, N·m, per joint; used where the
  /// host's units.rated_torque_Nm is 0 (else the drive reports the host's value). Empty: 1 N·m.
  std::vector<double> rated_torque_Nm;
  /// MIT actuators: with no command for this long in motor mode, the torque goes to zero (the
  /// actuator firmware's CAN timeout); 0 = never.
  double mit_timeout_s = 0.1;
  /// The CiA 402 joints have holding brakes: a drive that has left Operation enabled (and not
  /// for Quick stop active, which still brakes electrically) closes its brake after
  /// brake_delay_s, and the joint then stands still whatever the torques; it opens again at
  /// once when the drive is back in Operation enabled. Leaving by "disable operation" (to
  /// Switched on), a drive whose 605Ch is 1 (slow down first, the power-on default) keeps its
  /// last torque until the brake is closed; with 605Ch = 0 (or a manufacturer's code) and by a
  /// fault, the power stage is off at once and the joint is free until the brake has closed.
  /// MIT joints have none.
  bool brakes = false;
  double brake_delay_s = 0.0;
  InjectedFaults faults;
};

}  // namespace ctracc::sim
