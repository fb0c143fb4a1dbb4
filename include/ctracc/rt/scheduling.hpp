#pragma once
// Scheduling set-up of the loop thread (docs/ARCHITECTURE.md, "Real-time rules": SCHED_FIFO
// priority, CPU affinity and mlockall come from config; where the OS refuses one, the daemon says
// so once and runs on). Not real-time: call these before the loop starts. None of them throws: each
// returns a SetupResult carrying the errno and a one-line message that names the setting, the OS's
// reason and how to grant it, for the caller to log once.

#include <pthread.h>

#include <cstddef>
#include <span>
#include <string>

namespace ctracc::rt {

/// Outcome of one scheduling set-up call.
struct SetupResult {
  bool ok = true;
  int error_number = 0;  ///< errno (or the pthread return code) when !ok
  /// "SCHED_FIFO priority 80: applied", or "...: refused: Operation not permitted (EPERM); hint".
  std::string message;
  explicit operator bool() const noexcept { return ok; }
};

/// SCHED_FIFO at `priority` for the calling thread (1..99 on Linux; EINVAL outside the range
/// sched_get_priority_min/max reports).
SetupResult set_fifo_priority(int priority);

/// Pins the calling thread to `cpus` (CPU numbers as in /proc/cpuinfo; must be non-empty).
SetupResult set_cpu_affinity(std::span<const int> cpus);

/// mlockall(MCL_CURRENT | MCL_FUTURE) for the whole process: no page fault after start. Note:
/// AddressSanitizer builds turn mlockall into a no-op that reports success.
SetupResult lock_memory();

/// Touches `bytes` of the calling thread's stack below the current frame so that its pages are
/// resident (and locked, after lock_memory()) before the loop runs. Refused (ENOMEM) when the
/// thread's stack does not have that much room left.
SetupResult prefault_stack(std::size_t bytes);

/// Sets the stack size of a pthread attribute, rounded up to whole pages (EINVAL below
/// PTHREAD_STACK_MIN).
SetupResult set_stack_size(pthread_attr_t& attr, std::size_t bytes);

/// Names the calling thread (visible in top/ps -L); Linux allows at most 15 characters (ERANGE).
SetupResult set_thread_name(const std::string& name);

}  // namespace ctracc::rt
