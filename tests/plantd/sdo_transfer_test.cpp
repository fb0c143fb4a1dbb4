// The SDO client (SdoClientTransfer) against the emulated drive's server, frame by frame through
// the real codecs: segmented and expedited uploads and downloads end with the right data; and
// against scripted server answers: a toggle error, a size that does not match, an object too
// large for the buffer and a server abort each fail with their CiA 301 abort code, and the abort
// the client must send is the right frame.
#include "ctracc/hal/protocol/sdo_transfer.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "../hal/codec_test_support.hpp"
#include "ctracc/sim/cia402_drive_emulator.hpp"

namespace ctracc::sim {
namespace {

namespace canopen = hal::protocol::canopen;
using hal::test_support::hex;
using hal::test_support::literal;
using Step = canopen::SdoClientTransfer::Step;

struct Sink final : DriveFrameSink {
  std::vector<hal::can::CanFrame> frames;
  void emit(const hal::can::CanFrame& f, Kind) noexcept override { frames.push_back(f); }
  void event(DriveEvent, std::uint32_t) noexcept override {}
};

// Runs a transfer against the emulator of node 3; returns the last step and counts requests.
struct Session {
  Sink sink;
  Cia402DriveEmulator drive;
  int requests = 0;
  explicit Session(Cia402DriveEmulatorOptions o = make_options()) : drive(std::move(o)) {
    drive.power_on(0, sink);
    sink.frames.clear();
  }
  static Cia402DriveEmulatorOptions make_options() {
    Cia402DriveEmulatorOptions o;
    o.node_id = 3;
    return o;
  }
  Step run(canopen::SdoClientTransfer& t) {
    for (;;) {
      ++requests;
      sink.frames.clear();
      drive.on_frame(canopen::encode_sdo_request(3, t.request()), 0, sink);
      if (sink.frames.size() != 1) return Step::kFailed;
      std::uint8_t node = 0;
      canopen::SdoMessage answer;
      if (canopen::decode_sdo_response(sink.frames[0], node, answer) !=
          hal::protocol::DecodeStatus::kOk)
        return Step::kFailed;
      const Step s = t.on_response(answer);
      if (s != Step::kSend) return s;
    }
  }
};

std::string text(const canopen::SdoClientTransfer& t) {
  return {reinterpret_cast<const char*>(t.data()), t.size()};
}

TEST(SdoClientTransfer, UploadsTheIdentityStringsInSegments) {
  Session s;
  canopen::SdoClientTransfer t;
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(s.run(t), Step::kDone) << t.failure();
  EXPECT_TRUE(t.segmented());
  EXPECT_EQ(text(t), "ctracc-plantd CiA 402 drive");
  EXPECT_EQ(s.requests, 5);  // initiate + 4 segments of at most 7 bytes
  t.begin_upload(0x1009, 0);
  s.requests = 0;
  ASSERT_EQ(s.run(t), Step::kDone);
  EXPECT_EQ(text(t), "emulated");
  EXPECT_EQ(s.requests, 3);
  // An expedited answer of a number.
  t.begin_upload(0x1000, 0);
  ASSERT_EQ(s.run(t), Step::kDone);
  EXPECT_FALSE(t.segmented());
  EXPECT_EQ(t.value(), 0x00020192u);
  EXPECT_EQ(t.size(), 4u);
  // A missing object: the server's abort.
  t.begin_upload(0x2345, 0);
  ASSERT_EQ(s.run(t), Step::kFailed);
  EXPECT_TRUE(t.aborted_by_server());
  EXPECT_EQ(t.abort_code(), canopen::kAbortNoObject);
}

TEST(SdoClientTransfer, DownloadsExpeditedOrInSegments) {
  Session s;
  canopen::SdoClientTransfer t;
  const std::uint8_t ms[2] = {0x2C, 0x01};  // 300
  ASSERT_TRUE(t.begin_download(0x1017, 0, ms, 2));
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#2B 17 10 00 2C 01 00 00");
  ASSERT_EQ(s.run(t), Step::kDone);
  EXPECT_EQ(s.drive.producer_heartbeat_ms(), 300u);
  const std::uint8_t ms2[2] = {0xF4, 0x01};  // 500
  ASSERT_TRUE(t.begin_download(0x1017, 0, ms2, 2, true));
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#21 17 10 00 02 00 00 00");
  s.requests = 0;
  ASSERT_EQ(s.run(t), Step::kDone) << t.failure();
  EXPECT_EQ(s.requests, 2);
  EXPECT_EQ(s.drive.producer_heartbeat_ms(), 500u);
  // A string to a read-only object: the server refuses the initiate.
  const std::string name = "renamed drive";
  ASSERT_TRUE(
      t.begin_download(0x1008, 0, reinterpret_cast<const std::uint8_t*>(name.data()), name.size()));
  ASSERT_EQ(s.run(t), Step::kFailed);
  EXPECT_EQ(t.abort_code(), canopen::kAbortReadOnly);
  // Beyond the buffer: refused before anything is sent.
  std::vector<std::uint8_t> big(canopen::kMaxSdoTransferBytes + 1);
  EXPECT_FALSE(t.begin_download(0x2000, 0, big.data(), big.size()));
}

canopen::SdoMessage answer(std::initializer_list<int> bytes) {
  std::uint8_t node = 0;
  canopen::SdoMessage m;
  EXPECT_EQ(canopen::decode_sdo_response(literal(0x583, bytes), node, m),
            hal::protocol::DecodeStatus::kOk);
  return m;
}

TEST(SdoClientTransfer, ScriptedServerErrorsFailWithTheirAbortCodes) {
  canopen::SdoClientTransfer t;
  // Toggle bit not alternated: the first segment comes with t = 1.
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(t.on_response(answer({0x41, 0x08, 0x10, 0x00, 0x0E, 0, 0, 0})), Step::kSend);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#60 00 00 00 00 00 00 00");
  ASSERT_EQ(t.on_response(answer({0x10, 'a', 'b', 'c', 'd', 'e', 'f', 'g'})), Step::kFailed);
  EXPECT_FALSE(t.aborted_by_server());
  EXPECT_EQ(t.abort_code(), canopen::kAbortToggleBit);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#80 08 10 00 00 00 03 05");

  // Announced 14 bytes, delivered 7 with c = 1.
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(t.on_response(answer({0x41, 0x08, 0x10, 0x00, 0x0E, 0, 0, 0})), Step::kSend);
  ASSERT_EQ(t.on_response(answer({0x01, 'a', 'b', 'c', 'd', 'e', 'f', 'g'})), Step::kFailed);
  EXPECT_EQ(t.abort_code(), canopen::kAbortLengthMismatch);
  // Announced 8, delivered 7 + 7.
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(t.on_response(answer({0x41, 0x08, 0x10, 0x00, 0x08, 0, 0, 0})), Step::kSend);
  ASSERT_EQ(t.on_response(answer({0x00, 'a', 'b', 'c', 'd', 'e', 'f', 'g'})), Step::kSend);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#70 00 00 00 00 00 00 00");
  ASSERT_EQ(t.on_response(answer({0x11, 'a', 'b', 'c', 'd', 'e', 'f', 'g'})), Step::kFailed);
  EXPECT_EQ(t.abort_code(), canopen::kAbortLengthMismatch);

  // Larger than the buffer: out of memory (05040005h), at the initiate.
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(t.on_response(answer({0x41, 0x08, 0x10, 0x00, 0x01, 0x01, 0, 0})), Step::kFailed);
  EXPECT_EQ(t.abort_code(), canopen::kAbortOutOfMemory);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#80 08 10 00 05 00 04 05");

  // The server aborts in the middle.
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(t.on_response(answer({0x41, 0x08, 0x10, 0x00, 0x0E, 0, 0, 0})), Step::kSend);
  ASSERT_EQ(t.on_response(answer({0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x06, 0x06})), Step::kFailed);
  EXPECT_TRUE(t.aborted_by_server());
  EXPECT_EQ(t.abort_code(), 0x06060000u);
  EXPECT_STREQ(t.failure(), "access failed due to a hardware error");

  // An answer for another object, and a download answer to an upload.
  t.begin_upload(0x1008, 0);
  EXPECT_EQ(t.on_response(answer({0x4B, 0x09, 0x10, 0x00, 1, 2, 0, 0})), Step::kFailed);
  t.begin_upload(0x1008, 0);
  EXPECT_EQ(t.on_response(answer({0x60, 0x08, 0x10, 0x00, 0, 0, 0, 0})), Step::kFailed);
  EXPECT_EQ(t.abort_code(), canopen::kAbortCommandSpecifier);

  // What goes out when the server stays silent (05040000h).
  t.begin_upload(0x1018, 2);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.timeout_abort())), "603#80 18 10 02 00 00 04 05");
}

