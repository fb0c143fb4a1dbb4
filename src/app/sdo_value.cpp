#include "ctracc/app/sdo_value.hpp"

#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "ctracc/hal/protocol/sdo.hpp"

namespace ctracc::app {

namespace {

struct TypeInfo {
  SdoValueType type;
  const char* name;
  std::size_t bytes;  // 0: variable
  bool is_signed;
};

constexpr TypeInfo kTypes[] = {
    {SdoValueType::kAuto, "auto", 0, false},   {SdoValueType::kU8, "u8", 1, false},
    {SdoValueType::kU16, "u16", 2, false},     {SdoValueType::kU32, "u32", 4, false},
    {SdoValueType::kI8, "i8", 1, true},        {SdoValueType::kI16, "i16", 2, true},
    {SdoValueType::kI32, "i32", 4, true},      {SdoValueType::kString, "string", 0, false},
    {SdoValueType::kBytes, "bytes", 0, false},
};

const TypeInfo& info(SdoValueType t) {
  for (const TypeInfo& i : kTypes) {
    if (i.type == t) return i;
  }
  return kTypes[0];
}

// A hexadecimal field with an optional 0x prefix or h suffix, at most `max`.
std::uint32_t parse_hex(std::string s, std::uint32_t max, const char* what,
                        const std::string& whole) {
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) s = s.substr(2);
  if (!s.empty() && (s.back() == 'h' || s.back() == 'H')) s.pop_back();
  std::uint32_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v > max) {
    throw std::invalid_argument(
        fmt::format("'{}': the {} must be hexadecimal, 0 to {:X}h", whole, what, max));
  }
  return v;
}

long long parse_integer(const nlohmann::json& value, const char* type) {
  if (value.is_number_integer()) return value.get<long long>();
  if (value.is_number_float()) {
    throw std::invalid_argument(fmt::format("{}: {} is not an integer", type, value.dump()));
  }
  if (!value.is_string()) {
    throw std::invalid_argument(fmt::format("{}: the value must be a number", type));
  }
  const std::string s = value.get<std::string>();
  long long v = 0;
  const bool hex = s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
  const char* first = s.data() + (hex ? 2 : 0);
  const auto [end, ec] = std::from_chars(first, s.data() + s.size(), v, hex ? 16 : 10);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size()) {
    throw std::invalid_argument(
        fmt::format("{}: '{}' is not a number (decimal, or hexadecimal with 0x)", type, s));
  }
  return v;
}

}  // namespace

SdoValueType parse_sdo_type(const std::string& name) {
  for (const TypeInfo& i : kTypes) {
    if (name == i.name) return i.type;
  }
  throw std::invalid_argument(
      fmt::format("unknown SDO type '{}' (u8, u16, u32, i8, i16, i32, string, bytes, auto)", name));
}

const char* to_string(SdoValueType type) noexcept {
  return info(type).name;
}

SdoAddress parse_sdo_address(const std::string& text) {
  const std::size_t colon = text.find(':');
  SdoAddress a;
  a.index = static_cast<std::uint16_t>(parse_hex(text.substr(0, colon), 0xFFFF, "index", text));
  if (colon != std::string::npos) {
    a.subindex =
        static_cast<std::uint8_t>(parse_hex(text.substr(colon + 1), 0xFF, "sub-index", text));
  }
  return a;
}

