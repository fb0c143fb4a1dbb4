#pragma once
// Runs a function on a POSIX thread with a small stack, as the daemon runs its non-loop threads
// (loop.other_thread_stack_kib, at least 64 KiB): a recursion on input depth that an 8 MiB main
// thread survives crashes there.

#include <pthread.h>

#include <cstddef>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

#include "sanitizer_stack_scale.hpp"

namespace ctracc::test {

inline constexpr std::size_t kDaemonMinThreadStackBytes = 64 * 1024;

/// Runs `fn` on a new thread with `stack_bytes` of stack (times kStackScale) and waits for it;
/// an exception thrown by `fn` is rethrown here.
inline void run_with_stack(std::size_t stack_bytes, const std::function<void()>& fn) {
  stack_bytes *= kStackScale;
  struct Job {
    const std::function<void()>* fn;
    std::exception_ptr error;
  } job{&fn, nullptr};
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  if (pthread_attr_setstacksize(&attr, stack_bytes) != 0) {
    throw std::runtime_error("pthread_attr_setstacksize refused " + std::to_string(stack_bytes));
  }
  pthread_t thread;
  const int rc = pthread_create(
      &thread, &attr,
      [](void* arg) -> void* {
        auto* j = static_cast<Job*>(arg);
        try {
          (*j->fn)();
        } catch (...) {
          j->error = std::current_exception();
        }
        return nullptr;
      },
      &job);
  pthread_attr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("pthread_create failed");
  pthread_join(thread, nullptr);
  if (job.error) std::rethrow_exception(job.error);
}

}  // namespace ctracc::test
