#pragma once
// The drive side of one CiA 402 servo drive on CANopen (CiA 301 + CiA 402), as ctracc-plantd
// plays it: NMT slave with boot-up and heartbeat producer, heartbeat consumer of the host, an
// expedited SDO server over a small object dictionary (the objects SocketCanBus reads and
// writes, PDO communication and mapping parameters included), synchronous RPDO/TPDO exchange
// on SYNC, the power drive state machine (hal DriveStateMachine) and EMCY on faults. The
// motor itself is outside: the owner sets the actual values before the TPDOs go out and reads
// the torque the power stage applies.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/protocol/cia402_drive.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/sim/drive_frame_sink.hpp"

namespace ctracc::sim {

/// Defects of one drive, from power-on (what sim::InjectedFaults gives a joint's drive): a drive
/// that behaves like this on a real bus, for the host's error paths.
struct Cia402DriveDefects {
  /// No heartbeat production: 1017h is kept and reads back, but no heartbeat goes out (the
  /// boot-up message still does: it is not produced by 1017h). set_heartbeat_muted() changes it.
  bool mute_heartbeat = false;
  /// The drive never switches modes: 6060h takes and reads back the value written, 6061h (and
  /// the mode in effect) stays 0 "no mode" whatever 6060h says, so the drive applies no torque.
  bool mode_stuck = false;
  /// Every SDO download to this index (any sub-index, expedited or segmented) is refused with
  /// this abort code (0 = none): a drive that rejects a value the host needs.
  std::uint16_t sdo_abort_index = 0;
  std::uint32_t sdo_abort_code = 0;
};

struct Cia402DriveEmulatorOptions {
  std::uint8_t node_id = 1;    ///< 1..127
  std::uint8_t interface = 0;  ///< transport interface index of the frames it sends
  /// PDO mapping and communication parameters stored in the drive at power-on (what
  /// configure_pdos: false relies on); transmission type 1 (every SYNC).
  hal::protocol::cia402::PdoLayout stored_pdos = hal::protocol::cia402::PdoLayout::full();
  std::uint32_t device_type = 0x00020192;   ///< 1000h: servo drive (0002h), profile 402 (0192h)
  std::uint32_t rated_torque_mNm = 1000;    ///< 6076h
  std::uint16_t producer_heartbeat_ms = 0;  ///< 1017h at power-on
  /// Identity: 1008h manufacturer device name, 1009h hardware and 100Ah software version
  /// (VISIBLE_STRING, constant; uploaded in segments when longer than 4 bytes), and 1018h
  /// vendor-ID, product code, revision (the serial number is the node-ID).
  std::string device_name = "ctracc-plantd CiA 402 drive";
  std::string hardware_version = "emulated";
  std::string software_version = "ctracc-plantd";
  std::uint32_t vendor_id = 0;
  std::uint32_t product_code = 402;
  std::uint32_t revision = 1;
  Cia402DriveDefects defects;
};

/// Counters of one emulated CiA 402 drive.
struct Cia402DriveCounters {
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts = 0;
  std::uint64_t rpdos = 0;
  std::uint64_t syncs = 0;  ///< SYNCs seen while operational
  std::uint64_t tpdos = 0;
  std::uint64_t heartbeats = 0;
  /// Heartbeats of other nodes received (the host's among them), consumed (1016h) or not.
  std::uint64_t heartbeats_received = 0;
  std::uint64_t emcys = 0;
  std::uint64_t malformed = 0;
};

/// One CiA 402 drive. Not thread-safe; every call gets the current time (CLOCK_MONOTONIC ns, or
/// a test clock). After construction no call allocates.
class Cia402DriveEmulator {
 public:
  using Options = Cia402DriveEmulatorOptions;
  static constexpr std::size_t kPdos = 4;       ///< RPDO1..4, TPDO1..4
  static constexpr std::size_t kConsumers = 4;  ///< 1016h:01..04
  static constexpr std::int8_t kModeNone = 0;   ///< 6060h "no mode assigned"

  explicit Cia402DriveEmulator(Options options);

  /// Power on (or NMT reset node): object dictionary to its power-on values, power state
  /// machine to Switch on disabled, boot-up message, NMT pre-operational.
  void power_on(std::int64_t now_ns, DriveFrameSink& out) noexcept;

  /// rt-safe. A frame from the bus (any identifier; the drive takes what concerns it: NMT,
  /// its SDO requests and RPDOs, heartbeats of the nodes it consumes). SYNC is on_sync().
  void on_frame(const hal::can::CanFrame& frame, std::int64_t now_ns, DriveFrameSink& out) noexcept;

