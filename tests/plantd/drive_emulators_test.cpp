// The emulated drives frame by frame, against literal bytes written out from CiA 301 / CiA 402
// (SDO, NMT, heartbeat, EMCY, PDO mapping and exchange) and from the MIT firmware's layout
// (bgkatz/motorcontrol can.c): what a real drive would answer, including the aborts; and the
// fault injections of the emulation (drive defects, PlantDrives' InjectedFaults) frame by frame.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "../hal/codec_test_support.hpp"
#include "../hal/emulated_drives.hpp"
#include "allocation_counter.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/sim/cia402_drive_emulator.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"
#include "ctracc/sim/mit_actuator_emulator.hpp"
#include "ctracc/sim/plant_drives.hpp"

namespace ctracc::sim {
namespace {

using ::testing::HasSubstr;

using hal::test_support::hex;
using hal::test_support::literal;
namespace cia402 = hal::protocol::cia402;
namespace canopen = hal::protocol::canopen;

struct Recorder final : DriveFrameSink {
  std::vector<hal::can::CanFrame> frames;
  std::vector<Kind> kinds;
  std::vector<std::pair<DriveEvent, std::uint32_t>> events;
  void emit(const hal::can::CanFrame& f, Kind k) noexcept override {
    frames.push_back(f);
    kinds.push_back(k);
  }
  void event(DriveEvent e, std::uint32_t v) noexcept override { events.emplace_back(e, v); }
  std::vector<std::string> take() {
    std::vector<std::string> out;
    for (const auto& f : frames) out.push_back(hex(f));
    frames.clear();
    kinds.clear();
    return out;
  }
  bool saw(DriveEvent e, std::uint32_t v) const {
    for (const auto& [ev, val] : events)
      if (ev == e && val == v) return true;
    return false;
  }
};

constexpr std::int64_t kT0 = 1'000'000'000;

struct Drive {
  Recorder out;
  Cia402DriveEmulator d;
  explicit Drive(Cia402DriveEmulatorOptions o = {}) : d(std::move(o)) { d.power_on(kT0, out); }
  // One request, its one answer.
  std::string ask(std::initializer_list<int> bytes) {
    out.take();
    d.on_frame(literal(0x601, bytes), kT0, out);
    const auto answers = out.take();
    return answers.size() == 1 ? answers[0] : "<" + std::to_string(answers.size()) + " frames>";
  }
  void enable() {
    d.on_frame(literal(0x000, {0x01, 0x01}), kT0, out);  // NMT start node 1
    ask({0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0});        // 6060h = 10
    for (int cw : {0x06, 0x07, 0x0F}) ask({0x2B, 0x40, 0x60, 0x00, cw, 0x00, 0, 0});
    ASSERT_EQ(d.power_state(), cia402::State::kOperationEnabled);
    out.take();
  }
};

// Segmented upload of 1008h (CiA 301 7.2.4.3.6-.8): "ctracc-plantd CiA 402 drive", 27 bytes in
// four segments, toggle 0, 1, 0, 1; the last one 13h (t = 1, n = 1, c = 1). A 4-byte string
// goes expedited. A wrong toggle bit, a segment without a transfer and a write to a read-only
// string are aborted with the CiA 301 codes.
TEST(Cia402DriveEmulator, SegmentedUploadOfTheDeviceName) {
  Drive drive;
  EXPECT_EQ(drive.ask({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}), "581#41 08 10 00 1B 00 00 00");
  EXPECT_EQ(drive.ask({0x60, 0, 0, 0, 0, 0, 0, 0}), "581#00 63 74 72 61 63 63 2D");
  EXPECT_EQ(drive.ask({0x70, 0, 0, 0, 0, 0, 0, 0}), "581#10 70 6C 61 6E 74 64 20");
  EXPECT_EQ(drive.ask({0x60, 0, 0, 0, 0, 0, 0, 0}), "581#00 43 69 41 20 34 30 32");
  EXPECT_EQ(drive.ask({0x70, 0, 0, 0, 0, 0, 0, 0}), "581#13 20 64 72 69 76 65 00");
  // The transfer is over: another segment request is out of place (05040001h).
  EXPECT_EQ(drive.ask({0x60, 0, 0, 0, 0, 0, 0, 0}), "581#80 08 10 00 01 00 04 05");
  // Toggle bit not alternated (05030000h): the second request repeats toggle 0.
  EXPECT_EQ(drive.ask({0x40, 0x09, 0x10, 0x00, 0, 0, 0, 0}), "581#41 09 10 00 08 00 00 00");
  EXPECT_EQ(drive.ask({0x60, 0, 0, 0, 0, 0, 0, 0}), "581#00 65 6D 75 6C 61 74 65");  // "emulate"
  EXPECT_EQ(drive.ask({0x60, 0, 0, 0, 0, 0, 0, 0}), "581#80 09 10 00 00 00 03 05");
  // Strings are read-only (06010002h), whichever way they are written.
  EXPECT_EQ(drive.ask({0x21, 0x08, 0x10, 0x00, 0x03, 0, 0, 0}), "581#80 08 10 00 02 00 01 06");
  EXPECT_EQ(drive.ask({0x23, 0x0A, 0x10, 0x00, 0x41, 0x42, 0x43, 0x44}),
            "581#80 0A 10 00 02 00 01 06");
  Cia402DriveEmulatorOptions o;
  o.software_version = "v1.2";
  Drive short_version(o);
  EXPECT_EQ(short_version.ask({0x40, 0x0A, 0x10, 0x00, 0, 0, 0, 0}), "581#43 0A 10 00 76 31 2E 32");
  // The client's abort ends an upload: the next segment request is out of place.
  EXPECT_EQ(drive.ask({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}), "581#41 08 10 00 1B 00 00 00");
  EXPECT_EQ(drive.ask({0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05}), "<0 frames>");
  EXPECT_EQ(drive.ask({0x60, 0, 0, 0, 0, 0, 0, 0}), "581#80 08 10 00 01 00 04 05");
}

// Segmented download (7.2.4.3.3-.5) of a number: 1017h = 100 ms in one segment 0Bh (t = 0,
// n = 5, c = 1), answered 20h; the value is written when the last segment is in. A size that
// does not fit the object is refused at the initiate (06070010h), a wrong toggle too (05030000h).
TEST(Cia402DriveEmulator, SegmentedDownloadOfANumber) {
  Drive drive;
  EXPECT_EQ(drive.ask({0x21, 0x17, 0x10, 0x00, 0x02, 0, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 0u);
  EXPECT_EQ(drive.ask({0x0B, 0x64, 0x00, 0, 0, 0, 0, 0}), "581#20 00 00 00 00 00 00 00");
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 100u);
  // Two segments of one byte each: toggle 0 then 1.
  EXPECT_EQ(drive.ask({0x21, 0x17, 0x10, 0x00, 0x02, 0, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x0C, 0xC8, 0, 0, 0, 0, 0, 0}), "581#20 00 00 00 00 00 00 00");
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 100u);  // not yet
  EXPECT_EQ(drive.ask({0x1D, 0x00, 0, 0, 0, 0, 0, 0}), "581#30 00 00 00 00 00 00 00");
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 200u);
  // Wrong toggle.
  EXPECT_EQ(drive.ask({0x21, 0x17, 0x10, 0x00, 0x02, 0, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x1B, 0x2C, 0x01, 0, 0, 0, 0, 0}), "581#80 17 10 00 00 00 03 05");
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 200u);
  // 8 bytes for a 2-byte object.
  EXPECT_EQ(drive.ask({0x21, 0x17, 0x10, 0x00, 0x08, 0, 0, 0}), "581#80 17 10 00 10 00 07 06");
  // The announced size is 2, the segments carry 1: refused at the last one.
  EXPECT_EQ(drive.ask({0x21, 0x17, 0x10, 0x00, 0x02, 0, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x0D, 0x05, 0, 0, 0, 0, 0, 0}), "581#80 17 10 00 10 00 07 06");
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 200u);
}

