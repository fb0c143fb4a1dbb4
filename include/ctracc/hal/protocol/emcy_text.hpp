#pragma once
// Words for what an EMCY says (docs/PROTOCOLS.md, "EMCY"): the emergency error code, looked up
// as the specific code where CiA 301 (communication: 81xxh, 82xxh) or CiA 402 / IEC 61800-7-201
// (drives: 2310h continuous over-current, 8611h following error, ...) defines one, and always
// with its class from CiA 301's table of error code classes (23xxh "current, device output
// side"); and the error register 1001h bit by bit. Not real-time (builds strings): the event
// log's thread calls it, never the loop.

#include <array>
#include <cstdint>
#include <string>

namespace ctracc::hal::protocol::canopen {

/// The specific meaning of `code`, or nullptr when only its class is known.
const char* emcy_code_meaning(std::uint16_t code) noexcept;
/// The class of `code` (CiA 301): "current, device output side" for 23xxh, "current" for 2xxxh
/// codes without a sub-class; "error reset or no error" for 00xxh.
const char* emcy_code_class(std::uint16_t code) noexcept;
/// "continuous over-current (current, device output side)" for 2310h; "current, device output
/// side" for 2399h; "error reset or no error" for 0000h.
std::string emcy_code_text(std::uint16_t code);
/// The code in hex and its text: "2310h continuous over-current (current, device output side)".
std::string describe_emcy_code(std::uint16_t code);
/// The bits set in 1001h: "generic, current"; "none" for 0.
std::string describe_error_register(std::uint8_t error_register);
/// The five manufacturer-specific bytes as hex: "01 02 03 04 05".
std::string manufacturer_bytes_text(const std::array<std::uint8_t, 5>& bytes);

}  // namespace ctracc::hal::protocol::canopen
