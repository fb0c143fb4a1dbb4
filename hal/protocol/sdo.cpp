#include "ctracc/hal/protocol/sdo.hpp"

#include "ctracc/hal/protocol/cob_id.hpp"
#include "frame_access.hpp"

namespace ctracc::hal::protocol::canopen {

namespace {

// Command specifier bits (CiA 301 §7.2.4.3): ccs/scs in bits 7..5, n in bits 3..2, e bit 1,
// s bit 0.
constexpr std::uint8_t kCsShift = 5;
constexpr std::uint8_t kExpedited = 0x02;
constexpr std::uint8_t kSizeIndicated = 0x01;

constexpr std::uint8_t kCcsDownloadSegment = 0;
constexpr std::uint8_t kCcsDownloadInitiate = 1;
constexpr std::uint8_t kCcsUploadInitiate = 2;
constexpr std::uint8_t kCcsUploadSegment = 3;
constexpr std::uint8_t kScsUploadSegment = 0;
constexpr std::uint8_t kScsDownloadSegment = 1;
constexpr std::uint8_t kScsUploadInitiate = 2;
constexpr std::uint8_t kScsDownloadInitiate = 3;
constexpr std::uint8_t kCsAbort = 4;
constexpr std::uint8_t kToggle = 0x10;      // segments: t, bit 4
constexpr std::uint8_t kNoMoreData = 0x01;  // data segments: c, bit 0
constexpr std::size_t kSegmentBytes = 7;

constexpr std::uint32_t size_mask(std::uint8_t size) noexcept {
  return size >= 4 || size == 0 ? 0xFFFFFFFFu : ((1u << (8 * size)) - 1u);
}

// Expedited initiate byte with data: cs | n | e | s (size 0: e only, 4 bytes, size not given).
constexpr std::uint8_t expedited_byte(std::uint8_t cs, std::uint8_t size) noexcept {
  if (size == 0) return static_cast<std::uint8_t>((cs << kCsShift) | kExpedited);
  return static_cast<std::uint8_t>((cs << kCsShift) | ((4 - size) << 2) | kExpedited |
                                   kSizeIndicated);
}

can::CanFrame build(std::uint32_t id, std::uint8_t command, const SdoMessage& m,
                    bool with_value) noexcept {
  can::CanFrame f = detail::frame(id, 8);
  f.data[0] = command;
  detail::put_le(f, 1, 2, m.index);
  f.data[3] = m.subindex;
  if (with_value) detail::put_le(f, 4, 4, m.value & size_mask(m.size));
  return f;
}

// Initiate of a segmented transfer: cs | s, the size in bytes 4..7 when indicated.
can::CanFrame build_segmented_initiate(std::uint32_t id, std::uint8_t cs,
                                       const SdoMessage& m) noexcept {
  SdoMessage sized = m;
  sized.size = 4;
  if (!m.size_indicated) sized.value = 0;
  return build(id, static_cast<std::uint8_t>(cs << kCsShift | (m.size_indicated ? 1 : 0)), sized,
               true);
}

// A segment: cs | t (| n | c with data).
can::CanFrame build_segment(std::uint32_t id, std::uint8_t cs, const SdoMessage& m,
                            bool with_data) noexcept {
  can::CanFrame f = detail::frame(id, 8);
  std::uint8_t b = static_cast<std::uint8_t>(cs << kCsShift | (m.toggle ? kToggle : 0));
  if (with_data) {
    b = static_cast<std::uint8_t>(b | (kSegmentBytes - m.length) << 1 | (m.last ? kNoMoreData : 0));
    for (std::size_t i = 0; i < m.length; ++i) f.data[1 + i] = m.data[i];
  }
  f.data[0] = b;
  return f;
}

void decode_segment(const can::CanFrame& frame, SdoCommand command, bool with_data,
                    SdoMessage& out) noexcept {
  const std::uint8_t b = frame.data[0];
  out = {};
  out.command = command;
  out.toggle = (b & kToggle) != 0;
  if (!with_data) return;
  out.length = static_cast<std::uint8_t>(kSegmentBytes - ((b >> 1) & 0x7));
  out.last = (b & kNoMoreData) != 0;
  for (std::size_t i = 0; i < out.length; ++i) out.data[i] = frame.data[1 + i];
}

DecodeStatus check(const can::CanFrame& frame, std::uint32_t base, std::uint8_t& node) noexcept {
  if (const DecodeStatus s = detail::check_classic_standard(frame); s != DecodeStatus::kOk) {
    return s;
  }
  if (frame.id <= base || frame.id > base + kMaxNodeId) return DecodeStatus::kWrongId;
  // SDO frames always carry 8 bytes (CiA 301 §7.2.4.3).
  if (frame.len != 8) return DecodeStatus::kWrongLength;
  node = static_cast<std::uint8_t>(frame.id - base);
  return DecodeStatus::kOk;
}

// Data of an expedited initiate frame, or the size of a segmented (normal) transfer.
DecodeStatus initiate_data(const can::CanFrame& frame, SdoMessage& out) noexcept {
  const std::uint8_t b = frame.data[0];
  if ((b & kExpedited) == 0) {
    out.segmented = true;
    out.size_indicated = (b & kSizeIndicated) != 0;
    out.value = out.size_indicated ? detail::get_le(frame, 4, 4) : 0;
    return DecodeStatus::kOk;
  }
  out.size = (b & kSizeIndicated) != 0 ? static_cast<std::uint8_t>(4 - ((b >> 2) & 0x3)) : 0;
  out.value = detail::get_le(frame, 4, 4) & size_mask(out.size);
  return DecodeStatus::kOk;
}

void address(const can::CanFrame& frame, SdoMessage& out) noexcept {
  out.index = static_cast<std::uint16_t>(detail::get_le(frame, 1, 2));
  out.subindex = frame.data[3];
}

}  // namespace

SdoMessage sdo_segment(SdoCommand command, bool toggle, const std::uint8_t* bytes,
                       std::size_t length, bool last) noexcept {
  SdoMessage m;
  m.command = command;
  m.toggle = toggle;
  m.last = last;
  m.length = static_cast<std::uint8_t>(length <= kSegmentBytes ? length : kSegmentBytes + 1);
  for (std::size_t i = 0; i < length && i < kSegmentBytes && bytes != nullptr; ++i) {
    m.data[i] = bytes[i];
  }
  return m;
}

const char* abort_code_text(std::uint32_t code) noexcept {
  // CiA 301 Table 22 (SDO abort codes).
  switch (code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "client/server command specifier not valid or unknown";
    case 0x05040002:
      return "invalid block size";
    case 0x05040003:
      return "invalid sequence number";
    case 0x05040004:
      return "CRC error";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write only object";
    case 0x06010002:
      return "attempt to write a read only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "number and length of mapped objects would exceed the PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter (download only)";
    case 0x06090031:
      return "value of parameter written too high (download only)";
    case 0x06090032:
      return "value of parameter written too low (download only)";
    case 0x06090036:
      return "maximum value is less than minimum value";
    case 0x060A0023:
      return "resource not available: SDO connection";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred or stored to the application because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored to the application because of the present "
             "device state";
    case 0x08000023:
      return "object dictionary dynamic generation fails or no object dictionary";
    case 0x08000024:
      return "no data available";
    default:
      return "unknown abort code";
  }
}

can::CanFrame encode_sdo_request(std::uint8_t node, const SdoMessage& m) noexcept {
  const std::uint32_t id = kSdoRequestBase + node;
  switch (m.command) {
    case SdoCommand::kDownloadRequest:
      if (m.segmented) return build_segmented_initiate(id, kCcsDownloadInitiate, m);
      if (m.size <= 4) return build(id, expedited_byte(kCcsDownloadInitiate, m.size), m, true);
      break;
    case SdoCommand::kDownloadSegmentRequest:
      if (m.length <= kSegmentBytes) return build_segment(id, kCcsDownloadSegment, m, true);
      break;
    case SdoCommand::kUploadRequest:
      return build(id, kCcsUploadInitiate << kCsShift, m, false);
    case SdoCommand::kUploadSegmentRequest:
      return build_segment(id, kCcsUploadSegment, m, false);
    case SdoCommand::kAbort:
      return build(id, kCsAbort << kCsShift, m, true);
    default:
      break;
  }
  return build(id, kCsAbort << kCsShift, sdo_abort(m.index, m.subindex, kAbortCommandSpecifier),
               true);
}

can::CanFrame encode_sdo_response(std::uint8_t node, const SdoMessage& m) noexcept {
  const std::uint32_t id = kSdoResponseBase + node;
  switch (m.command) {
    case SdoCommand::kDownloadResponse:
      return build(id, kScsDownloadInitiate << kCsShift, m, false);
    case SdoCommand::kDownloadSegmentResponse:
      return build_segment(id, kScsDownloadSegment, m, false);
    case SdoCommand::kUploadResponse:
      if (m.segmented) return build_segmented_initiate(id, kScsUploadInitiate, m);
      if (m.size <= 4) return build(id, expedited_byte(kScsUploadInitiate, m.size), m, true);
      break;
    case SdoCommand::kUploadSegmentResponse:
      if (m.length <= kSegmentBytes) return build_segment(id, kScsUploadSegment, m, true);
      break;
    case SdoCommand::kAbort:
      return build(id, kCsAbort << kCsShift, m, true);
    default:
      break;
  }
  return build(id, kCsAbort << kCsShift, sdo_abort(m.index, m.subindex, kAbortCommandSpecifier),
               true);
}

DecodeStatus decode_sdo_request(const can::CanFrame& frame, std::uint8_t& node,
                                SdoMessage& out) noexcept {
  if (const DecodeStatus s = check(frame, kSdoRequestBase, node); s != DecodeStatus::kOk) return s;
  SdoMessage m;
  address(frame, m);
  switch (frame.data[0] >> kCsShift) {
    case kCcsDownloadInitiate: {
      m.command = SdoCommand::kDownloadRequest;
      if (const DecodeStatus s = initiate_data(frame, m); s != DecodeStatus::kOk) return s;
      break;
    }
    case kCcsUploadInitiate:
      m.command = SdoCommand::kUploadRequest;
      break;
    case kCsAbort:
      m.command = SdoCommand::kAbort;
      m.value = detail::get_le(frame, 4, 4);
      break;
    case kCcsDownloadSegment:
      decode_segment(frame, SdoCommand::kDownloadSegmentRequest, true, m);
      break;
    case kCcsUploadSegment:
      decode_segment(frame, SdoCommand::kUploadSegmentRequest, false, m);
      break;
    case 5:  // block upload
    case 6:  // block download
      return DecodeStatus::kUnsupported;
    default:
      return DecodeStatus::kBadSpecifier;  // ccs 7 does not exist
  }
  out = m;
  return DecodeStatus::kOk;
}

DecodeStatus decode_sdo_response(const can::CanFrame& frame, std::uint8_t& node,
                                 SdoMessage& out) noexcept {
  if (const DecodeStatus s = check(frame, kSdoResponseBase, node); s != DecodeStatus::kOk) {
    return s;
  }
  SdoMessage m;
  address(frame, m);
  switch (frame.data[0] >> kCsShift) {
    case kScsDownloadInitiate:
      m.command = SdoCommand::kDownloadResponse;
      break;
    case kScsUploadInitiate: {
      m.command = SdoCommand::kUploadResponse;
      if (const DecodeStatus s = initiate_data(frame, m); s != DecodeStatus::kOk) return s;
      break;
    }
    case kCsAbort:
      m.command = SdoCommand::kAbort;
      m.value = detail::get_le(frame, 4, 4);
      break;
    case kScsUploadSegment:
      decode_segment(frame, SdoCommand::kUploadSegmentResponse, true, m);
      break;
    case kScsDownloadSegment:
      decode_segment(frame, SdoCommand::kDownloadSegmentResponse, false, m);
      break;
    case 5:  // block download
    case 6:  // block upload
      return DecodeStatus::kUnsupported;
    default:
      return DecodeStatus::kBadSpecifier;  // scs 7 does not exist
  }
  out = m;
  return DecodeStatus::kOk;
}

}  // namespace ctracc::hal::protocol::canopen