TEST(Cia402DriveEmulator, BootsWithABootUpMessageIntoPreOperational) {
  Drive drive;
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#00"});
  EXPECT_EQ(drive.d.nmt_state(), canopen::NmtState::kPreOperational);
  EXPECT_EQ(drive.d.power_state(), cia402::State::kSwitchOnDisabled);
}

TEST(Cia402DriveEmulator, ExpeditedSdoUploadsAndDownloads) {
  Drive drive;
  // 1000h device type 00020192h (servo drive, profile 402): scs 43 = 4 bytes.
  EXPECT_EQ(drive.ask({0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), "581#43 00 10 00 92 01 02 00");
  // 6041h statusword in Switch on disabled: 0270h (bit 6, quick stop 5, voltage 4, remote 9).
  EXPECT_EQ(drive.ask({0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}), "581#4B 41 60 00 70 02 00 00");
  // 6076h rated torque, 2500 mN m = 09C4h.
  Cia402DriveEmulatorOptions o;
  o.rated_torque_mNm = 2500;
  Drive rated(o);
  EXPECT_EQ(rated.ask({0x40, 0x76, 0x60, 0x00, 0, 0, 0, 0}), "581#43 76 60 00 C4 09 00 00");
  // 6060h = 10 (cyclic synchronous torque): initiate download response 60.
  EXPECT_EQ(drive.ask({0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}), "581#60 60 60 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}), "581#4F 61 60 00 0A 00 00 00");
  // 1017h = 100 ms, read back as 2 bytes.
  EXPECT_EQ(drive.ask({0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0}), "581#4B 17 10 00 64 00 00 00");
  // 1016h:01 = host node 127, 300 ms.
  EXPECT_EQ(drive.ask({0x23, 0x16, 0x10, 0x01, 0x2C, 0x01, 0x7F, 0x00}),
            "581#60 16 10 01 00 00 00 00");
  EXPECT_EQ(drive.d.consumer_heartbeat(1), 0x007F012Cu);
}

TEST(Cia402DriveEmulator, SdoAbortsWithTheCodesOfCiA301) {
  Drive drive;
  // Mode 3 (profile velocity) is not supported: 06090030h value range.
  EXPECT_EQ(drive.ask({0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}), "581#80 60 60 00 30 00 09 06");
  // Writing the statusword: 06010002h read-only.
  EXPECT_EQ(drive.ask({0x2B, 0x41, 0x60, 0x00, 0, 0, 0, 0}), "581#80 41 60 00 02 00 01 06");
  // 2000h does not exist: 06020000h.
  EXPECT_EQ(drive.ask({0x40, 0x00, 0x20, 0x00, 0, 0, 0, 0}), "581#80 00 20 00 00 00 02 06");
  // 1017h has no sub-index 1: 06090011h.
  EXPECT_EQ(drive.ask({0x40, 0x17, 0x10, 0x01, 0, 0, 0, 0}), "581#80 17 10 01 11 00 09 06");
  // Four bytes into the 16-bit controlword: 06070010h length mismatch.
  EXPECT_EQ(drive.ask({0x23, 0x40, 0x60, 0x00, 0x06, 0, 0, 0}), "581#80 40 60 00 10 00 07 06");
  // A segmented download of 8 bytes into 1000h (4 bytes): 06070010h at the initiate.
  EXPECT_EQ(drive.ask({0x21, 0x00, 0x10, 0x00, 8, 0, 0, 0}), "581#80 00 10 00 10 00 07 06");
  // A block download (ccs 6) is not supported: 05040001h.
  EXPECT_EQ(drive.ask({0xC2, 0x00, 0x10, 0x00, 8, 0, 0, 0}), "581#80 00 10 00 01 00 04 05");
  // Two consumer entries for one node: 06040043h.
  drive.ask({0x23, 0x16, 0x10, 0x01, 0x2C, 0x01, 0x7F, 0x00});
  EXPECT_EQ(drive.ask({0x23, 0x16, 0x10, 0x02, 0x2C, 0x01, 0x7F, 0x00}),
            "581#80 16 10 02 43 00 04 06");
  // Another node's SDO is not answered.
  drive.out.take();
  drive.d.on_frame(literal(0x602, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), kT0, drive.out);
  EXPECT_TRUE(drive.out.take().empty());
}

TEST(Cia402DriveEmulator, PdoMappingFollowsTheCiA301Procedure) {
  Drive drive;  // stored: the full layout, TPDO1 = statusword + position
  EXPECT_EQ(drive.ask({0x40, 0x00, 0x1A, 0x00, 0, 0, 0, 0}), "581#4F 00 1A 00 02 00 00 00");
  EXPECT_EQ(drive.ask({0x40, 0x00, 0x1A, 0x02, 0, 0, 0, 0}), "581#43 00 1A 02 20 00 64 60");
  // While TPDO1 is valid its mapping cannot change: 06010000h.
  EXPECT_EQ(drive.ask({0x2F, 0x00, 0x1A, 0x00, 0x00, 0, 0, 0}), "581#80 00 1A 00 00 00 01 06");
  // Invalidate (COB-ID 80000181h), disable the mapping, map position alone.
  EXPECT_EQ(drive.ask({0x23, 0x00, 0x18, 0x01, 0x81, 0x01, 0x00, 0x80}),
            "581#60 00 18 01 00 00 00 00");
  EXPECT_EQ(drive.d.tpdo(0), nullptr);
  // Entries cannot change while sub-index 0 is not 0: 06010000h.
  EXPECT_EQ(drive.ask({0x23, 0x00, 0x1A, 0x01, 0x20, 0x00, 0x64, 0x60}),
            "581#80 00 1A 01 00 00 01 06");
  EXPECT_EQ(drive.ask({0x2F, 0x00, 0x1A, 0x00, 0x00, 0, 0, 0}), "581#60 00 1A 00 00 00 00 00");
  // The controlword is a set-point: not mappable into a TPDO (06040041h).
  EXPECT_EQ(drive.ask({0x23, 0x00, 0x1A, 0x01, 0x10, 0x00, 0x40, 0x60}),
            "581#80 00 1A 01 41 00 04 06");
  EXPECT_EQ(drive.ask({0x23, 0x00, 0x1A, 0x01, 0x20, 0x00, 0x64, 0x60}),
            "581#60 00 1A 01 00 00 00 00");
  // Three 32-bit objects exceed the 64 bits of a PDO: 06040042h.
  drive.ask({0x23, 0x00, 0x1A, 0x02, 0x20, 0x00, 0x6C, 0x60});
  drive.ask({0x23, 0x00, 0x1A, 0x03, 0x20, 0x00, 0x64, 0x60});
  EXPECT_EQ(drive.ask({0x2F, 0x00, 0x1A, 0x00, 0x03, 0, 0, 0}), "581#80 00 1A 00 42 00 04 06");
  EXPECT_EQ(drive.ask({0x2F, 0x00, 0x1A, 0x00, 0x01, 0, 0, 0}), "581#60 00 1A 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x23, 0x00, 0x18, 0x01, 0x81, 0x01, 0x00, 0x00}),
            "581#60 00 18 01 00 00 00 00");
  ASSERT_NE(drive.d.tpdo(0), nullptr);
  EXPECT_EQ(cia402::describe(*drive.d.tpdo(0)), "TPDO1 0x181: position_actual@0 (4 bytes)");
  // Transmission type 255 (event-driven) is not available for TPDOs here: 06090030h.
  EXPECT_EQ(drive.ask({0x2F, 0x00, 0x18, 0x02, 0xFF, 0, 0, 0}), "581#80 00 18 02 30 00 09 06");
}

TEST(Cia402DriveEmulator, SyncAppliesTheRpdoAndAnswersWithTheTpdos) {
  Drive drive;
  drive.enable();
  // RPDO1: controlword 000Fh, target torque 40 per mille; applied at the SYNC, not before.
  drive.d.on_frame(literal(0x201, {0x0F, 0x00, 0x28, 0x00}), kT0, drive.out);
  EXPECT_EQ(drive.d.applied_torque_per_mille(), 0);
  ASSERT_TRUE(drive.d.sync_apply(kT0, drive.out));
  EXPECT_EQ(drive.d.applied_torque_per_mille(), 40);
  drive.d.set_actual(0x00012345, -2, 250);
  drive.d.sync_transmit(drive.out);
  ASSERT_EQ(drive.out.kinds.size(), 2u);
  EXPECT_EQ(drive.out.kinds[0], DriveFrameSink::Kind::kReply);  // what drop/delay act on
  // Statusword 0237h (operation enabled, voltage, quick stop, remote), position, then
  // velocity -2 and torque actual 250 = 00FAh.
  EXPECT_EQ(drive.out.take(),
            (std::vector<std::string>{"181#37 02 45 23 01 00", "281#FE FF FF FF FA 00"}));
  // A short RPDO is not processed: EMCY 8210h.
  drive.d.on_frame(literal(0x201, {0x0F, 0x00, 0x28}), kT0, drive.out);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"081#10 82 00 00 00 00 00 00"});
  // NMT stop: no PDO exchange, no SDO.
  drive.d.on_frame(literal(0x000, {0x02, 0x00}), kT0, drive.out);
  EXPECT_FALSE(drive.d.sync_apply(kT0, drive.out));
  drive.d.sync_transmit(drive.out);
  EXPECT_EQ(drive.ask({0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), "<0 frames>");
}

TEST(Cia402DriveEmulator, HeartbeatProducerAndConsumer) {
  Drive drive;
  drive.enable();
  drive.ask({0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0});           // 1017h = 100 ms
  drive.ask({0x23, 0x16, 0x10, 0x01, 0x2C, 0x01, 0x7F, 0x00});     // host 127, 300 ms
  drive.d.on_frame(literal(0x000, {0x01, 0x00}), kT0, drive.out);  // NMT start all
  drive.out.take();
  drive.d.poll(kT0 + 100'000'000, drive.out);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#05"});
  // No host heartbeat yet: the consumer is not armed, nothing happens.
  drive.d.poll(kT0 + 900'000'000, drive.out);
  EXPECT_EQ(drive.d.power_state(), cia402::State::kOperationEnabled);
  drive.out.take();
  // Armed by the first host heartbeat, fired 300 ms after the last one: EMCY 8130h with the
  // error register's generic and communication bits (11h), pre-operational, Fault.
  drive.d.on_frame(literal(0x77F, {0x05}), kT0 + 1'000'000'000, drive.out);
  drive.d.poll(kT0 + 1'250'000'000, drive.out);
  EXPECT_EQ(drive.d.power_state(), cia402::State::kOperationEnabled);
  drive.out.take();
  drive.d.poll(kT0 + 1'301'000'000, drive.out);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"081#30 81 11 00 00 00 00 00"});
  EXPECT_EQ(drive.d.power_state(), cia402::State::kFault);
  EXPECT_EQ(drive.d.nmt_state(), canopen::NmtState::kPreOperational);
  EXPECT_EQ(drive.d.error_code(), 0x8130);
  EXPECT_TRUE(drive.out.saw(DriveEvent::kHostHeartbeatLost, 127));
  // Fault reset (rising edge of controlword bit 7): EMCY 0000h "error reset".
  EXPECT_EQ(drive.ask({0x2B, 0x40, 0x60, 0x00, 0x80, 0x00, 0, 0}), "<2 frames>");
  EXPECT_EQ(drive.d.power_state(), cia402::State::kSwitchOnDisabled);
  EXPECT_EQ(drive.d.error_code(), 0);
}

TEST(Cia402DriveEmulator, FaultSendsEmcyAndStopsThePowerStage) {
  Drive drive;
  drive.enable();
  drive.d.on_frame(literal(0x201, {0x0F, 0x00, 0x28, 0x00}), kT0, drive.out);
  drive.d.sync_apply(kT0, drive.out);
  drive.d.raise_fault(0x2310, 0x03, drive.out);  // over-current; register: generic + current
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"081#10 23 03 00 00 00 00 00"});
  EXPECT_EQ(drive.d.applied_torque_per_mille(), 0);
  EXPECT_EQ(drive.ask({0x40, 0x3F, 0x60, 0x00, 0, 0, 0, 0}), "581#4B 3F 60 00 10 23 00 00");
  // Statusword 0238h: fault (bit 3), quick stop (5, not active), voltage (4), remote (9).
  EXPECT_EQ(drive.ask({0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}), "581#4B 41 60 00 38 02 00 00");
}

TEST(Cia402DriveEmulator, NmtResetsRestoreThePowerOnValues) {
  Drive drive;
  drive.enable();
  drive.ask({0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0});
  drive.d.on_frame(literal(0x000, {0x82, 0x01}), kT0, drive.out);  // reset communication
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#00"});
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 0);                       // communication object
  EXPECT_EQ(drive.d.power_state(), cia402::State::kOperationEnabled);  // application untouched
  drive.d.on_frame(literal(0x000, {0x81, 0x00}), kT0, drive.out);      // reset node (all nodes)
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#00"});
  EXPECT_EQ(drive.d.power_state(), cia402::State::kSwitchOnDisabled);
  EXPECT_EQ(drive.d.mode_display(), 0);
}

TEST(Cia402DriveEmulator, SyncPathAllocatesNothing) {
  Drive drive;
  drive.enable();
  const hal::can::CanFrame rpdo = literal(0x201, {0x0F, 0x00, 0x28, 0x00});
  drive.out.frames.reserve(4096);
  drive.out.kinds.reserve(4096);
  test::NoAllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    drive.d.on_frame(rpdo, kT0, drive.out);
    drive.d.sync_apply(kT0, drive.out);
    drive.d.sync_transmit(drive.out);
    drive.d.poll(kT0 + k * 1000, drive.out);
    if (drive.out.frames.size() > 4000) {
      drive.out.frames.clear();
      drive.out.kinds.clear();
    }
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Cia402DriveEmulator, RefusesOptionsNoDriveCouldHave) {
  Cia402DriveEmulatorOptions o;
  o.node_id = 0;
  EXPECT_THROW(Cia402DriveEmulator{o}, EmulatorError);
  o.node_id = 5;
  o.rated_torque_mNm = 0;
  EXPECT_THROW(Cia402DriveEmulator{o}, EmulatorError);
}

// Defects (Cia402DriveDefects, what InjectedFaults gives a joint's drive) --------------------

// A muted heartbeat producer: 1017h = 100 ms reads back, but 5 periods pass without a heartbeat
// while SDO answers and TPDOs still go out; unmuted, the heartbeat goes out at the next poll.
TEST(Cia402DriveEmulator, MutedHeartbeatProducerSendsNoHeartbeat) {
  Cia402DriveEmulatorOptions o;
  o.defects.mute_heartbeat = true;
  Drive drive(o);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#00"});  // the boot-up still goes
  drive.enable();
  EXPECT_EQ(drive.ask({0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0}), "581#4B 17 10 00 64 00 00 00");
  EXPECT_TRUE(drive.d.heartbeat_muted());
  for (int k = 1; k <= 50; ++k) {
    const std::int64_t now = kT0 + k * 10'000'000;  // 10 ms steps: 500 ms = 5 periods
    drive.d.sync_apply(now, drive.out);
    drive.d.sync_transmit(drive.out);
    drive.d.poll(now, drive.out);
  }
  const std::vector<std::string> frames = drive.out.take();
  EXPECT_EQ(frames.size(), 100u);  // TPDO1 and TPDO2 at each of the 50 SYNCs, nothing else
  for (const std::string& f : frames)
    EXPECT_TRUE(f.rfind("181#", 0) == 0 || f.rfind("281#", 0) == 0) << f;
  EXPECT_EQ(drive.d.counters().heartbeats, 0u);
  drive.d.set_heartbeat_muted(false);
  drive.d.poll(kT0 + 500'000'001, drive.out);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#05"});
  drive.d.poll(kT0 + 550'000'000, drive.out);
  EXPECT_TRUE(drive.out.take().empty());  // then every 100 ms again
  drive.d.poll(kT0 + 600'000'001, drive.out);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#05"});
}

// A drive that does not switch modes: 6060h = 10 is taken (60h) and reads back 0Ah, 6061h reads
// 0 "no mode"; Operation enabled with a target torque, the power stage applies none.
TEST(Cia402DriveEmulator, StuckModeDisplayStaysZero) {
  Cia402DriveEmulatorOptions o;
  o.defects.mode_stuck = true;
  Drive drive(o);
  drive.enable();  // 6060h = 10, then shutdown, switch on, enable operation
  EXPECT_EQ(drive.ask({0x40, 0x60, 0x60, 0x00, 0, 0, 0, 0}), "581#4F 60 60 00 0A 00 00 00");
  EXPECT_EQ(drive.ask({0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}), "581#4F 61 60 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}), "581#60 60 60 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}), "581#4F 61 60 00 00 00 00 00");
  EXPECT_EQ(drive.d.mode_of_operation(), 10);
  EXPECT_EQ(drive.d.mode_display(), 0);
  EXPECT_EQ(drive.d.power_state(), cia402::State::kOperationEnabled);
  EXPECT_EQ(drive.ask({0x2B, 0x71, 0x60, 0x00, 0x28, 0x00, 0, 0}), "581#60 71 60 00 00 00 00 00");
  EXPECT_EQ(drive.d.target_torque(), 40);
  EXPECT_EQ(drive.d.applied_torque_per_mille(), 0);
  // Without the defect the same sequence displays 10 and applies the torque.
  Drive good;
  good.enable();
  EXPECT_EQ(good.ask({0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}), "581#4F 61 60 00 0A 00 00 00");
  good.ask({0x2B, 0x71, 0x60, 0x00, 0x28, 0x00, 0, 0});
  EXPECT_EQ(good.d.applied_torque_per_mille(), 40);
}

// Every download to 6060h, expedited or segmented, is aborted with 06090030h (value range
// exceeded), LE in bytes 4..7; uploads of it and downloads elsewhere are answered as usual.
TEST(Cia402DriveEmulator, InjectedSdoAbortRefusesEveryDownloadToTheIndex) {
  Cia402DriveEmulatorOptions o;
  o.defects.sdo_abort_index = 0x6060;
  o.defects.sdo_abort_code = 0x06090030;
  Drive drive(o);
  EXPECT_EQ(drive.ask({0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}), "581#80 60 60 00 30 00 09 06");
  EXPECT_EQ(drive.ask({0x2F, 0x60, 0x60, 0x01, 0x0A, 0, 0, 0}), "581#80 60 60 01 30 00 09 06");
  EXPECT_EQ(drive.ask({0x21, 0x60, 0x60, 0x00, 0x01, 0, 0, 0}), "581#80 60 60 00 30 00 09 06");
  EXPECT_EQ(drive.d.mode_of_operation(), 0);
  EXPECT_EQ(drive.ask({0x40, 0x60, 0x60, 0x00, 0, 0, 0, 0}), "581#4F 60 60 00 00 00 00 00");
  EXPECT_EQ(drive.ask({0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}), "581#60 17 10 00 00 00 00 00");
  EXPECT_EQ(drive.d.counters().sdo_aborts, 3u);
  // An index without a code (or a code without an index) is no injection a drive could have.
  Cia402DriveEmulatorOptions half;
  half.defects.sdo_abort_index = 0x6060;
  EXPECT_THROW(Cia402DriveEmulator{half}, EmulatorError);
}

// The heartbeats of other nodes the drive receives are counted, consumed (1016h) or not.
TEST(Cia402DriveEmulator, CountsTheHeartbeatsItReceives) {
  Drive drive;
  drive.d.on_frame(literal(0x77F, {0x05}), kT0, drive.out);
  drive.ask({0x23, 0x16, 0x10, 0x01, 0x2C, 0x01, 0x7F, 0x00});  // consume node 127, 300 ms
  drive.d.on_frame(literal(0x77F, {0x05}), kT0, drive.out);
  drive.d.on_frame(literal(0x702, {0x7F}), kT0, drive.out);
  drive.d.on_frame(literal(0x77F, {0x85}), kT0, drive.out);  // no NMT state: not a heartbeat
  EXPECT_EQ(drive.d.counters().heartbeats_received, 3u);
}

// MIT: replies [id][p15..8][p7..0][v11..4][v3..0|t11..8][t7..0] to the master id; with the
// default ranges p = 0, v = 0, t = 0 encode as 7FFFh, 7FFh, 7FFh (the firmware truncates).
struct Actuator {
  Recorder out;
  MitActuatorEmulator a;
  explicit Actuator(MitActuatorEmulatorOptions o = {}) : a(o) {}
};

TEST(MitActuatorEmulator, MotorModeSpecialsAndReplies) {
  Actuator act;
  act.a.on_frame(literal(0x001, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC}), kT0, 0.0, 0.0,
                 act.out);
  EXPECT_TRUE(act.a.motor_mode());
  EXPECT_EQ(act.out.take(), std::vector<std::string>{"000#01 7F FF 7F F7 FF"});
  // Set zero at 2 rad: the next reply says 0 rad.
  act.a.on_frame(literal(0x001, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFE}), kT0, 2.0, 0.0,
                 act.out);
  EXPECT_EQ(act.out.take(), std::vector<std::string>{"000#01 7F FF 7F F7 FF"});
  EXPECT_DOUBLE_EQ(act.a.zero_rad(), 2.0);
  // Exit motor mode: zero torque, still answered.
  act.a.on_frame(literal(0x001, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFD}), kT0, 2.0, 0.0,
                 act.out);
  EXPECT_FALSE(act.a.motor_mode());
  EXPECT_EQ(act.out.take().size(), 1u);
  // Seven bytes are not a command: no reply.
  act.a.on_frame(literal(0x001, {0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x08}), kT0, 2.0, 0.0,
                 act.out);
  EXPECT_TRUE(act.out.take().empty());
  EXPECT_EQ(act.a.counters().malformed, 1u);
}

