// The emulated drives frame by frame, against literal bytes written out from CiA 301 / CiA 402
// (SDO, NMT, heartbeat, EMCY, PDO mapping and exchange) and from the MIT firmware's layout
// (bgkatz/motorcontrol can.c): what a real drive would answer, including the aborts.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "../hal/codec_test_support.hpp"
#include "allocation_counter.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/sim/cia402_drive_emulator.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"
#include "ctracc/sim/mit_actuator_emulator.hpp"

namespace ctracc::sim {
namespace {

using hal::test_support::hex;
using hal::test_support::literal;
namespace ds = hal::protocol::cia402;
namespace co = hal::protocol::canopen;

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
    ASSERT_EQ(d.power_state(), ds::State::kOperationEnabled);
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
  EXPECT_EQ(drive.d.nmt_state(), co::NmtState::kPreOperational);
  EXPECT_EQ(drive.d.power_state(), ds::State::kSwitchOnDisabled);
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
  EXPECT_EQ(ds::describe(*drive.d.tpdo(0)), "TPDO1 0x181: position_actual@0 (4 bytes)");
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
  EXPECT_EQ(drive.d.power_state(), ds::State::kOperationEnabled);
  drive.out.take();
  // Armed by the first host heartbeat, fired 300 ms after the last one: EMCY 8130h with the
  // error register's generic and communication bits (11h), pre-operational, Fault.
  drive.d.on_frame(literal(0x77F, {0x05}), kT0 + 1'000'000'000, drive.out);
  drive.d.poll(kT0 + 1'250'000'000, drive.out);
  EXPECT_EQ(drive.d.power_state(), ds::State::kOperationEnabled);
  drive.out.take();
  drive.d.poll(kT0 + 1'301'000'000, drive.out);
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"081#30 81 11 00 00 00 00 00"});
  EXPECT_EQ(drive.d.power_state(), ds::State::kFault);
  EXPECT_EQ(drive.d.nmt_state(), co::NmtState::kPreOperational);
  EXPECT_EQ(drive.d.error_code(), 0x8130);
  EXPECT_TRUE(drive.out.saw(DriveEvent::kHostHeartbeatLost, 127));
  // Fault reset (rising edge of controlword bit 7): EMCY 0000h "error reset".
  EXPECT_EQ(drive.ask({0x2B, 0x40, 0x60, 0x00, 0x80, 0x00, 0, 0}), "<2 frames>");
  EXPECT_EQ(drive.d.power_state(), ds::State::kSwitchOnDisabled);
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
  EXPECT_EQ(drive.d.producer_heartbeat_ms(), 0);                   // communication object
  EXPECT_EQ(drive.d.power_state(), ds::State::kOperationEnabled);  // application untouched
  drive.d.on_frame(literal(0x000, {0x81, 0x00}), kT0, drive.out);  // reset node (all nodes)
  EXPECT_EQ(drive.out.take(), std::vector<std::string>{"701#00"});
  EXPECT_EQ(drive.d.power_state(), ds::State::kSwitchOnDisabled);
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

}  // namespace
}  // namespace ctracc::sim
