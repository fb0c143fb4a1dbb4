#pragma once
// What the loop tells the operator about as it happens (docs/OPERATIONS.md, "Events"): a state
// change, a latched fault, a run of overruns, what a drive did (EMCY, heartbeat, reboot). The loop
// writes each as a fixed-size record of doubles into a lock-free ring (rt::SpscRing: no allocation,
// no lock in the tick); the event log's thread reads them, and logs them to stderr or the journal
// with structured fields.

#include <cstddef>
#include <cstdint>

#include "ctracc/app/daemon_state_machine.hpp"
#include "ctracc/hal/bus_event.hpp"
#include "ctracc/safety/fault.hpp"

namespace ctracc::app {

enum class LoopEventKind : std::uint8_t {
  kState = 0,     ///< the state changed (from, to)
  kFault = 1,     ///< a fault latched (fault)
  kOverruns = 2,  ///< ticks started late (count: missed periods since the last such event)
  kDrive = 3,     ///< a drive's event as the bus saw it (drive)
};

struct LoopEvent {
  LoopEventKind kind = LoopEventKind::kState;
  std::uint64_t tick = 0;
  double loop_time_s = 0.0;
  DaemonState from = DaemonState::kDisabled;
  DaemonState to = DaemonState::kDisabled;
  safety::FaultRecord fault;
  std::uint64_t count = 0;
  hal::BusEvent drive;  ///< kDrive (its stamp_ns is not carried: the log stamps the time)
};

/// Doubles per record: kind, tick, loop time, from, to, cause, joint, value, limit, code or count.
/// kDrive puts its own fields in 3..9: kind, NMT state, value, joint, code, error register,
/// the five manufacturer bytes as one 40-bit integer.
inline constexpr std::size_t kLoopEventWidth = 10;

/// rt-safe: `event` into `record` (kLoopEventWidth doubles). Integers up to 2⁵³ are exact.
void encode_loop_event(const LoopEvent& event, double* record) noexcept;
/// The event a record holds (values out of range come back as they are cast: the ring is ours).
LoopEvent decode_loop_event(const double* record) noexcept;

}  // namespace ctracc::app