TEST(MitActuatorEmulator, ImpedanceCommandAndTimeout) {
  MitActuatorEmulatorOptions o;
  o.timeout_s = 0.1;
  Actuator act(o);
  act.a.on_frame(literal(0x001, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC}), kT0, 0.5, 0.0,
                 act.out);
  // p_des 1 rad, kp 10, kd 0.5 (v_des 0), t_ff 0.5 N m, at p = 0.5 rad, v = 1 rad/s.
  hal::protocol::mit::Command c{1.0, 0.0, 10.0, 0.5, 0.5};
  const hal::can::CanFrame f = hal::protocol::mit::encode_command(1, c, o.ranges);
  hal::protocol::mit::Command sent;  // the command as quantised on the wire
  hal::protocol::mit::Special special{};
  ASSERT_EQ(hal::protocol::mit::decode_command(f, o.ranges, sent, special),
            hal::protocol::DecodeStatus::kOk);
  act.a.on_frame(f, kT0, 0.5, 1.0, act.out);
  const double expected =
      sent.torque_Nm + sent.kp * (sent.position_rad - 0.5) + sent.kd * (sent.velocity_rad_s - 1.0);
  EXPECT_NEAR(act.a.torque_Nm(), expected, 1e-12);
  EXPECT_NEAR(act.a.torque_Nm(), 0.5 + 5.0 - 0.5, 0.1);  // kp arrives as 81/4095 x 500 = 9.89
  // No command for longer than the timeout: torque zero, once.
  act.a.poll(kT0 + 50'000'000, act.out);
  EXPECT_NE(act.a.torque_Nm(), 0.0);
  act.a.poll(kT0 + 150'000'000, act.out);
  EXPECT_EQ(act.a.torque_Nm(), 0.0);
  EXPECT_TRUE(act.out.saw(DriveEvent::kCommandTimeout, 0));
  // A faulted actuator answers nothing.
  act.out.take();
  act.a.fault(act.out);
  act.a.on_frame(f, kT0, 0.5, 1.0, act.out);
  EXPECT_TRUE(act.out.take().empty());
  EXPECT_EQ(act.a.torque_Nm(), 0.0);
}