TEST(SdoClientTransfer, SegmentedDownloadSplitsIntoSevenByteSegmentsWithAlternatingToggle) {
  canopen::SdoClientTransfer t;
  const std::string data = "0123456789ABCDEF";  // 16 bytes: 7 + 7 + 2
  ASSERT_TRUE(
      t.begin_download(0x2000, 1, reinterpret_cast<const std::uint8_t*>(data.data()), data.size()));
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#21 00 20 01 10 00 00 00");
  ASSERT_EQ(t.on_response(answer({0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0})), Step::kSend);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#00 30 31 32 33 34 35 36");
  ASSERT_EQ(t.on_response(answer({0x20, 0, 0, 0, 0, 0, 0, 0})), Step::kSend);
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#10 37 38 39 41 42 43 44");
  ASSERT_EQ(t.on_response(answer({0x30, 0, 0, 0, 0, 0, 0, 0})), Step::kSend);
  // Last: 2 bytes, n = 5, c = 1, t = 0.
  EXPECT_EQ(hex(canopen::encode_sdo_request(3, t.request())), "603#0B 45 46 00 00 00 00 00");
  // The server answers the last one with the wrong toggle.
  EXPECT_EQ(t.on_response(answer({0x30, 0, 0, 0, 0, 0, 0, 0})), Step::kFailed);
  EXPECT_EQ(t.abort_code(), canopen::kAbortToggleBit);
}

