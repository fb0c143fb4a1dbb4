#pragma once
// The values of `ctraccctl sdo` (docs/OPERATIONS.md, "SDO access"): an object's address as typed
// on the command line ("6041:00", "0x1018:2", "1008h"), the data types it can read and write
// (CiA 301 UNSIGNED8/16/32, INTEGER8/16/32, VISIBLE_STRING, raw bytes), and the bytes of a value
// in CANopen's little-endian order. Bad input throws std::invalid_argument naming what was
// wrong.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ctracc::app {

enum class SdoValueType : std::uint8_t { kAuto, kU8, kU16, kU32, kI8, kI16, kI32, kString, kBytes };

/// "u8", "u16", "u32", "i8", "i16", "i32", "string", "bytes", "auto".
SdoValueType parse_sdo_type(const std::string& name);
const char* to_string(SdoValueType type) noexcept;

struct SdoAddress {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
};
/// "INDEX[:SUB]", both hexadecimal (an optional 0x prefix or h suffix); SUB defaults to 0.
SdoAddress parse_sdo_address(const std::string& text);

/// The bytes to download: a number (JSON number or a decimal/0x-hex string) within the type's
/// range, a string (string), or hex digits in pairs (bytes). kAuto is refused: a write names its
/// type.
std::vector<std::uint8_t> encode_sdo_value(SdoValueType type, const nlohmann::json& value);

/// An uploaded value: a number for the integer types (the drive must have sent at least the
/// type's size), the text for string (trailing NULs dropped), "0F 00" for bytes; kAuto: a
/// number up to 4 bytes, else the text when printable, else the bytes.
nlohmann::json decode_sdo_value(SdoValueType type, const std::uint8_t* data, std::size_t size);

/// "0F 00 A1".
std::string sdo_bytes_text(const std::uint8_t* data, std::size_t size);

}  // namespace ctracc::app