TEST(MitActuatorEmulator, RefusesBadOptions) {
  MitActuatorEmulatorOptions o;
  o.motor_id = 0;
  EXPECT_THROW(MitActuatorEmulator{o}, EmulatorError);
  o.motor_id = 3;
  o.master_id = 3;
  EXPECT_THROW(MitActuatorEmulator{o}, EmulatorError);
  o.master_id = 0;
  o.ranges.t_min_Nm = 5;
  o.ranges.t_max_Nm = 5;
  EXPECT_THROW(MitActuatorEmulator{o}, EmulatorError);
}

// Fault injections of PlantDrives (InjectedFaults) ---------------------------------------------

hal::SocketCanJointOptions emulated_joint(std::uint8_t node, hal::DriveProtocol p) {
  hal::SocketCanJointOptions j;
  j.name = "joint" + std::to_string(node);
  j.interface = "mem0";
  j.node_id = node;
  j.protocol = p;
  j.units.counts_per_rev = 4096;
  j.mit.master_id = 0x7F0;
  return j;
}

struct Emulation {
  PlantDrives drives;
  explicit Emulation(const InjectedFaults& f,
                     std::vector<hal::DriveProtocol> protocols = {hal::DriveProtocol::kCia402,
                                                                  hal::DriveProtocol::kCia402})
      : drives(hal::test_support::coaxial_plant(Eigen::VectorXd::Zero(protocols.size()),
                                                Eigen::VectorXd::Zero(protocols.size())),
               options(f, protocols)) {}
  static PlantDrivesOptions options(const InjectedFaults& f,
                                    const std::vector<hal::DriveProtocol>& protocols) {
    PlantDrivesOptions o;
    for (std::size_t k = 0; k < protocols.size(); ++k)
      o.joints.push_back(emulated_joint(static_cast<std::uint8_t>(k + 1), protocols[k]));
    o.interfaces = {"mem0"};
    o.settings.faults = f;
    return o;
  }
  void send(const hal::can::CanFrame& f, std::int64_t now) { drives.on_frame(f, now); }
  std::vector<std::string> take(std::int64_t now) {
    std::array<hal::can::CanFrame, 256> buf{};
    std::vector<std::string> out;
    const std::size_t n = drives.take_due(now, buf);
    for (std::size_t i = 0; i < n; ++i) out.push_back(hex(buf[i]));
    return out;
  }
  std::vector<PlantDrivesEvent> events() {
    std::array<PlantDrivesEvent, 64> buf{};
    return {buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(drives.take_events(buf))};
  }
};

