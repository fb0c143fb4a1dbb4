// Regressions found by the libFuzzer harnesses of fuzz/ (docs/TESTING.md, "Fuzzing"); each test
// names the harness and the input that found it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "codec_test_support.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/sdo.hpp"

namespace ctracc::hal::protocol {
namespace {

using test_support::literal;

// fuzz_mit: an identifier with bits above the 11 of a standard frame (kExtendedId clear) was
// taken as a motor command; decode_command() checks no identifier, so nothing refused it.
TEST(CodecRegression, StandardFrameWithIdentifierBeyond11BitsIsRefused) {
  const mit::Ranges ranges{};
  mit::Command command;
  mit::Special special = mit::Special::kSetZero;
  // The bytes of a valid command (all codes mid-range), to identifier 0x801.
  const can::CanFrame beyond = literal(0x801, {0x80, 0x00, 0x80, 0x08, 0x00, 0x80, 0x08, 0x00});
  EXPECT_EQ(mit::decode_command(beyond, ranges, command, special), DecodeStatus::kBadFrameFormat);
  // The same bytes to 0x001 are a command.
  const can::CanFrame standard = literal(0x001, {0x80, 0x00, 0x80, 0x08, 0x00, 0x80, 0x08, 0x00});
  ASSERT_EQ(mit::decode_command(standard, ranges, command, special), DecodeStatus::kOk);
  EXPECT_EQ(special, mit::Special::kNone);
  EXPECT_NEAR(command.position_rad, 0.0, 25.0 / 65535);

  // Every codec shares the check: the MIT reply to master 0x000 and an NMT command, both with
  // bit 11 set, are refused as a bad frame format (not as a wrong identifier).
  mit::Reply reply;
  EXPECT_EQ(mit::decode_reply(literal(0x800, {1, 0x80, 0, 0x80, 0x08, 0}), 0x000, ranges, reply),
            DecodeStatus::kBadFrameFormat);
  canopen::NmtMessage nmt;
  EXPECT_EQ(canopen::decode_nmt(literal(0x1000, {0x01, 0x05}), nmt), DecodeStatus::kBadFrameFormat);
  std::uint8_t node = 0;
  canopen::SdoMessage sdo;
  EXPECT_EQ(
      canopen::decode_sdo_response(literal(0x10000585, {0x60, 0, 0x10, 0, 0, 0, 0, 0}), node, sdo),
      DecodeStatus::kBadFrameFormat);
}

// fuzz_mit (input fuzz/corpus/mit/range_overflow, kept in the seed corpus): validate() accepted
// a position range [-1.7e308, 1.7e308], both ends finite, whose span max - min is infinite;
// decode_reply() then turned position code 0 into 0 · inf = NaN.
TEST(CodecRegression, MitRangeWhoseSpanOverflowsIsRefused) {
  mit::Ranges r;
  r.p_min_rad = -1.7e308;
  r.p_max_rad = 1.7e308;
  EXPECT_THAT([&] { mit::validate(r); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::Eq(
                  "MIT range position (p_min_rad, p_max_rad): [-1.7e+308, 1.7e+308] is too wide "
                  "(max - min times 65535 is beyond a double)")))
      << "validate() accepted [-1.7e308, 1.7e308]";
  // A span that is finite, but not 65535 times over (the largest code times the span is the
  // product uint_to_float forms).
  r.p_min_rad = -1e304;
  r.p_max_rad = 1e304;
  EXPECT_THROW(mit::validate(r), std::invalid_argument);
  // The torque range is checked the same way.
  r = mit::Ranges{};
  r.t_min_Nm = -1e304;
  r.t_max_Nm = 1e304;
  EXPECT_THAT([&] { mit::validate(r); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::Eq(
                  "MIT range torque (t_min_Nm, t_max_Nm): [-1e+304, 1e+304] is too wide "
                  "(max - min times 65535 is beyond a double)")))
      << "validate() accepted a torque range of span 2e304";
  // The widest range that is accepted decodes every code to a finite value in the range.
  r = mit::Ranges{};
  r.p_min_rad = -1e300;
  r.p_max_rad = 1e300;
  ASSERT_NO_THROW(mit::validate(r));
  for (const int code : {0x0000, 0x0001, 0x8000, 0xFFFF}) {
    mit::Reply reply;
    ASSERT_EQ(mit::decode_reply(literal(0x000, {1, code >> 8, code & 0xFF, 0x80, 0x08, 0x00}),
                                0x000, r, reply),
              DecodeStatus::kOk);
    EXPECT_TRUE(std::isfinite(reply.position_rad)) << code;
    EXPECT_GE(reply.position_rad, r.p_min_rad) << code;
    EXPECT_LE(reply.position_rad, r.p_max_rad * (1 + 1e-12)) << code;
  }
}

}  // namespace
}  // namespace ctracc::hal::protocol