// 50 000 random SDO requests (mostly segment and initiate specifiers, random toggles and
// sizes) into the emulated server: each gets at most one answer, and a clean transfer works
// afterwards. Random answers into the client: it never accepts more than its buffer and every
// answer is a step it can name.
TEST(SdoClientTransfer, RandomFramesOnBothSides) {
  Session s;
  std::mt19937 rng(20261218);
  const int specifiers[] = {0x00, 0x0B, 0x10, 0x1D, 0x21, 0x40, 0x60, 0x70, 0x80, 0x23, 0x2B};
  for (int k = 0; k < 50000; ++k) {
    hal::can::CanFrame f = literal(0x603, {0, 0, 0, 0, 0, 0, 0, 0});
    for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
    if (rng() % 4 != 0)
      f.data[0] = static_cast<std::uint8_t>(specifiers[rng() % 11] ^ (rng() % 16));
    if (rng() % 2 == 0) {
      f.data[1] = 0x08;  // 1008h: the long string
      f.data[2] = 0x10;
      f.data[3] = 0;
    }
    s.sink.frames.clear();
    s.drive.on_frame(f, 0, s.sink);
    ASSERT_LE(s.sink.frames.size(), 1u) << k;
  }
  canopen::SdoClientTransfer t;
  t.begin_upload(0x1008, 0);
  ASSERT_EQ(s.run(t), Step::kDone) << t.failure();
  EXPECT_EQ(text(t), "ctracc-plantd CiA 402 drive");

  for (int k = 0; k < 2000; ++k) {
    t.begin_upload(0x1008, 0);
    for (int step = 0; step < 100; ++step) {
      hal::can::CanFrame f = literal(0x583, {0, 0, 0, 0, 0, 0, 0, 0});
      for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
      if (step == 0) {
        f.data[0] = 0x41;
        f.data[1] = 0x08;
        f.data[2] = 0x10;
        f.data[3] = 0;
        f.data[6] = f.data[7] = 0;  // announced size below 64 KiB
      } else {
        f.data[0] &= 0x1F;  // an upload segment, random toggle, n and c
      }
      std::uint8_t node = 0;
      canopen::SdoMessage m;
      if (canopen::decode_sdo_response(f, node, m) != hal::protocol::DecodeStatus::kOk) continue;
      const Step st = t.on_response(m);
      ASSERT_LE(t.size(), canopen::kMaxSdoTransferBytes);
      if (st != Step::kSend) break;
    }
  }
}

}  // namespace
}  // namespace ctracc::sim
