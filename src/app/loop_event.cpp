#include "ctracc/app/loop_event.hpp"

#include <cstddef>

namespace ctracc::app {

namespace {

void encode_drive(const hal::BusEvent& d, double* r) noexcept {
  r[3] = static_cast<double>(d.kind);
  r[4] = static_cast<double>(d.nmt_state);
  r[5] = static_cast<double>(d.value);
  r[6] = static_cast<double>(d.kind == hal::BusEventKind::kLinkState ? d.link : d.joint);
  r[7] = static_cast<double>(d.code);
  r[8] = static_cast<double>(d.error_register);
  std::uint64_t bytes = 0;
  for (std::size_t i = 0; i < d.manufacturer.size(); ++i)
    bytes |= std::uint64_t{d.manufacturer[i]} << (8 * i);
  r[9] = static_cast<double>(bytes);  // 40 bits: exact in a double
}

hal::BusEvent decode_drive(const double* r) noexcept {
  hal::BusEvent d;
  d.kind = static_cast<hal::BusEventKind>(static_cast<int>(r[3]));
  d.nmt_state = static_cast<std::uint8_t>(r[4]);
  d.value = static_cast<std::uint32_t>(r[5]);
  if (d.kind == hal::BusEventKind::kLinkState) {
    d.link = static_cast<std::uint32_t>(r[6]);
  } else {
    d.joint = static_cast<std::uint32_t>(r[6]);
  }
  d.code = static_cast<std::uint16_t>(r[7]);
  d.error_register = static_cast<std::uint8_t>(r[8]);
  const auto bytes = static_cast<std::uint64_t>(r[9]);
  for (std::size_t i = 0; i < d.manufacturer.size(); ++i)
    d.manufacturer[i] = static_cast<std::uint8_t>(bytes >> (8 * i));
  return d;
}

}  // namespace

void encode_loop_event(const LoopEvent& e, double* r) noexcept {
  r[0] = static_cast<double>(e.kind);
  r[1] = static_cast<double>(e.tick);
  r[2] = e.loop_time_s;
  if (e.kind == LoopEventKind::kDrive) {
    encode_drive(e.drive, r);
    return;
  }
  r[3] = static_cast<double>(e.from);
  r[4] = static_cast<double>(e.to);
  r[5] = static_cast<double>(e.fault.cause);
  r[6] = static_cast<double>(e.fault.joint);
  r[7] = e.fault.value;
  r[8] = e.fault.limit;
  r[9] = e.kind == LoopEventKind::kOverruns ? static_cast<double>(e.count)
                                            : static_cast<double>(e.fault.code);
}

LoopEvent decode_loop_event(const double* r) noexcept {
  LoopEvent e;
  e.kind = static_cast<LoopEventKind>(static_cast<int>(r[0]));
  e.tick = static_cast<std::uint64_t>(r[1]);
  e.loop_time_s = r[2];
  if (e.kind == LoopEventKind::kDrive) {
    e.drive = decode_drive(r);
    return e;
  }
  e.from = static_cast<DaemonState>(static_cast<int>(r[3]));
  e.to = static_cast<DaemonState>(static_cast<int>(r[4]));
  e.fault.cause = static_cast<safety::FaultCause>(static_cast<int>(r[5]));
  e.fault.joint = static_cast<int>(r[6]);
  e.fault.value = r[7];
  e.fault.limit = r[8];
  if (e.kind == LoopEventKind::kOverruns) {
    e.count = static_cast<std::uint64_t>(r[9]);
  } else {
    e.fault.code = static_cast<std::uint32_t>(r[9]);
  }
  e.fault.tick = e.tick;
  e.fault.time_s = e.loop_time_s;
  return e;
}

}  // namespace ctracc::app
