// SocketCAN error frames (linux/can/error.h) into decode_error_frame() and a LinkHealth, a
// sequence of frames per input: only error frames of 8 or more bytes are decoded; the events
// are exactly the ones the error class and controller bits name; counters count them; the
// controller state follows the most severe condition of the last frame naming one.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ctracc/hal/can/error_frame.hpp"
#include "fuzz_support.hpp"

using namespace ctracc::hal::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  LinkHealth health;
  std::uint64_t decoded = 0, bus_off = 0, passive = 0;
  constexpr std::uint32_t kAllEvents = (1u << 12) - 1;
  for (int i = 0; i < 16 && in.remaining() > 0; ++i) {
    // A short frame format here (flags, len, id, 8 data bytes) so that one input is a sequence.
    CanFrame f;
    f.flags = in.u8();
    f.len = in.u8();
    f.id = in.u32();
    for (unsigned b = 0; b < 8; ++b) f.data[b] = in.u8();
    const LinkState before = health.state();
    ErrorFrameInfo info;
    const bool ok = decode_error_frame(f, info);
    CTRACC_FUZZ_CHECK(ok == (f.is_error() && f.len >= 8));
    if (!ok) continue;
    ++decoded;
    CTRACC_FUZZ_CHECK((info.events & ~kAllEvents) == 0);
    CTRACC_FUZZ_CHECK(((info.events & kEventBusOff) != 0) == ((f.id & kErrBusOff) != 0));
    CTRACC_FUZZ_CHECK(((info.events & kEventNoAck) != 0) == ((f.id & kErrNoAck) != 0));
    CTRACC_FUZZ_CHECK(info.has_counters == ((f.id & kErrCounters) != 0));
    if ((f.id & kErrController) == 0) {
      CTRACC_FUZZ_CHECK((info.events & (kEventErrorPassive | kEventErrorWarning |
                                        kEventErrorActive | kEventRxOverflow | kEventTxOverflow)) ==
                        0);
    }
    const std::uint32_t e = health.apply(info);
    CTRACC_FUZZ_CHECK(e == info.events);
    if ((e & kEventBusOff) != 0) ++bus_off;
    if ((e & kEventErrorPassive) != 0) ++passive;
    if ((e & kEventBusOff) != 0) {
      CTRACC_FUZZ_CHECK(health.state() == LinkState::kBusOff);
    } else if ((e & kEventErrorPassive) != 0) {
      CTRACC_FUZZ_CHECK(health.state() == LinkState::kErrorPassive);
    } else if ((e & kEventErrorWarning) != 0) {
      CTRACC_FUZZ_CHECK(health.state() == LinkState::kErrorWarning);
    } else if ((e & (kEventRestarted | kEventErrorActive)) != 0) {
      CTRACC_FUZZ_CHECK(health.state() == LinkState::kErrorActive);
    } else {
      CTRACC_FUZZ_CHECK(health.state() == before);
    }
    CTRACC_FUZZ_CHECK(std::string_view(to_string(health.state())) != "unknown");
  }
  CTRACC_FUZZ_CHECK(health.counters().error_frames == decoded);
  CTRACC_FUZZ_CHECK(health.counters().bus_off == bus_off);
  CTRACC_FUZZ_CHECK(health.counters().error_passive == passive);
  return 0;
}