  /// rt-safe. First half of a SYNC: applies the synchronous RPDOs received since the last one
  /// (controlword to the state machine, target torque). False when the drive is not operational
  /// (it then ignores the SYNC).
  bool sync_apply(std::int64_t now_ns, DriveFrameSink& out) noexcept;
  /// rt-safe. Second half: sends the TPDOs due at this SYNC with the actual values set now.
  void sync_transmit(DriveFrameSink& out) noexcept;

  /// rt-safe. Timers: heartbeat production (1017h) and the heartbeat consumers (1016h).
  void poll(std::int64_t now_ns, DriveFrameSink& out) noexcept;

  /// rt-safe. A drive fault with this error code: EMCY, 603Fh, error register, power state
  /// machine through Fault reaction active to Fault (the power stage is off).
  void raise_fault(std::uint16_t error_code, std::uint8_t error_register,
                   DriveFrameSink& out) noexcept;

  /// Actual values of the motor (6064h counts, 606Ch velocity units, 6077h per mille).
  void set_actual(std::int32_t position, std::int32_t velocity, std::int16_t torque) noexcept {
    position_ = position;
    velocity_ = velocity;
    torque_actual_ = torque;
  }
  /// rt-safe. Torque the power stage applies, per mille of 6076h: 6071h while Operation enabled
  /// in cyclic synchronous torque mode, else 0.
  std::int16_t applied_torque_per_mille() const noexcept;

  std::uint8_t node_id() const noexcept { return options_.node_id; }
  hal::protocol::canopen::NmtState nmt_state() const noexcept { return nmt_; }
  hal::protocol::cia402::State power_state() const noexcept { return sm_.state(); }
  std::uint16_t statusword() const noexcept { return sm_.statusword(); }
  std::uint16_t error_code() const noexcept { return error_code_; }
  /// 6061h: the mode in effect (0 with Cia402DriveDefects::mode_stuck).
  std::int8_t mode_display() const noexcept { return mode_; }
  /// 6060h as the host wrote it.
  std::int8_t mode_of_operation() const noexcept { return requested_mode_; }
  /// 6040h: the last controlword received (RPDO or SDO).
  std::uint16_t controlword() const noexcept { return controlword_; }
  /// 6071h, per mille of 6076h, as received (applied_torque_per_mille() is what acts).
  std::int16_t target_torque() const noexcept { return target_torque_; }
  /// The actual values set last (what the last TPDOs carried).
  std::int32_t position_actual() const noexcept { return position_; }
  std::int32_t velocity_actual() const noexcept { return velocity_; }
  std::int16_t torque_actual() const noexcept { return torque_actual_; }
  /// rt-safe. Stops (true) or resumes heartbeat production; the first heartbeat after a mute
  /// goes out at the next poll() if a period has passed since the last one sent.
  void set_heartbeat_muted(bool muted) noexcept { heartbeat_muted_ = muted; }
  bool heartbeat_muted() const noexcept { return heartbeat_muted_; }
  /// 605Ah and 605Ch as the host wrote them (power-on: 2 and 1, CiA 402-2's defaults).
  std::int16_t quick_stop_option_code() const noexcept { return quick_stop_option_; }
  std::int16_t disable_operation_option_code() const noexcept { return disable_operation_option_; }
  std::uint32_t rated_torque_mNm() const noexcept { return rated_mNm_; }
  std::uint16_t producer_heartbeat_ms() const noexcept { return producer_ms_; }
  /// 1016h:sub (1..4): host node << 16 | time in ms.
  std::uint32_t consumer_heartbeat(std::size_t sub) const noexcept {
    return sub >= 1 && sub <= kConsumers ? consumers_[sub - 1].entry : 0;
  }
  /// The PDO map in use (valid and mapped), or nullptr.
  const hal::protocol::cia402::PdoMap* rpdo(std::size_t n) const noexcept;
  const hal::protocol::cia402::PdoMap* tpdo(std::size_t n) const noexcept;
  const Cia402DriveCounters& counters() const noexcept { return counters_; }

