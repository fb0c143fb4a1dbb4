// CiA 301 SDO (expedited and segmented frames), both directions (requests 0x601..0x67F, responses 0x581..0x5FF), on
// arbitrary frames. An accepted frame decodes to a message whose encoding decodes to the same
// message (reserved bits may differ from the input, the meaning may not), and a value never has
// bits beyond its indicated size.
#include "ctracc/hal/protocol/sdo.hpp"

#include <cstddef>
#include <cstdint>

#include "ctracc/hal/protocol/cob_id.hpp"
#include "fuzz_support.hpp"

using namespace ctracc::hal;
using namespace ctracc::hal::protocol;

namespace {

bool same(const canopen::SdoMessage& a, const canopen::SdoMessage& b) {
  return a.command == b.command && a.index == b.index && a.subindex == b.subindex &&
         a.size == b.size && a.value == b.value && a.segmented == b.segmented &&
         a.size_indicated == b.size_indicated && a.toggle == b.toggle && a.last == b.last &&
         a.length == b.length && a.data == b.data;
}

void check_value(const canopen::SdoMessage& m) {
  CTRACC_FUZZ_CHECK(m.size <= 4);
  CTRACC_FUZZ_CHECK(m.length <= 7);
  for (std::size_t i = m.length; i < m.data.size(); ++i) CTRACC_FUZZ_CHECK(m.data[i] == 0);
  if (m.size >= 1 && m.size <= 3) CTRACC_FUZZ_CHECK((m.value >> (8 * m.size)) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  const can::CanFrame frame = ctracc::fuzz::read_frame(in);

  std::uint8_t node = 0;
  canopen::SdoMessage req;
  const DecodeStatus rs = canopen::decode_sdo_request(frame, node, req);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(rs) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (rs == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame) && frame.len == 8);
    CTRACC_FUZZ_CHECK(canopen::is_valid_node_id(node));
    CTRACC_FUZZ_CHECK(req.command == canopen::SdoCommand::kDownloadRequest ||
                      req.command == canopen::SdoCommand::kUploadRequest ||
                      req.command == canopen::SdoCommand::kDownloadSegmentRequest ||
                      req.command == canopen::SdoCommand::kUploadSegmentRequest ||
                      req.command == canopen::SdoCommand::kAbort);
    check_value(req);
    const can::CanFrame again = canopen::encode_sdo_request(node, req);
    CTRACC_FUZZ_CHECK(again.id == frame.id && again.len == 8);
    std::uint8_t node2 = 0;
    canopen::SdoMessage req2;
    CTRACC_FUZZ_CHECK(canopen::decode_sdo_request(again, node2, req2) == DecodeStatus::kOk);
    CTRACC_FUZZ_CHECK(node2 == node && same(req2, req));
  }

  canopen::SdoMessage resp;
  const DecodeStatus ps = canopen::decode_sdo_response(frame, node, resp);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(ps) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (ps == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame) && frame.len == 8);
    CTRACC_FUZZ_CHECK(canopen::is_valid_node_id(node));
    CTRACC_FUZZ_CHECK(resp.command == canopen::SdoCommand::kDownloadResponse ||
                      resp.command == canopen::SdoCommand::kUploadResponse ||
                      resp.command == canopen::SdoCommand::kDownloadSegmentResponse ||
                      resp.command == canopen::SdoCommand::kUploadSegmentResponse ||
                      resp.command == canopen::SdoCommand::kAbort);
    check_value(resp);
    const can::CanFrame again = canopen::encode_sdo_response(node, resp);
    CTRACC_FUZZ_CHECK(again.id == frame.id && again.len == 8);
    std::uint8_t node2 = 0;
    canopen::SdoMessage resp2;
    CTRACC_FUZZ_CHECK(canopen::decode_sdo_response(again, node2, resp2) == DecodeStatus::kOk);
    CTRACC_FUZZ_CHECK(node2 == node && same(resp2, resp));
    if (resp.command == canopen::SdoCommand::kAbort) {
      CTRACC_FUZZ_CHECK(canopen::abort_code_text(resp.value) != nullptr);
    }
  }
  CTRACC_FUZZ_CHECK(rs != DecodeStatus::kOk || ps != DecodeStatus::kOk);
  return 0;
}
