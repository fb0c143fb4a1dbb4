// CANopen (CiA 301) codecs against literal frames written out from the specification: NMT,
// heartbeat/boot-up, SYNC, EMCY, expedited and segmented SDO, PDO with mapping; malformed frames
// rejected with a status.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>
#include <vector>

#include "allocation_counter.hpp"
#include "codec_test_support.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/hal/protocol/emcy_text.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/hal/protocol/sync.hpp"

namespace ctracc::hal::protocol {
namespace {

using ::testing::HasSubstr;

using namespace canopen;
using test_support::literal;
using test_support::same_frame;

// ---- NMT node control: 000#cs,node ----
struct NmtCase {
  can::CanFrame frame;
  NmtCommand command;
  std::uint8_t node;
};

TEST(Nmt, LiteralFrames) {
  const std::vector<NmtCase> cases = {
      {literal(0x000, {0x01, 0x05}), NmtCommand::kStart, 5},
      {literal(0x000, {0x01, 0x00}), NmtCommand::kStart, 0},  // all nodes
      {literal(0x000, {0x02, 0x7F}), NmtCommand::kStop, 127},
      {literal(0x000, {0x80, 0x03}), NmtCommand::kEnterPreOperational, 3},
      {literal(0x000, {0x81, 0x01}), NmtCommand::kResetNode, 1},
      {literal(0x000, {0x82, 0x02}), NmtCommand::kResetCommunication, 2},
  };
  for (const NmtCase& c : cases) {
    EXPECT_TRUE(same_frame(encode_nmt(c.command, c.node), c.frame));
    NmtMessage m;
    ASSERT_EQ(decode_nmt(c.frame, m), DecodeStatus::kOk) << test_support::hex(c.frame);
    EXPECT_EQ(m.command, c.command);
    EXPECT_EQ(m.node, c.node);
  }
}

TEST(Nmt, MalformedFrames) {
  NmtMessage m;
  EXPECT_EQ(decode_nmt(literal(0x000, {0x01}), m), DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_nmt(literal(0x000, {0x01, 0x05, 0x00}), m), DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_nmt(literal(0x000, {0x03, 0x05}), m), DecodeStatus::kBadValue);
  EXPECT_EQ(decode_nmt(literal(0x000, {0x01, 0x80}), m), DecodeStatus::kBadValue);  // node 128
  EXPECT_EQ(decode_nmt(literal(0x001, {0x01, 0x05}), m), DecodeStatus::kWrongId);
  can::CanFrame ext = literal(0x000, {0x01, 0x05});
  ext.flags = can::kExtendedId;
  EXPECT_EQ(decode_nmt(ext, m), DecodeStatus::kBadFrameFormat);
  can::CanFrame rtr = literal(0x000, {});
  rtr.flags = can::kRemote;
  EXPECT_EQ(decode_nmt(rtr, m), DecodeStatus::kBadFrameFormat);
}

// ---- Heartbeat / boot-up: 0x700 + node, one state byte ----
TEST(Heartbeat, LiteralFrames) {
  struct C {
    can::CanFrame f;
    std::uint8_t node;
    NmtState state;
  };
  for (const C& c : {C{literal(0x701, {0x00}), 1, NmtState::kBootUp},
                     C{literal(0x704, {0x04}), 4, NmtState::kStopped},
                     C{literal(0x705, {0x05}), 5, NmtState::kOperational},
                     C{literal(0x77F, {0x7F}), 127, NmtState::kPreOperational}}) {
    EXPECT_TRUE(same_frame(encode_heartbeat(c.node, c.state), c.f));
    std::uint8_t node = 0;
    NmtState state{};
    ASSERT_EQ(decode_heartbeat(c.f, node, state), DecodeStatus::kOk);
    EXPECT_EQ(node, c.node);
    EXPECT_EQ(state, c.state);
  }
  std::uint8_t node = 0;
  NmtState state{};
  EXPECT_EQ(decode_heartbeat(literal(0x705, {0x85}), node, state), DecodeStatus::kBadValue);
  EXPECT_EQ(decode_heartbeat(literal(0x705, {0x06}), node, state), DecodeStatus::kBadValue);
  EXPECT_EQ(decode_heartbeat(literal(0x705, {0x05, 0x00}), node, state),
            DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_heartbeat(literal(0x705, {}), node, state), DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_heartbeat(literal(0x700, {0x05}), node, state), DecodeStatus::kWrongId);
  EXPECT_EQ(decode_heartbeat(literal(0x780, {0x05}), node, state), DecodeStatus::kWrongId);
}

// ---- SYNC: 080# (optionally one counter byte 1..240) ----
TEST(Sync, LiteralFrames) {
  EXPECT_TRUE(same_frame(encode_sync(), literal(0x080, {})));
  EXPECT_TRUE(same_frame(encode_sync(7), literal(0x080, {0x07})));
  std::uint8_t counter = 99;
  EXPECT_EQ(decode_sync(literal(0x080, {}), counter), DecodeStatus::kOk);
  EXPECT_EQ(counter, 0);
  EXPECT_EQ(decode_sync(literal(0x080, {0xF0}), counter), DecodeStatus::kOk);
  EXPECT_EQ(counter, 240);
  EXPECT_EQ(decode_sync(literal(0x080, {0x00}), counter), DecodeStatus::kBadValue);
  EXPECT_EQ(decode_sync(literal(0x080, {0xF1}), counter), DecodeStatus::kBadValue);
  EXPECT_EQ(decode_sync(literal(0x080, {0x01, 0x02}), counter), DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_sync(literal(0x081, {}), counter), DecodeStatus::kWrongId);
}

// ---- EMCY: 0x080 + node, error code (LE), error register, 5 manufacturer bytes ----
TEST(Emcy, LiteralFrames) {
  // Node 5: 2310h continuous over-current, error register 01h (generic error), vendor bytes.
  const can::CanFrame f = literal(0x085, {0x10, 0x23, 0x01, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE});
  std::uint8_t node = 0;
  EmcyMessage m;
  ASSERT_EQ(decode_emcy(f, node, m), DecodeStatus::kOk);
  EXPECT_EQ(node, 5);
  EXPECT_EQ(m.error_code, 0x2310);
  EXPECT_EQ(m.error_register, 0x01);
  EXPECT_EQ(m.manufacturer[0], 0xAA);
  EXPECT_EQ(m.manufacturer[4], 0xEE);
  EXPECT_TRUE(same_frame(encode_emcy(5, m), f));
  // Error reset / no error from node 127.
  ASSERT_EQ(decode_emcy(literal(0x0FF, {0, 0, 0, 0, 0, 0, 0, 0}), node, m), DecodeStatus::kOk);
  EXPECT_EQ(node, 127);
  EXPECT_EQ(m.error_code, 0);

  EXPECT_EQ(decode_emcy(literal(0x085, {0x10, 0x23, 0x01, 0, 0, 0, 0}), node, m),
            DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_emcy(literal(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kWrongId);  // that is SYNC
  EXPECT_EQ(decode_emcy(literal(0x100, {0, 0, 0, 0, 0, 0, 0, 0}), node, m), DecodeStatus::kWrongId);
}

// The words for an EMCY: the specific code where CiA 301 or the drive profile defines one, then
// its class from CiA 301's table of error code classes (sub-class by the high byte, else the
// class by the high nibble).
TEST(Emcy, CodeTextsNameTheCodeAndItsClass) {
  EXPECT_EQ(describe_emcy_code(0x2310),
            "2310h continuous over-current (current, device output side)");
  EXPECT_EQ(describe_emcy_code(0x3210), "3210h DC link over-voltage (voltage inside the device)");
  EXPECT_EQ(describe_emcy_code(0x8130),
            "8130h life guard error or heartbeat error (communication)");
  EXPECT_EQ(describe_emcy_code(0x8611), "8611h following error (positioning controller)");
  EXPECT_EQ(describe_emcy_code(0x8250), "8250h RPDO timeout (protocol error)");
  // Codes without a specific meaning here: the sub-class, else the class.
  EXPECT_EQ(describe_emcy_code(0x2399), "2399h current, device output side");
  EXPECT_EQ(describe_emcy_code(0x2A01), "2A01h current");
  EXPECT_EQ(describe_emcy_code(0x5530), "5530h device hardware");
  EXPECT_EQ(describe_emcy_code(0xFF12), "FF12h device specific");
  EXPECT_EQ(describe_emcy_code(0xB000), "B000h reserved class");
  // 00xxh: error reset or no error (CiA 301), whatever the low byte.
  EXPECT_EQ(describe_emcy_code(0x0000), "0000h error reset or no error");
  EXPECT_EQ(describe_emcy_code(0x0042), "0042h error reset or no error");
  EXPECT_EQ(emcy_code_meaning(0x2399), nullptr);
  EXPECT_STREQ(emcy_code_meaning(0x2320), "short circuit or earth leakage");
  // The text without the code (the journal's EMCY_TEXT field).
  EXPECT_EQ(emcy_code_text(0x2310), "continuous over-current (current, device output side)");
  EXPECT_EQ(emcy_code_text(0x2399), "current, device output side");
  EXPECT_EQ(emcy_code_text(0x0000), "error reset or no error");
  for (const std::uint16_t code : {0x0000, 0x1000, 0x2310, 0x8130, 0xB000, 0xFF12}) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%04Xh ", static_cast<unsigned>(code));
    EXPECT_EQ(describe_emcy_code(code), hex + emcy_code_text(code)) << hex;
  }
}

TEST(Emcy, ErrorRegisterBitsAndManufacturerBytes) {
  // 1001h bit by bit (CiA 301): 0 generic, 1 current, 2 voltage, 3 temperature, 4
  // communication, 5 device profile, 6 reserved, 7 manufacturer.
  EXPECT_EQ(describe_error_register(0x00), "none");
  EXPECT_EQ(describe_error_register(0x01), "generic");
  EXPECT_EQ(describe_error_register(0x03), "generic, current");
  EXPECT_EQ(describe_error_register(0x14), "voltage, communication");
  EXPECT_EQ(describe_error_register(0xA8),
            "temperature, device profile specific, "
            "manufacturer specific");
  EXPECT_EQ(describe_error_register(0x40), "reserved bit 6");
  EXPECT_EQ(manufacturer_bytes_text({0xAA, 0x0B, 0x00, 0xDD, 0xEE}), "AA 0B 00 DD EE");
}

TEST(Emcy, DriveFaultCodesInWords) {
  // A JointState::drive_fault code: the EMCY code in words, or the bus's own codes.
  EXPECT_EQ(hal::describe_drive_fault(0x2310),
            "EMCY 2310h continuous over-current (current, device output side)");
  EXPECT_EQ(hal::describe_drive_fault(hal::kDriveFaultStatusword),
            "statusword fault bit set, no EMCY code");
  EXPECT_EQ(hal::describe_drive_fault(hal::kDriveFaultHeartbeatLost),
            "no heartbeat within the consumer time");
  EXPECT_EQ(hal::describe_drive_fault(hal::kDriveFaultRestarted),
            "the drive restarted (boot-up message) and lost its configuration");
  EXPECT_EQ(hal::describe_drive_fault(0x20000), "backend code 131072");
  EXPECT_EQ(hal::describe_drive_fault(0), "none");
}

// ---- SDO, expedited (CiA 301 §7.2.4.3.3 download, §7.2.4.3.6 upload, abort) ----
struct SdoCase {
  const char* what;
  can::CanFrame frame;
  SdoMessage message;
  bool request;  // client -> server (else server -> client)
};

class SdoTable : public ::testing::TestWithParam<SdoCase> {};

TEST_P(SdoTable, EncodesAndDecodesLiteralBytes) {
  const SdoCase& c = GetParam();
  const std::uint8_t node = static_cast<std::uint8_t>(c.frame.id & 0x7F);
  const can::CanFrame encoded =
      c.request ? encode_sdo_request(node, c.message) : encode_sdo_response(node, c.message);
  EXPECT_TRUE(same_frame(encoded, c.frame)) << c.what;
  std::uint8_t got_node = 0;
  SdoMessage m;
  const DecodeStatus s = c.request ? decode_sdo_request(c.frame, got_node, m)
                                   : decode_sdo_response(c.frame, got_node, m);
  ASSERT_EQ(s, DecodeStatus::kOk) << c.what;
  EXPECT_EQ(got_node, node);
  EXPECT_EQ(m.command, c.message.command) << c.what;
  EXPECT_EQ(m.index, c.message.index) << c.what;
  EXPECT_EQ(m.subindex, c.message.subindex) << c.what;
  EXPECT_EQ(m.size, c.message.size) << c.what;
  EXPECT_EQ(m.value, c.message.value) << c.what;
}

INSTANTIATE_TEST_SUITE_P(
    Literal, SdoTable,
    ::testing::Values(
        // Write 6060h:00 = 10 (cyclic synchronous torque), 1 byte: command 2Fh.
        SdoCase{"download 1 byte", literal(0x605, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}),
                sdo_download(0x6060, 0, 10, 1), true},
        // Write 1017h:00 = 100 ms, 2 bytes: 2Bh.
        SdoCase{"download 2 bytes", literal(0x605, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}),
                sdo_download(0x1017, 0, 100, 2), true},
        SdoCase{"download 3 bytes", literal(0x605, {0x27, 0x00, 0x20, 0x05, 0x01, 0x02, 0x03, 0}),
                sdo_download(0x2000, 5, 0x030201, 3), true},
        // Write 1016h:01 = node 7Fh, 100 ms (0x007F0064), 4 bytes: 23h.
        SdoCase{"download 4 bytes",
                literal(0x605, {0x23, 0x16, 0x10, 0x01, 0x64, 0x00, 0x7F, 0x00}),
                sdo_download(0x1016, 1, 0x007F0064, 4), true},
        SdoCase{"download, size not indicated",
                literal(0x605, {0x22, 0x40, 0x60, 0x00, 0x0F, 0x00, 0x00, 0x00}),
                sdo_download(0x6040, 0, 0x0F, 0), true},
        SdoCase{"download response", literal(0x585, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}),
                SdoMessage{SdoCommand::kDownloadResponse, 0x6060, 0, 0, 0}, false},
        // Read 6076h:00 (motor rated torque): 40h.
        SdoCase{"upload request", literal(0x605, {0x40, 0x76, 0x60, 0x00, 0, 0, 0, 0}),
                sdo_upload(0x6076, 0), true},
        // 3000 mN·m in 4 bytes: 43h.
        SdoCase{"upload response 4 bytes",
                literal(0x585, {0x43, 0x76, 0x60, 0x00, 0xB8, 0x0B, 0, 0}),
                SdoMessage{SdoCommand::kUploadResponse, 0x6076, 0, 4, 3000}, false},
        SdoCase{"upload response 2 bytes",
                literal(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0}),
                SdoMessage{SdoCommand::kUploadResponse, 0x6041, 0, 2, 0x0237}, false},
        SdoCase{"upload response 1 byte", literal(0x585, {0x4F, 0x61, 0x60, 0x00, 0x0A, 0, 0, 0}),
                SdoMessage{SdoCommand::kUploadResponse, 0x6061, 0, 1, 10}, false},
        SdoCase{"upload response 3 bytes", literal(0x585, {0x47, 0x00, 0x20, 0x01, 1, 2, 3, 0}),
                SdoMessage{SdoCommand::kUploadResponse, 0x2000, 1, 3, 0x030201}, false},
        // Device type 1000h = 00020192h (profile 402) with the size not indicated: 42h.
        SdoCase{"upload response, size not indicated",
                literal(0x585, {0x42, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}),
                SdoMessage{SdoCommand::kUploadResponse, 0x1000, 0, 0, 0x00020192}, false},
        // Object does not exist: abort 06020000h.
        SdoCase{"abort from server",
                literal(0x585, {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06}),
                sdo_abort(0x2000, 0, 0x06020000), false},
        SdoCase{"abort from client",
                literal(0x605, {0x80, 0x76, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05}),
                sdo_abort(0x6076, 0, 0x05040000), true}));

