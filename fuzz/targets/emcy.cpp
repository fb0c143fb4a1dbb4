// CiA 301 EMCY (COB-ID 0x081..0x0FF, 8 bytes) on arbitrary frames: an accepted frame is the
// one encode_emcy() makes of the decoded message, byte for byte.
#include "ctracc/hal/protocol/emcy.hpp"

#include <cstddef>
#include <cstdint>

#include "ctracc/hal/protocol/cob_id.hpp"
#include "fuzz_support.hpp"

using namespace ctracc::hal;
using namespace ctracc::hal::protocol;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  const can::CanFrame frame = ctracc::fuzz::read_frame(in);
  std::uint8_t node = 0;
  canopen::EmcyMessage m;
  const DecodeStatus s = canopen::decode_emcy(frame, node, m);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(s) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (s == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame));
    CTRACC_FUZZ_CHECK(canopen::is_valid_node_id(node));
    CTRACC_FUZZ_CHECK(ctracc::fuzz::same_frame(canopen::encode_emcy(node, m), frame));
  }
  return 0;
}
