// ctraccctl sdo's values: object addresses as typed, every type's range edges in CANopen's
// little-endian bytes, decoding with sign extension, and the errors naming what was wrong.
#include "ctracc/app/sdo_value.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ctracc::app {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(SdoValue, AddressesInEveryHexSpelling) {
  for (const char* text : {"6041:00", "0x6041:0", "6041h:00h", "6041"}) {
    const SdoAddress a = parse_sdo_address(text);
    EXPECT_EQ(a.index, 0x6041) << text;
    EXPECT_EQ(a.subindex, 0) << text;
  }
  EXPECT_EQ(parse_sdo_address("1018:4").subindex, 4);
  EXPECT_EQ(parse_sdo_address("1a00:FF").index, 0x1A00);
  EXPECT_EQ(error_of([] { parse_sdo_address("10000:0"); }),
            "'10000:0': the index must be hexadecimal, 0 to FFFFh");
  EXPECT_EQ(error_of([] { parse_sdo_address("6041:100"); }),
            "'6041:100': the sub-index must be hexadecimal, 0 to FFh");
  EXPECT_EQ(error_of([] { parse_sdo_address("60g1"); }),
            "'60g1': the index must be hexadecimal, 0 to FFFFh");
  EXPECT_EQ(error_of([] { parse_sdo_address(""); }),
            "'': the index must be hexadecimal, 0 to FFFFh");
}

TEST(SdoValue, NumbersAreLittleEndianWithinTheirRange) {
  EXPECT_EQ(encode_sdo_value(SdoValueType::kU16, 250), (Bytes{0xFA, 0x00}));
  EXPECT_EQ(encode_sdo_value(SdoValueType::kU16, "0xFFFF"), (Bytes{0xFF, 0xFF}));
  EXPECT_EQ(encode_sdo_value(SdoValueType::kU32, "305419896"), (Bytes{0x78, 0x56, 0x34, 0x12}));
  EXPECT_EQ(encode_sdo_value(SdoValueType::kI8, -128), (Bytes{0x80}));
  EXPECT_EQ(encode_sdo_value(SdoValueType::kI16, "-2"), (Bytes{0xFE, 0xFF}));
  EXPECT_EQ(encode_sdo_value(SdoValueType::kI32, -1), (Bytes{0xFF, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(encode_sdo_value(SdoValueType::kU8, 255), (Bytes{0xFF}));
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kU8, 256); }),
            "u8: 256 is outside 0 to 255");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kU16, "70000"); }),
            "u16: 70000 is outside 0 to 65535");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kI8, 128); }),
            "i8: 128 is outside -128 to 127");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kU32, -1); }),
            "u32: -1 is outside 0 to 4294967295");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kU16, "12abc"); }),
            "u16: '12abc' is not a number (decimal, or hexadecimal with 0x)");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kU16, 1.5); }),
            "u16: 1.5 is not an integer");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kAuto, 1); }),
            "a write needs a type (u8, u16, u32, i8, i16, i32, string, bytes)");
}

TEST(SdoValue, StringsAndBytes) {
  EXPECT_EQ(encode_sdo_value(SdoValueType::kString, "arm 1"), (Bytes{'a', 'r', 'm', ' ', '1'}));
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kString, "tab\there"); }),
            "string: a VISIBLE_STRING holds printable ASCII only (20h to 7Eh)");
  EXPECT_EQ(encode_sdo_value(SdoValueType::kBytes, "0f 00:a1"), (Bytes{0x0F, 0x00, 0xA1}));
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kBytes, "0f0"); }),
            "bytes: an odd number of hex digits");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kBytes, "zz"); }),
            "bytes: 'z' is not a hex digit");
  EXPECT_EQ(error_of([] { encode_sdo_value(SdoValueType::kBytes, std::string(514, '0')); }),
            "257 bytes: at most 256 in one transfer");
}

TEST(SdoValue, DecodingNamesTooShortAnswers) {
  const std::uint8_t d[] = {0xFE, 0xFF, 0x00, 0x80};
  EXPECT_EQ(decode_sdo_value(SdoValueType::kU16, d, 4), 65534);
  EXPECT_EQ(decode_sdo_value(SdoValueType::kI16, d, 2), -2);
  EXPECT_EQ(decode_sdo_value(SdoValueType::kI32, d, 4), -2147418114LL);  // 8000FFFEh
  EXPECT_EQ(decode_sdo_value(SdoValueType::kU32, d, 4), 0x8000FFFEu);
  EXPECT_EQ(decode_sdo_value(SdoValueType::kBytes, d, 3), "FE FF 00");
  EXPECT_EQ(decode_sdo_value(SdoValueType::kAuto, d, 2), 65534);
  EXPECT_EQ(error_of([&] { decode_sdo_value(SdoValueType::kU32, d, 2); }),
            "the drive sent 2 bytes, u32 needs 4");
  const std::uint8_t text[] = {'d', 'r', 'i', 'v', 'e', 0, 0};
  EXPECT_EQ(decode_sdo_value(SdoValueType::kAuto, text, 7), "drive");
  EXPECT_EQ(decode_sdo_value(SdoValueType::kString, text, 7), "drive");
  const std::uint8_t binary[] = {1, 2, 3, 4, 5};
  EXPECT_EQ(decode_sdo_value(SdoValueType::kAuto, binary, 5), "01 02 03 04 05");
  EXPECT_EQ(parse_sdo_type("i16"), SdoValueType::kI16);
  EXPECT_EQ(error_of([] { parse_sdo_type("float"); }),
            "unknown SDO type 'float' (u8, u16, u32, i8, i16, i32, string, bytes, auto)");
}

}  // namespace
}  // namespace ctracc::app