std::vector<std::uint8_t> encode_sdo_value(SdoValueType type, const nlohmann::json& value) {
  const TypeInfo& t = info(type);
  std::vector<std::uint8_t> bytes;
  switch (type) {
    case SdoValueType::kAuto:
      throw std::invalid_argument(
          "a write needs a type (u8, u16, u32, i8, i16, i32, string, bytes)");
    case SdoValueType::kString: {
      if (!value.is_string()) throw std::invalid_argument("string: the value must be text");
      const std::string s = value.get<std::string>();
      for (const char c : s) {
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7E) {
          throw std::invalid_argument(
              "string: a VISIBLE_STRING holds printable ASCII only (20h to 7Eh)");
        }
      }
      bytes.assign(s.begin(), s.end());
      break;
    }
    case SdoValueType::kBytes: {
      if (!value.is_string()) throw std::invalid_argument("bytes: the value must be hex digits");
      std::string digits;
      for (const char c : value.get<std::string>()) {
        if (c == ' ' || c == ':' || c == '-') continue;
        if (!std::isxdigit(static_cast<unsigned char>(c))) {
          throw std::invalid_argument(
              fmt::format("bytes: '{}' is not a hex digit", std::string(1, c)));
        }
        digits += c;
      }
      if (digits.size() % 2 != 0) throw std::invalid_argument("bytes: an odd number of hex digits");
      for (std::size_t i = 0; i < digits.size(); i += 2) {
        bytes.push_back(static_cast<std::uint8_t>(std::stoul(digits.substr(i, 2), nullptr, 16)));
      }
      break;
    }
    default: {
      const long long v = parse_integer(value, t.name);
      const int bits = static_cast<int>(8 * t.bytes);
      const long long lo = t.is_signed ? -(1LL << (bits - 1)) : 0;
      const long long hi = t.is_signed ? (1LL << (bits - 1)) - 1 : (1LL << bits) - 1;
      if (v < lo || v > hi) {
        throw std::invalid_argument(fmt::format("{}: {} is outside {} to {}", t.name, v, lo, hi));
      }
      const auto u = static_cast<std::uint64_t>(v);
      for (std::size_t i = 0; i < t.bytes; ++i)
        bytes.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
      break;
    }
  }
  if (bytes.size() > hal::protocol::canopen::kMaxSdoTransferBytes) {
    throw std::invalid_argument(fmt::format("{} bytes: at most {} in one transfer", bytes.size(),
                                            hal::protocol::canopen::kMaxSdoTransferBytes));
  }
  return bytes;
}

std::string sdo_bytes_text(const std::uint8_t* data, std::size_t size) {
  std::string s;
  for (std::size_t i = 0; i < size; ++i) s += fmt::format("{}{:02X}", i == 0 ? "" : " ", data[i]);
  return s;
}

nlohmann::json decode_sdo_value(SdoValueType type, const std::uint8_t* data, std::size_t size) {
  const TypeInfo& t = info(type);
  const auto number = [&](std::size_t n, bool is_signed) -> nlohmann::json {
    std::uint64_t u = 0;
    for (std::size_t i = 0; i < n; ++i) u |= std::uint64_t{data[i]} << (8 * i);
    if (is_signed && n > 0 && (u >> (8 * n - 1)) != 0) {
      return static_cast<long long>(u) - (1LL << (8 * n));
    }
    return u;
  };
  switch (type) {
    case SdoValueType::kString: {
      std::string s(reinterpret_cast<const char*>(data), size);
      while (!s.empty() && s.back() == '\0') s.pop_back();
      return s;
    }
    case SdoValueType::kBytes:
      return sdo_bytes_text(data, size);
    case SdoValueType::kAuto: {
      if (size >= 1 && size <= 4) return number(size, false);
      bool printable = size > 0;
      std::size_t n = size;
      while (n > 0 && data[n - 1] == 0) --n;
      for (std::size_t i = 0; i < n; ++i)
        printable = printable && data[i] >= 0x20 && data[i] <= 0x7E;
      if (printable) return std::string(reinterpret_cast<const char*>(data), n);
      return sdo_bytes_text(data, size);
    }
    default:
      if (size < t.bytes) {
        throw std::invalid_argument(fmt::format("the drive sent {} byte{}, {} needs {}", size,
                                                size == 1 ? "" : "s", t.name, t.bytes));
      }
      return number(t.bytes, t.is_signed);
  }
}

}  // namespace ctracc::app