 private:
  struct Pdo {
    std::uint8_t number = 1;   ///< 1..4
    std::uint32_t cob_id = 0;  ///< 1400h/1800h:01, bit 31 = invalid
    std::uint8_t transmission_type = 1;
    std::uint8_t count = 0;  ///< 1600h/1A00h:00
    std::array<std::uint32_t, 8> mapping{};
    hal::protocol::cia402::PdoMap map{};  ///< resolved when valid and mapped
    bool active = false;
    std::uint8_t sync_count = 0;  ///< TPDO: SYNCs since the last transmission
  };
  // The SDO transfer in segments under way (CiA 301 §7.2.4.3): one at a time; a new initiate
  // or the client's abort ends it.
  struct SegmentedTransfer {
    bool active = false;
    bool upload = true;
    std::uint16_t index = 0;
    std::uint8_t subindex = 0;
    bool toggle = false;  ///< expected in the next segment
    bool size_known = false;
    std::size_t expected = 0;  ///< download: announced size
    std::size_t offset = 0;    ///< upload: bytes sent so far
    std::size_t size = 0;      ///< upload: bytes to send; download: bytes received
    std::array<std::uint8_t, hal::protocol::canopen::kMaxSdoTransferBytes> bytes{};
  };
  struct Consumer {
    std::uint32_t entry = 0;  ///< node << 16 | ms
    bool armed = false;       ///< monitoring starts with the first heartbeat received
    std::int64_t last_ns = 0;
  };

  void reset_communication() noexcept;
  void reset_application() noexcept;
  void boot(std::int64_t now_ns, DriveFrameSink& out) noexcept;
  void set_nmt(hal::protocol::canopen::NmtState s, DriveFrameSink& out) noexcept;
  void apply_controlword(std::uint16_t controlword, DriveFrameSink& out) noexcept;
  void handle_nmt(const hal::can::CanFrame& f, std::int64_t now_ns, DriveFrameSink& out) noexcept;
  void handle_sdo(const hal::can::CanFrame& f, DriveFrameSink& out) noexcept;
  /// Upload: the value and its size in bytes, or an abort code.
  std::uint32_t sdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                         std::uint8_t& size) const noexcept;
  /// A VISIBLE_STRING object (1008h, 1009h, 100Ah), or nullptr.
  const std::string* string_object(std::uint16_t index) const noexcept;
  /// Whether segment `m` continues the transfer under way; else `r` is the abort.
  bool segment_in_order(const hal::protocol::canopen::SdoMessage& m, bool upload,
                        hal::protocol::canopen::SdoMessage& r) noexcept;
  void sdo_upload_segment(const hal::protocol::canopen::SdoMessage& m,
                          hal::protocol::canopen::SdoMessage& reply) noexcept;
  void sdo_download_segment(const hal::protocol::canopen::SdoMessage& m,
                            hal::protocol::canopen::SdoMessage& reply,
                            DriveFrameSink& out) noexcept;
  /// Download: 0 or an abort code.
  std::uint32_t sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                          std::uint8_t size, DriveFrameSink& out) noexcept;
  std::uint32_t write_pdo_comm(Pdo& p, bool transmit, std::uint8_t sub,
                               std::uint32_t value) noexcept;
  std::uint32_t write_pdo_mapping(Pdo& p, bool transmit, std::uint8_t sub,
                                  std::uint32_t value) noexcept;
  /// Resolves the map of a PDO from its mapping entries; 0 or an abort code.
  std::uint32_t resolve(Pdo& p, bool transmit, std::uint8_t count) noexcept;
  void send(hal::can::CanFrame f, DriveFrameSink::Kind kind, DriveFrameSink& out) noexcept;
  void emcy(std::uint16_t code, DriveFrameSink& out) noexcept;

  Options options_;
  hal::protocol::cia402::DriveStateMachine sm_;
  hal::protocol::canopen::NmtState nmt_ = hal::protocol::canopen::NmtState::kBootUp;
  hal::protocol::cia402::State last_state_ = hal::protocol::cia402::State::kNotReadyToSwitchOn;
  // Object dictionary.
  std::uint8_t error_register_ = 0;
  std::uint16_t producer_ms_ = 0;
  std::array<Consumer, kConsumers> consumers_{};
  std::array<Pdo, kPdos> rpdos_{}, tpdos_{};
  std::array<Pdo, kPdos> stored_rpdos_{}, stored_tpdos_{};  ///< power-on values
  bool stored_valid_ = false;
  std::uint16_t error_code_ = 0;
  std::uint16_t controlword_ = 0;
  std::int8_t mode_ = kModeNone;            // in effect (6061h)
  std::int8_t requested_mode_ = kModeNone;  // 6060h
  bool heartbeat_muted_ = false;
  std::int16_t quick_stop_option_ = 2;
  std::int16_t disable_operation_option_ = 1;
  std::int16_t target_torque_ = 0;
  std::uint32_t rated_mNm_ = 0;
  std::int32_t position_ = 0, velocity_ = 0;
  std::int16_t torque_actual_ = 0;
  // Synchronous RPDO values received since the last SYNC.
  hal::protocol::cia402::ObjectValues pending_{};
  bool has_pending_ = false;
  std::int64_t last_heartbeat_ns_ = 0;
  Cia402DriveCounters counters_;
  SegmentedTransfer segmented_;
};

}  // namespace ctracc::sim
