#pragma once
// Object dictionary entries of CiA 402 (drives and motion control) and CiA 301 used by the host.

#include <cstddef>
#include <cstdint>

namespace ctracc::hal::protocol::cia402 {

/// Process-data objects a PDO can carry between host and drive.
enum class Object : std::uint8_t {
  kControlword,              ///< 6040h UNSIGNED16, host -> drive
  kTargetTorque,             ///< 6071h INTEGER16, per mille of motor rated torque, host -> drive
  kStatusword,               ///< 6041h UNSIGNED16
  kPositionActual,           ///< 6064h INTEGER32, position units (encoder counts)
  kVelocityActual,           ///< 606Ch INTEGER32, velocity units
  kTorqueActual,             ///< 6077h INTEGER16, per mille of motor rated torque
  kModesOfOperationDisplay,  ///< 6061h INTEGER8
  kErrorCode,                ///< 603Fh UNSIGNED16
};
inline constexpr std::size_t kObjectCount = 8;

struct ObjectInfo {
  std::uint16_t index;
  std::uint8_t subindex;
  std::uint8_t bytes;
  bool is_signed;
  bool host_to_drive;  ///< belongs in an RPDO (else in a TPDO)
  const char* name;
};

/// Dictionary entry of a process-data object.
const ObjectInfo& object_info(Object object) noexcept;

// Other entries the start-up sequence reads or writes.
inline constexpr std::uint16_t kDeviceType = 0x1000;     ///< UNSIGNED32, low word = profile (402)
inline constexpr std::uint16_t kErrorRegister = 0x1001;  ///< UNSIGNED8
inline constexpr std::uint16_t kConsumerHeartbeat = 0x1016;  ///< UNSIGNED32: node << 16 | time ms
inline constexpr std::uint16_t kProducerHeartbeat = 0x1017;  ///< UNSIGNED16, ms
inline constexpr std::uint16_t kRpdoCommunication = 0x1400;  ///< + (n - 1)
inline constexpr std::uint16_t kRpdoMapping = 0x1600;        ///< + (n - 1)
inline constexpr std::uint16_t kTpdoCommunication = 0x1800;  ///< + (n - 1)
inline constexpr std::uint16_t kTpdoMapping = 0x1A00;        ///< + (n - 1)
inline constexpr std::uint16_t kErrorCodeIndex = 0x603F;
inline constexpr std::uint16_t kControlwordIndex = 0x6040;
inline constexpr std::uint16_t kStatuswordIndex = 0x6041;
inline constexpr std::uint16_t kModesOfOperation = 0x6060;  ///< INTEGER8
inline constexpr std::uint16_t kModesOfOperationDisplayIndex = 0x6061;
inline constexpr std::uint16_t kTargetTorqueIndex = 0x6071;
inline constexpr std::uint16_t kMotorRatedTorque = 0x6076;  ///< UNSIGNED32, mN·m
/// Quick stop option code, INTEGER16 (CiA 402-2 §8.4.1): what Quick stop does. 0 disable the
/// drive function; 1 slow down on the slow down ramp, 2 on the quick stop ramp, 3 at the current
/// limit, 4 at the voltage limit, then Switch on disabled; 5..8 the same but stay in Quick stop
/// active; negative: manufacturer-specific.
inline constexpr std::uint16_t kQuickStopOptionCode = 0x605A;
/// Disable operation option code, INTEGER16 (CiA 402-2 §8.4.3): what transition 5 (Operation
/// enabled -> Switched on) does. 0 disable the drive function (the motor coasts, a holding
/// brake closes); 1 slow down on the slow down ramp, then disable; negative: manufacturer.
inline constexpr std::uint16_t kDisableOperationOptionCode = 0x605C;
inline constexpr std::uint16_t kDeviceProfile402 = 402;
inline constexpr std::int8_t kModeCyclicSynchronousTorque = 10;  ///< CiA 402 mode "cst"

}  // namespace ctracc::hal::protocol::cia402
