#include "ctracc/app/loop_event.hpp"

namespace ctracc::app {

void encode_loop_event(const LoopEvent& e, double* r) noexcept {
  r[0] = static_cast<double>(e.kind);
  r[1] = static_cast<double>(e.tick);
  r[2] = e.loop_time_s;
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
