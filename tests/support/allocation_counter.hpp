#pragma once
// Counts heap allocations made by the process, to prove that real-time code allocates nothing.
// Every allocation is counted: operator new and Eigen's aligned_malloc both end in malloc.
// Non-sanitized builds interpose malloc/calloc/realloc/memalign; ASan builds use the sanitizer's
// allocation hooks (interposing malloc there would bypass ASan's own allocator).

#include <sys/types.h>

#include <cstdint>
#include <string>

namespace ctracc::test {

/// Allocations made by the calling thread since it started.
std::uint64_t thread_allocation_count() noexcept;

/// Allocations made by all threads since the process started.
std::uint64_t process_allocation_count() noexcept;

/// Allocations and mutex acquisitions made so far by the thread with kernel id `tid` (0 if it
/// made none), readable from any thread: to prove that another thread (the daemon's loop)
/// allocates nothing while the test thread does what it likes.
std::uint64_t allocations_of_thread(pid_t tid) noexcept;
std::uint64_t locks_of_thread(pid_t tid) noexcept;
/// The kernel id of this process's thread named `name` (/proc/self/task/*/comm), 0 if none.
pid_t find_thread(const std::string& name);

/// True when the counter is live in this build (always, unless a third allocator is in use).
bool allocation_counting_available() noexcept;

/// Mutex acquisitions (pthread_mutex_lock/trylock, which std::mutex uses) by the calling thread
/// and by all threads, for proving that real-time code takes no lock.
std::uint64_t thread_lock_count() noexcept;
std::uint64_t process_lock_count() noexcept;

/// RAII guard for a block that must not allocate: counts this thread's allocations from
/// construction, and also forbids Eigen allocation (effective where eigen_assert is active).
class NoAllocationScope {
 public:
  NoAllocationScope() noexcept;
  ~NoAllocationScope();
  NoAllocationScope(const NoAllocationScope&) = delete;
  NoAllocationScope& operator=(const NoAllocationScope&) = delete;
  /// Allocations made by this thread inside the scope so far.
  std::uint64_t allocations() const noexcept;

 private:
  std::uint64_t start_;
};

}  // namespace ctracc::test
