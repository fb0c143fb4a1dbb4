// CiA 301 NMT node control (COB-ID 0x000) and NMT error control (heartbeat / boot-up,
// 0x700 + node) decoders on arbitrary frames: defined statuses only, and an accepted frame is
// exactly the frame its encoder makes of the decoded message (nothing is lost or invented).
#include "ctracc/hal/protocol/nmt.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ctracc/hal/protocol/cob_id.hpp"
#include "fuzz_support.hpp"

using namespace ctracc::hal;
using namespace ctracc::hal::protocol;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  const can::CanFrame frame = ctracc::fuzz::read_frame(in);

  canopen::NmtMessage nmt;
  const DecodeStatus s = canopen::decode_nmt(frame, nmt);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(s) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (s == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame));
    CTRACC_FUZZ_CHECK(nmt.node <= canopen::kMaxNodeId);
    CTRACC_FUZZ_CHECK(ctracc::fuzz::same_frame(canopen::encode_nmt(nmt.command, nmt.node), frame));
    CTRACC_FUZZ_CHECK(std::string_view(canopen::to_string(nmt.command)) != "unknown");
  }

  std::uint8_t node = 0;
  canopen::NmtState state{};
  const DecodeStatus h = canopen::decode_heartbeat(frame, node, state);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(h) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (h == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame));
    CTRACC_FUZZ_CHECK(canopen::is_valid_node_id(node));
    CTRACC_FUZZ_CHECK(ctracc::fuzz::same_frame(canopen::encode_heartbeat(node, state), frame));
    CTRACC_FUZZ_CHECK(std::string_view(canopen::to_string(state)) != "unknown");
  }
  // Both decoders can never accept the same frame (0x000 vs 0x701..0x77F).
  CTRACC_FUZZ_CHECK(s != DecodeStatus::kOk || h != DecodeStatus::kOk);
  return 0;
}