// Silence from power-on: the joint's drive is not there at all (no boot-up, no SDO answer), yet
// it receives and applies commands; the other drive boots as usual.
TEST(PlantDrivesFaults, SilenceFromPowerOnSuppressesEvenTheBootUp) {
  InjectedFaults f;
  f.silent_joint = 1;
  f.silent_from_power_on = true;
  Emulation e(f);
  e.drives.power_on(kT0);
  EXPECT_EQ(e.take(kT0), std::vector<std::string>{"701#00"});
  const auto events = e.events();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].kind, PlantEvent::kSilenceBegins);
  EXPECT_EQ(events[0].joint, 1);
  EXPECT_EQ(events[0].time_ns, kT0);
  e.send(literal(0x602, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), kT0);
  e.send(literal(0x601, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), kT0);
  EXPECT_EQ(e.take(kT0), std::vector<std::string>{"581#43 00 10 00 92 01 02 00"});
  e.send(literal(0x000, {0x01, 0x02}), kT0);  // NMT start node 2
  EXPECT_EQ(e.drives.cia402(1)->nmt_state(), canopen::NmtState::kOperational);
  EXPECT_EQ(e.drives.counters().frames_suppressed, 2u);  // its boot-up and its SDO answer
}

// The heartbeat of joint 1 muted from 0.2 s to 0.5 s after the first SYNC: with 1017h = 100 ms
// it goes at 0.1 s, none for three periods while the TPDOs of every SYNC still go, the next at
// 0.5 s at once, then every 100 ms. Joint 2 (1017h = 100 ms too) is not touched.
TEST(PlantDrivesFaults, MutedHeartbeatForAWhileWhileTheOtherFramesFlow) {
  InjectedFaults f;
  f.mute_heartbeat_joint = 0;
  f.mute_heartbeat_after_s = 0.2;
  f.mute_heartbeat_for_s = 0.3;
  Emulation e(f);
  e.drives.power_on(kT0);
  for (int node : {1, 2})
    e.send(literal(0x600 + node, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}), kT0);
  e.send(literal(0x000, {0x01, 0x00}), kT0);  // NMT start all
  e.take(kT0);
  e.events();
  std::vector<int> beats1, beats2;  // ms after the first SYNC
  std::size_t tpdos = 0;
  for (int ms = 0; ms <= 1000; ms += 10) {
    const std::int64_t now = kT0 + std::int64_t{ms} * 1'000'000;
    e.send(literal(0x080, {}), now);  // SYNC (the first one at kT0: time 0 of the schedule)
    e.drives.poll(now);
    for (const std::string& frame : e.take(now)) {
      if (frame == "701#05") beats1.push_back(ms);
      if (frame == "702#05") beats2.push_back(ms);
      if (frame.rfind("181#", 0) == 0 || frame.rfind("281#", 0) == 0) ++tpdos;
    }
  }
  EXPECT_EQ(beats1, (std::vector<int>{100, 500, 600, 700, 800, 900, 1000}));
  EXPECT_EQ(beats2, (std::vector<int>{100, 200, 300, 400, 500, 600, 700, 800, 900, 1000}));
  EXPECT_EQ(tpdos, 2u * 101u);  // TPDO1 and TPDO2 of joint 1 at each SYNC, muted or not
  std::vector<std::pair<PlantEvent, std::int64_t>> mutes;
  for (const auto& ev : e.events()) {
    if (ev.kind == PlantEvent::kMuteBegins || ev.kind == PlantEvent::kMuteEnds)
      mutes.emplace_back(ev.kind, ev.time_ns - kT0);
  }
  EXPECT_EQ(mutes,
            (std::vector<std::pair<PlantEvent, std::int64_t>>{
                {PlantEvent::kMuteBegins, 200'000'000}, {PlantEvent::kMuteEnds, 500'000'000}}));
  PlantDrivesEvent begins;
  begins.joint = 0;
  begins.kind = PlantEvent::kMuteBegins;
  EXPECT_EQ(e.drives.describe(begins), "injected: joint1 (node 1 on mem0) produces no heartbeat");
}

