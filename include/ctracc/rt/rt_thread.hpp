#pragma once
// A pthread for the loop, created with a chosen stack size and configured from inside (name,
// CPU affinity, SCHED_FIFO, stack pre-fault) before its body runs. Settings the OS refuses are
// reported, not fatal (docs/ARCHITECTURE.md, "Real-time rules": said once, and the daemon runs on).
// mlockall is process-wide: call lock_memory() (scheduling.hpp) before starting the thread.

#include <pthread.h>

#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "ctracc/rt/scheduling.hpp"

namespace ctracc::rt {

/// Options of RtThread.
struct RtThreadOptions {
  std::string name = "ctracc-rt";                           ///< at most 15 characters
  std::size_t stack_size_bytes = std::size_t{1024} * 1024;  ///< 0 = the default pthread stack size
  int fifo_priority = 0;  ///< 1..99 for SCHED_FIFO; 0 = leave SCHED_OTHER
  std::vector<int> cpus;  ///< CPUs to pin to; empty = no pinning
  std::size_t prefault_stack_bytes =
      std::size_t{256} * 1024;  ///< stack touched before the body runs
};

/// Owns one configured pthread running a body once. Not real-time itself: start and join off the
/// loop. The destructor joins.
class RtThread {
 public:
  using Options = RtThreadOptions;

  RtThread() = default;
  ~RtThread();
  RtThread(const RtThread&) = delete;
  RtThread& operator=(const RtThread&) = delete;

  /// Creates the thread; returns once the thread has applied its settings, just before `body`
  /// runs. Throws RtError when the thread cannot be created (or is already running) or the stack
  /// size is invalid; refused scheduling settings only show up in setup_results().
  void start(const Options& options, std::function<void()> body);

  /// Waits for the body to return; rethrows (once) an exception that escaped the body. Safe to
  /// call twice.
  void join();

  bool joinable() const noexcept { return running_; }

  /// One result per setting requested (name, affinity, priority, pre-fault), in that order;
  /// the caller logs each !ok message once.
  const std::vector<SetupResult>& setup_results() const noexcept { return results_; }

 private:
  static void* trampoline(void* self) noexcept;

  pthread_t thread_{};
  bool running_ = false;
  Options options_;
  std::function<void()> body_;
  std::exception_ptr error_;
  std::vector<SetupResult> results_;
};

}  // namespace ctracc::rt