TEST(Sdo, ExtraBytesBeyondTheIndicatedSizeAreIgnored) {
  // 4Fh: one byte; the other three are "undefined" and must not leak into the value.
  std::uint8_t node = 0;
  SdoMessage m;
  ASSERT_EQ(decode_sdo_response(literal(0x585, {0x4F, 0x61, 0x60, 0x00, 0x0A, 0xFF, 0xFF, 0xFF}),
                                node, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.value, 10u);
}

TEST(Sdo, MalformedFrames) {
  std::uint8_t node = 0;
  SdoMessage m;
  // Block transfers (scs 5 and 6, ccs 5 and 6).
  EXPECT_EQ(decode_sdo_response(literal(0x585, {0xC0, 0, 0, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kUnsupported);
  EXPECT_EQ(decode_sdo_response(literal(0x585, {0xA0, 0, 0, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kUnsupported);
  EXPECT_EQ(decode_sdo_request(literal(0x605, {0xC0, 0, 0, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kUnsupported);
  // scs = 7 does not exist.
  EXPECT_EQ(decode_sdo_response(literal(0x585, {0xE0, 0x60, 0x60, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kBadSpecifier);
  EXPECT_EQ(decode_sdo_request(literal(0x605, {0xE3, 0x60, 0x60, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kBadSpecifier);
  // Wrong DLC, wrong identifiers.
  EXPECT_EQ(decode_sdo_response(literal(0x585, {0x60, 0x60, 0x60, 0x00}), node, m),
            DecodeStatus::kWrongLength);
  EXPECT_EQ(decode_sdo_response(literal(0x580, {0x60, 0x60, 0x60, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kWrongId);
  EXPECT_EQ(decode_sdo_response(literal(0x605, {0x60, 0x60, 0x60, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kWrongId);
  EXPECT_EQ(decode_sdo_request(literal(0x585, {0x40, 0x60, 0x60, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kWrongId);
}

// Segmented upload of 1008h:00 = "ctracc-plantd CiA 402 drive" (27 bytes) from node 5, frame by
// frame as CiA 301 7.2.4.3.6-.8 lay them out: initiate answer 41h (e = 0, s = 1) with the size
// 1Bh in bytes 4..7; segment requests 60h / 70h (ccs 3, toggle 0 / 1); segments cs 0 | t << 4 |
// n << 1 | c, the last one 13h (t = 1, n = 1 unused byte, c = 1).
TEST(Sdo, SegmentedUploadLiteralFrames) {
  std::uint8_t node = 0;
  SdoMessage m;
  ASSERT_EQ(decode_sdo_response(literal(0x585, {0x41, 0x08, 0x10, 0x00, 0x1B, 0, 0, 0}), node, m),
            DecodeStatus::kOk);
  EXPECT_EQ(node, 5);
  EXPECT_EQ(m.command, SdoCommand::kUploadResponse);
  EXPECT_TRUE(m.segmented);
  EXPECT_TRUE(m.size_indicated);
  EXPECT_EQ(m.value, 27u);
  EXPECT_EQ(m.index, 0x1008);
  SdoMessage init{SdoCommand::kUploadResponse, 0x1008, 0, 0, 27};
  init.segmented = init.size_indicated = true;
  EXPECT_TRUE(same_frame(encode_sdo_response(5, init),
                         literal(0x585, {0x41, 0x08, 0x10, 0x00, 0x1B, 0, 0, 0})));
  // Size not indicated: 40h, bytes 4..7 zero.
  init.size_indicated = false;
  EXPECT_TRUE(same_frame(encode_sdo_response(5, init),
                         literal(0x585, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));

  EXPECT_TRUE(
      same_frame(encode_sdo_request(5, sdo_segment(SdoCommand::kUploadSegmentRequest, false)),
                 literal(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_TRUE(
      same_frame(encode_sdo_request(5, sdo_segment(SdoCommand::kUploadSegmentRequest, true)),
                 literal(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0})));
  ASSERT_EQ(decode_sdo_request(literal(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.command, SdoCommand::kUploadSegmentRequest);
  EXPECT_TRUE(m.toggle);

  const char* text = "ctracc-plantd CiA 402 drive";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(text);
  const can::CanFrame segments[4] = {
      literal(0x585, {0x00, 0x63, 0x74, 0x72, 0x61, 0x63, 0x63, 0x2D}),   // "ctracc-"
      literal(0x585, {0x10, 0x70, 0x6C, 0x61, 0x6E, 0x74, 0x64, 0x20}),   // "plantd "
      literal(0x585, {0x00, 0x43, 0x69, 0x41, 0x20, 0x34, 0x30, 0x32}),   // "CiA 402"
      literal(0x585, {0x13, 0x20, 0x64, 0x72, 0x69, 0x76, 0x65, 0x00})};  // " drive"
  for (int k = 0; k < 4; ++k) {
    const std::size_t n = k < 3 ? 7 : 6;
    const SdoMessage seg =
        sdo_segment(SdoCommand::kUploadSegmentResponse, k % 2 == 1, bytes + 7 * k, n, k == 3);
    EXPECT_TRUE(same_frame(encode_sdo_response(5, seg), segments[k])) << k;
    ASSERT_EQ(decode_sdo_response(segments[k], node, m), DecodeStatus::kOk) << k;
    EXPECT_EQ(m.command, SdoCommand::kUploadSegmentResponse);
    EXPECT_EQ(m.toggle, k % 2 == 1) << k;
    EXPECT_EQ(m.last, k == 3) << k;
    ASSERT_EQ(m.length, n) << k;
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(m.data[i], bytes[7 * k + i]) << k << " " << i;
  }
}

// Segmented download of 6040h:00 = 000Fh (2 bytes) to node 5: initiate 21h with the size, answer
// 60h; one segment 0Bh (t = 0, n = 5, c = 1), answer 20h (scs 1, t = 0).
TEST(Sdo, SegmentedDownloadLiteralFrames) {
  EXPECT_TRUE(same_frame(encode_sdo_request(5, sdo_segmented_download(0x6040, 0, 2)),
                         literal(0x605, {0x21, 0x40, 0x60, 0x00, 0x02, 0, 0, 0})));
  std::uint8_t node = 0;
  SdoMessage m;
  ASSERT_EQ(decode_sdo_request(literal(0x605, {0x21, 0x40, 0x60, 0x00, 0x02, 0, 0, 0}), node, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.command, SdoCommand::kDownloadRequest);
  EXPECT_TRUE(m.segmented);
  EXPECT_EQ(m.value, 2u);
  const std::uint8_t cw[2] = {0x0F, 0x00};
  EXPECT_TRUE(same_frame(
      encode_sdo_request(5, sdo_segment(SdoCommand::kDownloadSegmentRequest, false, cw, 2, true)),
      literal(0x605, {0x0B, 0x0F, 0x00, 0, 0, 0, 0, 0})));
  ASSERT_EQ(decode_sdo_request(literal(0x605, {0x0B, 0x0F, 0x00, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.command, SdoCommand::kDownloadSegmentRequest);
  EXPECT_EQ(m.length, 2);
  EXPECT_TRUE(m.last);
  EXPECT_FALSE(m.toggle);
  EXPECT_TRUE(
      same_frame(encode_sdo_response(5, sdo_segment(SdoCommand::kDownloadSegmentResponse, true)),
                 literal(0x585, {0x30, 0, 0, 0, 0, 0, 0, 0})));
  ASSERT_EQ(decode_sdo_response(literal(0x585, {0x20, 0, 0, 0, 0, 0, 0, 0}), node, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.command, SdoCommand::kDownloadSegmentResponse);
  EXPECT_FALSE(m.toggle);
  // A segment of more than 7 bytes cannot be encoded: an abort goes out instead.
  const std::uint8_t eight[8] = {};
  const can::CanFrame f =
      encode_sdo_request(5, sdo_segment(SdoCommand::kDownloadSegmentRequest, false, eight, 8));
  EXPECT_EQ(f.data[0], 0x80);
}

TEST(Sdo, AbortCodeTexts) {
  EXPECT_STREQ(abort_code_text(0x06020000), "object does not exist in the object dictionary");
  EXPECT_STREQ(abort_code_text(0x05040000), "SDO protocol timed out");
  EXPECT_STREQ(abort_code_text(0x12345678), "unknown abort code");
}

// ---- PDO with mapping ----
using cia402::Object;
using cia402::ObjectValues;
using cia402::PdoConfig;
using cia402::PdoLayout;
using cia402::PdoMap;

TEST(Pdo, DefaultLayoutLiteralFrames) {
  const PdoLayout l = PdoLayout::full();
  const PdoMap rpdo1 = cia402::make_pdo_map(l.rpdos[0], false, 5);
  const PdoMap tpdo1 = cia402::make_pdo_map(l.tpdos[0], true, 5);
  const PdoMap tpdo2 = cia402::make_pdo_map(l.tpdos[1], true, 5);
  EXPECT_EQ(rpdo1.cob_id, 0x205u);
  EXPECT_EQ(tpdo1.cob_id, 0x185u);
  EXPECT_EQ(tpdo2.cob_id, 0x285u);

  // RPDO1: controlword 000Fh (enable operation), target torque -100 per mille (FF9Ch).
  ObjectValues out;
  out.controlword = 0x000F;
  out.target_torque = -100;
  EXPECT_TRUE(same_frame(cia402::encode_pdo(rpdo1, out), literal(0x205, {0x0F, 0x00, 0x9C, 0xFF})));

  // TPDO1: statusword 0237h, position actual 12345678h.
  ObjectValues in;
  ASSERT_EQ(cia402::decode_pdo(tpdo1, literal(0x185, {0x37, 0x02, 0x78, 0x56, 0x34, 0x12}), in),
            DecodeStatus::kOk);
  EXPECT_EQ(in.statusword, 0x0237);
  EXPECT_EQ(in.position_actual, 0x12345678);
  EXPECT_TRUE(in.has(Object::kStatusword));
  EXPECT_TRUE(in.has(Object::kPositionActual));
  EXPECT_FALSE(in.has(Object::kVelocityActual));
  // TPDO2: velocity actual -256, torque actual 300 per mille.
  ASSERT_EQ(cia402::decode_pdo(tpdo2, literal(0x285, {0x00, 0xFF, 0xFF, 0xFF, 0x2C, 0x01}), in),
            DecodeStatus::kOk);
  EXPECT_EQ(in.velocity_actual, -256);
  EXPECT_EQ(in.torque_actual, 300);
  EXPECT_TRUE(in.has(Object::kTorqueActual));

  // Drive side: decode the RPDO, encode the TPDO.
  ObjectValues drive;
  ASSERT_EQ(cia402::decode_pdo(rpdo1, literal(0x205, {0x06, 0x00, 0xE8, 0x03}), drive),
            DecodeStatus::kOk);
  EXPECT_EQ(drive.controlword, 0x0006);
  EXPECT_EQ(drive.target_torque, 1000);
  drive.statusword = 0x0231;
  drive.position_actual = -1;
  EXPECT_TRUE(same_frame(cia402::encode_pdo(tpdo1, drive),
                         literal(0x185, {0x31, 0x02, 0xFF, 0xFF, 0xFF, 0xFF})));
}

TEST(Pdo, CompactLayoutAndGaps) {
  const PdoMap compact = cia402::make_pdo_map(PdoLayout::compact().tpdos[0], true, 1);
  EXPECT_EQ(compact.length, 8);
  ObjectValues v;
  ASSERT_EQ(cia402::decode_pdo(compact,
                               literal(0x181, {0x37, 0x02, 0xFF, 0xFF, 0xFF, 0xFF, 0x18, 0xFC}), v),
            DecodeStatus::kOk);
  EXPECT_EQ(v.position_actual, -1);
  EXPECT_EQ(v.torque_actual, -1000);

  // Statusword at 0, torque actual at 4: bytes 2..3 are a gap, encoded as zero.
  const PdoMap gap = cia402::make_pdo_map(
      PdoConfig{3, 0, {{Object::kTorqueActual, 4}, {Object::kStatusword, 0}}}, true, 2);
  EXPECT_EQ(gap.cob_id, 0x382u);
  EXPECT_EQ(gap.length, 6);
  ObjectValues g;
  g.statusword = 0x1234;
  g.torque_actual = -2;
  EXPECT_TRUE(
      same_frame(cia402::encode_pdo(gap, g), literal(0x382, {0x34, 0x12, 0, 0, 0xFE, 0xFF})));
  EXPECT_EQ(cia402::describe(gap), "TPDO3 0x382: statusword@0 torque_actual@4 (6 bytes)");
}

TEST(Pdo, MappingSdoSequenceLiteral) {
  // TPDO1 of node 5 = statusword + position actual, synchronous (type 1): CiA 301 procedure.
  const PdoMap m = cia402::make_pdo_map(PdoLayout::full().tpdos[0], true, 5);
  const std::vector<SdoMessage> seq = cia402::pdo_configuration_sdos(m, 1);
  const std::vector<can::CanFrame> expected = {
      literal(0x605, {0x23, 0x00, 0x18, 0x01, 0x85, 0x01, 0x00, 0x80}),  // 1800h:01 invalid
      literal(0x605, {0x2F, 0x00, 0x18, 0x02, 0x01, 0x00, 0x00, 0x00}),  // 1800h:02 = 1
      literal(0x605, {0x2F, 0x00, 0x1A, 0x00, 0x00, 0x00, 0x00, 0x00}),  // 1A00h:00 = 0
      literal(0x605, {0x23, 0x00, 0x1A, 0x01, 0x10, 0x00, 0x41, 0x60}),  // 6041h:00, 16 bit
      literal(0x605, {0x23, 0x00, 0x1A, 0x02, 0x20, 0x00, 0x64, 0x60}),  // 6064h:00, 32 bit
      literal(0x605, {0x2F, 0x00, 0x1A, 0x00, 0x02, 0x00, 0x00, 0x00}),  // 1A00h:00 = 2
      literal(0x605, {0x23, 0x00, 0x18, 0x01, 0x85, 0x01, 0x00, 0x00}),  // 1800h:01 valid
  };
  ASSERT_EQ(seq.size(), expected.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    EXPECT_TRUE(same_frame(encode_sdo_request(5, seq[i]), expected[i])) << i;
  }
  // RPDO1 of node 2 uses 1400h/1600h; the gap case maps dummy UNSIGNED8 entries (0005h).
  const PdoMap r = cia402::make_pdo_map(PdoLayout::full().rpdos[0], false, 2);
  const std::vector<SdoMessage> rseq = cia402::pdo_configuration_sdos(r, 1);
  EXPECT_TRUE(same_frame(encode_sdo_request(2, rseq[0]),
                         literal(0x602, {0x23, 0x00, 0x14, 0x01, 0x02, 0x02, 0x00, 0x80})));
  EXPECT_TRUE(same_frame(encode_sdo_request(2, rseq[3]),
                         literal(0x602, {0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60})));
  EXPECT_TRUE(same_frame(encode_sdo_request(2, rseq[4]),
                         literal(0x602, {0x23, 0x00, 0x16, 0x02, 0x10, 0x00, 0x71, 0x60})));
  const PdoMap gap = cia402::make_pdo_map(
      PdoConfig{3, 0, {{Object::kStatusword, 0}, {Object::kTorqueActual, 4}}}, true, 2);
  const std::vector<SdoMessage> gseq = cia402::pdo_configuration_sdos(gap, 1);
  ASSERT_EQ(gseq.size(), 3u + 4u + 2u);
  EXPECT_EQ(gseq[4].value, 0x00050008u);
  EXPECT_EQ(gseq[5].value, 0x00050008u);
  EXPECT_EQ(gseq[6].value, 0x60770010u);
  EXPECT_EQ(gseq[7].value, 4u);  // four entries
}

TEST(Pdo, InvalidMappingsAreRefusedWithAReason) {
  const auto refuses = [](const PdoConfig& c, bool transmit, const std::string& needle) {
    EXPECT_THAT([&] { cia402::make_pdo_map(c, transmit, 3); },
                ::testing::ThrowsMessage<std::invalid_argument>(
                    ::testing::AllOf(HasSubstr(needle), HasSubstr("node 3"))))
        << "refusing: " << needle;
  };
  refuses(PdoConfig{1, 0, {}}, true, "no mapped objects");
  refuses(PdoConfig{5, 0, {{Object::kStatusword, 0}}}, true, "PDO number");
  refuses(PdoConfig{1, 0, {{Object::kStatusword, 0}, {Object::kPositionActual, 1}}}, true,
          "overlaps");
  refuses(PdoConfig{1, 0, {{Object::kPositionActual, 6}}}, true, "beyond the 8 bytes");
  refuses(PdoConfig{1, 0, {{Object::kTargetTorque, 0}}}, true, "set-point");
  refuses(PdoConfig{1, 0, {{Object::kStatusword, 0}}}, false, "feedback");
  refuses(PdoConfig{1, 0, {{Object::kStatusword, 0}, {Object::kStatusword, 2}}}, true, "twice");
  refuses(PdoConfig{1, 0x800, {{Object::kStatusword, 0}}}, true, "11 bits");
  // An explicit COB-ID allows PDO numbers beyond the pre-defined four.
  EXPECT_EQ(cia402::make_pdo_map(PdoConfig{9, 0x3A1, {{Object::kStatusword, 0}}}, true, 3).cob_id,
            0x3A1u);
}

TEST(Pdo, MalformedFrames) {
  const PdoMap m = cia402::make_pdo_map(PdoLayout::full().tpdos[0], true, 5);
  ObjectValues v;
  EXPECT_EQ(cia402::decode_pdo(m, literal(0x185, {0x37, 0x02, 0x78, 0x56, 0x34}), v),
            DecodeStatus::kWrongLength);
  EXPECT_EQ(cia402::decode_pdo(m, literal(0x185, {0x37, 0x02, 0x78, 0x56, 0x34, 0x12, 0x00}), v),
            DecodeStatus::kWrongLength);
  EXPECT_EQ(cia402::decode_pdo(m, literal(0x186, {0x37, 0x02, 0x78, 0x56, 0x34, 0x12}), v),
            DecodeStatus::kWrongId);
  EXPECT_EQ(v.present, 0u);  // nothing stored from rejected frames
}

TEST(Codecs, RealTimeCallsDoNotAllocate) {
  const PdoMap m = cia402::make_pdo_map(PdoLayout::full().tpdos[0], true, 5);
  const can::CanFrame tpdo = literal(0x185, {0x37, 0x02, 0x78, 0x56, 0x34, 0x12});
  const can::CanFrame sdo = literal(0x585, {0x43, 0x76, 0x60, 0x00, 0xB8, 0x0B, 0, 0});
  test::NoAllocationScope scope;
  ObjectValues v;
  std::uint8_t node = 0;
  SdoMessage s;
  EmcyMessage e;
  NmtState st{};
  EXPECT_EQ(cia402::decode_pdo(m, tpdo, v), DecodeStatus::kOk);
  EXPECT_EQ(decode_sdo_response(sdo, node, s), DecodeStatus::kOk);
  const can::CanFrame out = cia402::encode_pdo(m, v);
  EXPECT_EQ(out.len, 6);
  EXPECT_EQ(decode_emcy(encode_emcy(3, e), node, e), DecodeStatus::kOk);
  EXPECT_EQ(decode_heartbeat(encode_heartbeat(3, NmtState::kOperational), node, st),
            DecodeStatus::kOk);
  EXPECT_EQ(encode_sync().len, 0);
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace ctracc::hal::protocol