// Mode stuck, SDO abort and device type reach the drive of the joint named, not the other one.
TEST(PlantDrivesFaults, ModeStuckSdoAbortAndDeviceTypeActOnTheirJoint) {
  InjectedFaults f;
  f.mode_stuck_joint = 0;
  f.sdo_abort_joint = 1;
  f.sdo_abort_index = 0x605A;
  f.sdo_abort_code = 0x06090030;
  f.device_type_joint = 1;
  f.device_type = 0x00000191;
  Emulation e(f);
  e.drives.power_on(kT0);
  e.take(kT0);
  for (int node : {1, 2}) {
    e.send(literal(0x600 + node, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}), kT0);  // 6060h = 10
    e.send(literal(0x600 + node, {0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}), kT0);     // 6061h?
    e.send(literal(0x600 + node, {0x2B, 0x5A, 0x60, 0x00, 0x02, 0x00, 0, 0}), kT0);
    e.send(literal(0x600 + node, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), kT0);  // 1000h?
  }
  EXPECT_EQ(e.take(kT0), (std::vector<std::string>{
                             "581#60 60 60 00 00 00 00 00", "581#4F 61 60 00 00 00 00 00",
                             "581#60 5A 60 00 00 00 00 00", "581#43 00 10 00 92 01 02 00",
                             "582#60 60 60 00 00 00 00 00", "582#4F 61 60 00 0A 00 00 00",
                             "582#80 5A 60 00 30 00 09 06", "582#43 00 10 00 91 01 00 00"}));
}

