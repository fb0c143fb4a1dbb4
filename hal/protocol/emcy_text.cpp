#include "ctracc/hal/protocol/emcy_text.hpp"

#include <cstdio>

namespace ctracc::hal::protocol::canopen {

namespace {

struct CodeText {
  std::uint16_t code;
  const char* text;
};

// Specific codes. CiA 301 (communication, protocol) and the drive profile's codes of CiA 402 /
// IEC 61800-7-201 that drives report in practice. Sorted by code.
constexpr CodeText kSpecific[] = {
    {0x2310, "continuous over-current"},
    {0x2320, "short circuit or earth leakage"},
    {0x2330, "earth leakage"},
    {0x2340, "short circuit"},
    {0x3110, "mains over-voltage"},
    {0x3120, "mains under-voltage"},
    {0x3210, "DC link over-voltage"},
    {0x3220, "DC link under-voltage"},
    {0x4210, "excess temperature device"},
    {0x4310, "excess temperature drive"},
    {0x6320, "parameter error"},
    {0x7121, "motor blocked"},
    {0x8110, "CAN overrun (objects lost)"},
    {0x8120, "CAN in error passive mode"},
    {0x8130, "life guard error or heartbeat error"},
    {0x8140, "recovered from bus off"},
    {0x8150, "CAN-ID collision"},
    {0x8210, "PDO not processed due to length error"},
    {0x8220, "PDO length exceeded"},
    {0x8230, "DAM MPDO not processed, destination object not available"},
    {0x8240, "unexpected SYNC data length"},
    {0x8250, "RPDO timeout"},
    {0x8611, "following error"},
    {0x8612, "reference limit"},
};

// Sub-classes, by the high byte (xx00h). CiA 301's table of emergency error code classes, with
// the drive profile's sub-classes of 5xxxh, 7xxxh and 8xxxh.
constexpr CodeText kSubClass[] = {
    {0x1000, "generic error"},
    {0x2100, "current, device input side"},
    {0x2200, "current inside the device"},
    {0x2300, "current, device output side"},
    {0x3100, "mains voltage"},
    {0x3200, "voltage inside the device"},
    {0x3300, "output voltage"},
    {0x4100, "ambient temperature"},
    {0x4200, "device temperature"},
    {0x4300, "drive temperature"},
    {0x6100, "internal software"},
    {0x6200, "user software"},
    {0x6300, "data set"},
    {0x7100, "power"},
    {0x7200, "measurement circuit"},
    {0x7300, "sensor"},
    {0x7400, "computation circuit"},
    {0x7500, "communication"},
    {0x7600, "data storage"},
    {0x8100, "communication"},
    {0x8200, "protocol error"},
    {0x8400, "velocity speed controller"},
    {0x8500, "position controller"},
    {0x8600, "positioning controller"},
    {0x8700, "sync controller"},
    {0x9000, "external error"},
    {0xF000, "additional functions"},
    {0xFF00, "device specific"},
};

// Classes, by the high nibble (x000h).
constexpr CodeText kClass[] = {
    {0x1000, "generic error"},        {0x2000, "current"},         {0x3000, "voltage"},
    {0x4000, "temperature"},          {0x5000, "device hardware"}, {0x6000, "device software"},
    {0x7000, "additional modules"},   {0x8000, "monitoring"},      {0x9000, "external error"},
    {0xF000, "additional functions"},
};

const char* find(const CodeText* table, std::size_t n, std::uint16_t code) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    if (table[i].code == code) return table[i].text;
  }
  return nullptr;
}

template <std::size_t N>
const char* find(const CodeText (&table)[N], std::uint16_t code) noexcept {
  return find(table, N, code);
}

}  // namespace

const char* emcy_code_meaning(std::uint16_t code) noexcept {
  return find(kSpecific, code);
}

const char* emcy_code_class(std::uint16_t code) noexcept {
  if ((code & 0xFF00) == 0) return "error reset or no error";
  if (const char* sub = find(kSubClass, static_cast<std::uint16_t>(code & 0xFF00))) return sub;
  if (const char* cls = find(kClass, static_cast<std::uint16_t>(code & 0xF000))) return cls;
  return "reserved class";
}

std::string emcy_code_text(std::uint16_t code) {
  const char* cls = emcy_code_class(code);
  if (const char* meaning = emcy_code_meaning(code)) {
    return std::string(meaning) + " (" + cls + ")";
  }
  return cls;
}

std::string describe_emcy_code(std::uint16_t code) {
  char hex[8];
  std::snprintf(hex, sizeof hex, "%04Xh", static_cast<unsigned>(code));
  return std::string(hex) + " " + emcy_code_text(code);
}

std::string describe_error_register(std::uint8_t r) {
  // 1001h (CiA 301 7.5.2.2): bit 6 is reserved.
  static constexpr const char* kBits[8] = {"generic",        "current",
                                           "voltage",        "temperature",
                                           "communication",  "device profile specific",
                                           "reserved bit 6", "manufacturer specific"};
  std::string out;
  for (int b = 0; b < 8; ++b) {
    if ((r & (1u << b)) == 0) continue;
    if (!out.empty()) out += ", ";
    out += kBits[b];
  }
  return out.empty() ? "none" : out;
}

std::string manufacturer_bytes_text(const std::array<std::uint8_t, 5>& bytes) {
  std::string out;
  char b[4];
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::snprintf(b, sizeof b, "%02X", static_cast<unsigned>(bytes[i]));
    if (i > 0) out += ' ';
    out += b;
  }
  return out;
}

}  // namespace ctracc::hal::protocol::canopen
