// CiA 301 SYNC (COB-ID 0x080, no payload or a counter 1..240) on arbitrary frames.
#include "ctracc/hal/protocol/sync.hpp"

#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"

using namespace ctracc::hal;
using namespace ctracc::hal::protocol;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  const can::CanFrame frame = ctracc::fuzz::read_frame(in);
  std::uint8_t counter = 0xFF;
  const DecodeStatus s = canopen::decode_sync(frame, counter);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(s) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (s == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame));
    CTRACC_FUZZ_CHECK(counter <= 240);
    CTRACC_FUZZ_CHECK((counter == 0) == (frame.len == 0));
    CTRACC_FUZZ_CHECK(ctracc::fuzz::same_frame(canopen::encode_sync(counter), frame));
  }
  return 0;
}