// raise_fault and power_cycle: the drive's own EMCY and boot-up, as the schedule would do.
TEST(PlantDrivesFaults, RaiseFaultAndPowerCycleAJoint) {
  Emulation e({}, {hal::DriveProtocol::kCia402, hal::DriveProtocol::kMit});
  e.drives.power_on(kT0);
  e.take(kT0);
  e.drives.raise_fault(0, 0x3210, kT0 + 1000);
  EXPECT_EQ(e.take(kT0 + 1000), std::vector<std::string>{"081#10 32 01 00 00 00 00 00"});
  EXPECT_EQ(e.drives.cia402(0)->power_state(), cia402::State::kFault);
  EXPECT_EQ(e.drives.cia402(0)->error_code(), 0x3210);
  EXPECT_TRUE(e.drives.power_cycle(0, kT0 + 2000));
  EXPECT_EQ(e.take(kT0 + 2000), std::vector<std::string>{"701#00"});
  EXPECT_EQ(e.drives.cia402(0)->power_state(), cia402::State::kSwitchOnDisabled);
  EXPECT_EQ(e.drives.cia402(0)->error_code(), 0);
  EXPECT_FALSE(e.drives.power_cycle(1, kT0 + 3000));  // MIT: no such thing in the protocol
  e.drives.raise_fault(1, 0, kT0 + 3000);
  EXPECT_TRUE(e.drives.mit(1)->faulted());
}

TEST(PlantDrivesFaults, RefusesInjectionsNoDriveCouldTake) {
  const auto refuses = [](InjectedFaults f, const std::string& needle) {
    EXPECT_THAT(
        [&] {
          Emulation e(f, {hal::DriveProtocol::kCia402, hal::DriveProtocol::kMit});
        },
        ::testing::ThrowsMessage<EmulatorError>(HasSubstr(needle)))
        << "refusing: " << needle;
  };
  InjectedFaults f;
  f.mute_heartbeat_joint = 1;
  refuses(f, "for CiA 402 drives names joint 2, an MIT joint");
  f = {};
  f.mode_stuck_joint = 2;
  refuses(f, "names joint 3 of 2");
  f = {};
  f.sdo_abort_joint = 0;
  refuses(f, "needs an index and an abort code");
  f = {};
  f.mute_heartbeat_joint = 0;
  f.mute_heartbeat_for_s = 0;
  refuses(f, "mute_heartbeat");
}

}  // namespace
}  // namespace ctracc::sim
