#pragma once
// CiA 301 SDO frames, expedited and segmented (normal) transfers, both directions: client
// requests on 0x600 + node, server responses on 0x580 + node, always 8 bytes.
// Initiate frames: byte 0 command specifier (bits 7..5: ccs/scs; n = bits 3..2 unused bytes;
//   e = bit 1 expedited; s = bit 0 size indicated), bytes 1..2 index (little endian), byte 3
//   sub-index, bytes 4..7 data (little endian, expedited), data size (segmented, s = 1) or
//   abort code.
// Initiate download (§7.2.4.3.3): request 0x2F/0x2B/0x27/0x23 (1/2/3/4 bytes) or 0x21
//   (segmented, size in bytes 4..7), response 0x60.
// Initiate upload (§7.2.4.3.6): request 0x40, response 0x4F/0x4B/0x47/0x43 or 0x41 (segmented).
// Segments (§7.2.4.3.4/.5 download, .7/.8 upload): byte 0 = cs << 5 | t << 4 | n << 1 | c with
//   t the toggle bit (0 in the first segment, then alternating), n the number of bytes 1..7
//   that carry no data, c = 1 in the last segment; bytes 1..7 data. Download segment request
//   cs 0, its response 0x20 | t << 4; upload segment request 0x60 | t << 4, its response cs 0.
// Abort: 0x80.

#include <array>
#include <cstddef>
#include <cstdint>

#include "ctracc/hal/can/frame.hpp"
#include "ctracc/hal/protocol/decode_status.hpp"

namespace ctracc::hal::protocol::canopen {

enum class SdoCommand : std::uint8_t {
  kDownloadRequest,          ///< client writes an object
  kDownloadResponse,         ///< server confirms the write
  kUploadRequest,            ///< client reads an object
  kUploadResponse,           ///< server returns the value
  kAbort,                    ///< either side aborts; value = abort code
  kDownloadSegmentRequest,   ///< client sends segment data
  kDownloadSegmentResponse,  ///< server confirms a segment
  kUploadSegmentRequest,     ///< client asks for the next segment
  kUploadSegmentResponse,    ///< server sends segment data
};

struct SdoMessage {
  SdoCommand command = SdoCommand::kUploadRequest;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  /// Data bytes (1..4) of a download request or upload response; 0 = size not indicated
  /// (all 4 bytes carried).
  std::uint8_t size = 0;
  std::uint32_t value = 0;  ///< data (zero-extended) or abort code; segmented: the data size
  /// Initiate of a segmented transfer (kDownloadRequest, kUploadResponse): the data follow in
  /// segments; `value` is their total size in bytes when size_indicated.
  bool segmented = false;
  bool size_indicated = false;
  // Segments (k...Segment...): index and sub-index are not carried.
  bool toggle = false;      ///< t bit
  bool last = false;        ///< c bit: no more segments (data segments only)
  std::uint8_t length = 0;  ///< data bytes in this segment, 0..7
  std::array<std::uint8_t, 7> data{};
};

/// The largest segmented transfer this code base moves (client and emulator buffers), bytes.
inline constexpr std::size_t kMaxSdoTransferBytes = 256;

/// Abort codes (CiA 301 Table 22) used by this code base; abort_code_text() knows all of them.
enum SdoAbortCode : std::uint32_t {
  kAbortToggleBit = 0x05030000,
  kAbortTimeout = 0x05040000,
  kAbortCommandSpecifier = 0x05040001,
  kAbortOutOfMemory = 0x05040005,
  kAbortUnsupportedAccess = 0x06010000,
  kAbortWriteOnly = 0x06010001,
  kAbortReadOnly = 0x06010002,
  kAbortNoObject = 0x06020000,
  kAbortNotMappable = 0x06040041,
  kAbortPdoLength = 0x06040042,
  kAbortParameterIncompatible = 0x06040043,
  kAbortHardware = 0x06060000,
  kAbortLengthMismatch = 0x06070010,
  kAbortNoSubindex = 0x06090011,
  kAbortValueRange = 0x06090030,
  kAbortValueTooHigh = 0x06090031,
  kAbortValueTooLow = 0x06090032,
  kAbortGeneral = 0x08000000,
  kAbortDeviceState = 0x08000022,
};

/// Text of a CiA 301 abort code ("unknown abort code" for others).
const char* abort_code_text(std::uint32_t code) noexcept;

/// Convenience constructors.
constexpr SdoMessage sdo_download(std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                                  std::uint8_t size) noexcept {
  return {SdoCommand::kDownloadRequest, index, subindex, size, value};
}
constexpr SdoMessage sdo_upload(std::uint16_t index, std::uint8_t subindex) noexcept {
  return {SdoCommand::kUploadRequest, index, subindex, 0, 0};
}
constexpr SdoMessage sdo_abort(std::uint16_t index, std::uint8_t subindex,
                               std::uint32_t code) noexcept {
  return {SdoCommand::kAbort, index, subindex, 0, code};
}

/// Initiate of a segmented download of `bytes` bytes, and of a segmented upload response.
constexpr SdoMessage sdo_segmented_download(std::uint16_t index, std::uint8_t subindex,
                                            std::uint32_t bytes) noexcept {
  SdoMessage m{SdoCommand::kDownloadRequest, index, subindex, 0, bytes};
  m.segmented = true;
  m.size_indicated = true;
  return m;
}
/// A segment: data segments (kDownloadSegmentRequest, kUploadSegmentResponse) carry `length`
/// bytes of `bytes`; the others only the toggle bit.
SdoMessage sdo_segment(SdoCommand command, bool toggle, const std::uint8_t* bytes = nullptr,
                       std::size_t length = 0, bool last = false) noexcept;

/// rt-safe. Client -> server frame (0x600 + node): download request (expedited or segmented
/// initiate), download segment, upload request, upload segment request or abort. A server's
/// command, an expedited size above 4 or a segment above 7 bytes produce an abort frame with
/// kAbortCommandSpecifier.
can::CanFrame encode_sdo_request(std::uint8_t node, const SdoMessage& message) noexcept;
/// rt-safe. Server -> client frame (0x580 + node): download response, download segment response,
/// upload response (expedited or segmented initiate), upload segment or abort; other commands
/// as encode_sdo_request().
can::CanFrame encode_sdo_response(std::uint8_t node, const SdoMessage& message) noexcept;

/// rt-safe. Decodes a client request (server side, e.g. a drive emulator).
DecodeStatus decode_sdo_request(const can::CanFrame& frame, std::uint8_t& node,
                                SdoMessage& out) noexcept;
/// rt-safe. Decodes a server response (client side, the host).
DecodeStatus decode_sdo_response(const can::CanFrame& frame, std::uint8_t& node,
                                 SdoMessage& out) noexcept;

}  // namespace ctracc::hal::protocol::canopen
