#include "allocation_counter.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "sanitizer_build.hpp"

// Under a sanitizer the allocations are counted through its malloc hooks and the sanitizer's
// own malloc stays in place: ThreadSanitizer must see every allocation and free (it resets what
// it knows of a block's memory when the block is freed), AddressSanitizer owns the heap.
#if defined(CTRACC_TEST_ASAN) || defined(CTRACC_TEST_TSAN)
#define CTRACC_TEST_SANITIZER_HEAP 1
#endif

#include <dirent.h>
#include <dlfcn.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <fstream>
#include <string>

namespace {
std::atomic<std::uint64_t> g_process_locks{0};
thread_local std::uint64_t t_thread_locks = 0;
std::atomic<std::uint64_t> g_process_allocations{0};
thread_local std::uint64_t t_thread_allocations = 0;  // initial-exec TLS in the executable

// Per-thread counters readable from other threads, by kernel thread id: a fixed table (no
// allocation inside malloc), a slot claimed at a thread's first count.
struct ThreadSlot {
  std::atomic<pid_t> tid{0};
  std::atomic<std::uint64_t> allocations{0};
  std::atomic<std::uint64_t> locks{0};
};
constexpr int kThreadSlots = 512;
ThreadSlot g_slots[kThreadSlots];
std::atomic<int> g_slots_used{0};
thread_local ThreadSlot* t_slot = nullptr;

ThreadSlot* my_slot() noexcept {
  if (t_slot == nullptr) {
    const int i = g_slots_used.fetch_add(1, std::memory_order_relaxed);
    if (i >= kThreadSlots) return nullptr;  // more threads than slots: not counted per thread
    g_slots[i].tid.store(static_cast<pid_t>(syscall(SYS_gettid)), std::memory_order_release);
    t_slot = &g_slots[i];
  }
  return t_slot;
}

inline void count_one() noexcept {
  ++t_thread_allocations;
  g_process_allocations.fetch_add(1, std::memory_order_relaxed);
  if (ThreadSlot* s = my_slot()) s->allocations.fetch_add(1, std::memory_order_relaxed);
}

inline void count_lock() noexcept {
  ++t_thread_locks;
  g_process_locks.fetch_add(1, std::memory_order_relaxed);
  if (ThreadSlot* s = my_slot()) s->locks.fetch_add(1, std::memory_order_relaxed);
}

const ThreadSlot* slot_of(pid_t tid) noexcept {
  const int used = std::min(g_slots_used.load(std::memory_order_acquire), kThreadSlots);
  // The latest slot of that id (ids are reused after a thread ends).
  for (int i = used - 1; i >= 0; --i) {
    if (g_slots[i].tid.load(std::memory_order_acquire) == tid) return &g_slots[i];
  }
  return nullptr;
}
}  // namespace

#if defined(CTRACC_TEST_SANITIZER_HEAP)
// Declared here because gcc does not ship <sanitizer/allocator_interface.h>; libasan and the
// ThreadSanitizer runtime export it.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t) {
  count_one();
}
void on_free(const volatile void*) {}
// The sanitizer refuses a null hook, so both are installed.
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  count_one();
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t n) {
  count_one();
  return __libc_calloc(count, n);
}
void* realloc(void* p, std::size_t n) {
  count_one();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  count_one();
  return __libc_memalign(alignment, n);
}
void free(void* p) {
  __libc_free(p);
}
}
#endif

// Lock counting: pthread_mutex_lock and trylock are interposed and forwarded to the next
// definition. Under ThreadSanitizer that is its interceptor, not libc's: a lock that bypassed it
// would be invisible to it, and every unlock after it reported as "unlock of an unlocked mutex".
using MutexFn = int (*)(pthread_mutex_t*);
#if defined(CTRACC_TEST_TSAN)
extern "C" int __interceptor_pthread_mutex_lock(pthread_mutex_t* m);
extern "C" int __interceptor_pthread_mutex_trylock(pthread_mutex_t* m);
#define CTRACC_NEXT_MUTEX_FUNCTION(name) (&__interceptor_##name)
#else
#define CTRACC_NEXT_MUTEX_FUNCTION(name) reinterpret_cast<MutexFn>(dlsym(RTLD_NEXT, #name))
#endif

extern "C" {
int pthread_mutex_lock(pthread_mutex_t* m) {
  static const MutexFn next = CTRACC_NEXT_MUTEX_FUNCTION(pthread_mutex_lock);
  count_lock();
  return next(m);
}
int pthread_mutex_trylock(pthread_mutex_t* m) {
  static const MutexFn next = CTRACC_NEXT_MUTEX_FUNCTION(pthread_mutex_trylock);
  count_lock();
  return next(m);
}
}

namespace ctracc::test {

std::uint64_t thread_lock_count() noexcept {
  return t_thread_locks;
}
std::uint64_t process_lock_count() noexcept {
  return g_process_locks.load(std::memory_order_relaxed);
}

std::uint64_t thread_allocation_count() noexcept {
  return t_thread_allocations;
}

std::uint64_t process_allocation_count() noexcept {
  return g_process_allocations.load(std::memory_order_relaxed);
}

std::uint64_t allocations_of_thread(pid_t tid) noexcept {
  const ThreadSlot* s = slot_of(tid);
  return s != nullptr ? s->allocations.load(std::memory_order_relaxed) : 0;
}

std::uint64_t locks_of_thread(pid_t tid) noexcept {
  const ThreadSlot* s = slot_of(tid);
  return s != nullptr ? s->locks.load(std::memory_order_relaxed) : 0;
}

pid_t find_thread(const std::string& name) {
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return 0;
  pid_t found = 0;
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream comm(std::string("/proc/self/task/") + e->d_name + "/comm");
    std::string line;
    if (std::getline(comm, line) && line == name) found = static_cast<pid_t>(std::stol(e->d_name));
  }
  closedir(dir);
  return found;
}

bool allocation_counting_available() noexcept {
  const std::uint64_t before = t_thread_allocations;
  // Called through volatile pointers so that the compiler cannot elide the malloc/free pair.
  void* (*volatile allocate)(std::size_t) = std::malloc;
  void (*volatile release)(void*) = std::free;
  void* p = allocate(16);
  const bool counted = t_thread_allocations != before;
  release(p);
  return counted;
}

NoAllocationScope::NoAllocationScope() noexcept : start_(t_thread_allocations) {
  Eigen::internal::set_is_malloc_allowed(false);
}

NoAllocationScope::~NoAllocationScope() {
  Eigen::internal::set_is_malloc_allowed(true);
}

std::uint64_t NoAllocationScope::allocations() const noexcept {
  return t_thread_allocations - start_;
}

}  // namespace ctracc::test
