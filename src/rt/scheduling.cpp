#include "ctracc/rt/scheduling.hpp"

#include <alloca.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <system_error>

namespace ctracc::rt {

namespace {

std::string errno_text(int error_number) {
  std::string text = std::generic_category().message(error_number);
  if (const char* name = strerrorname_np(error_number)) {
    text += " (";
    text += name;
    text += ")";
  }
  return text;
}

SetupResult applied(const std::string& what) {
  return SetupResult{true, 0, what + ": applied"};
}

SetupResult refused(const std::string& what, int error_number, const std::string& hint) {
  std::string message = what + ": refused: " + errno_text(error_number);
  if (!hint.empty()) {
    message += "; " + hint;
  }
  return SetupResult{false, error_number, message};
}

std::string rlimit_text(int resource) {
  rlimit limit{};
  if (getrlimit(resource, &limit) != 0) {
    return "unknown";
  }
  if (limit.rlim_cur == RLIM_INFINITY) {
    return "unlimited";
  }
  return std::to_string(static_cast<unsigned long long>(limit.rlim_cur));
}

// Touches one byte per page of an alloca'd block; noinline so that the block is released when it
// returns. The volatile stores cannot be elided.
__attribute__((noinline)) void touch_stack(std::size_t bytes, std::size_t page) {
  auto* block = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t offset = 0; offset < bytes; offset += page) {
    block[offset] = 0;
  }
  block[bytes - 1] = 0;
}

}  // namespace

SetupResult set_fifo_priority(int priority) {
  const std::string what = "SCHED_FIFO priority " + std::to_string(priority);
  const int lowest = sched_get_priority_min(SCHED_FIFO);
  const int highest = sched_get_priority_max(SCHED_FIFO);
  if (priority < lowest || priority > highest) {
    return refused(what, EINVAL,
                   "SCHED_FIFO accepts priorities " + std::to_string(lowest) + " to " +
                       std::to_string(highest));
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    return applied(what);
  }
  std::string hint;
  if (rc == EPERM) {
    hint = "needs CAP_SYS_NICE or RLIMIT_RTPRIO >= " + std::to_string(priority) + " (now " +
           rlimit_text(RLIMIT_RTPRIO) +
           "; systemd LimitRTPRIO=, limits.conf rtprio), and a cgroup with real-time runtime; "
           "running with normal scheduling";
  }
  return refused(what, rc, hint);
}

SetupResult set_cpu_affinity(std::span<const int> cpus) {
  std::string what = "CPU affinity {";
  for (std::size_t i = 0; i < cpus.size(); ++i) {
    what += (i > 0 ? "," : "") + std::to_string(cpus[i]);
  }
  what += "}";
  if (cpus.empty()) {
    return refused(what, EINVAL, "the CPU list is empty");
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      return refused(what, EINVAL,
                     "CPU " + std::to_string(cpu) + " is not a CPU number (0 to " +
                         std::to_string(CPU_SETSIZE - 1) + ")");
    }
    CPU_SET(cpu, &set);
  }
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (rc == 0) {
    return applied(what);
  }
  std::string hint;
  if (rc == EINVAL) {
    hint = "none of these CPUs is online and allowed for this process (" +
           std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " online)";
  }
  return refused(what, rc, hint);
}

SetupResult lock_memory() {
  const std::string what = "mlockall(MCL_CURRENT | MCL_FUTURE)";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    return applied(what);
  }
  const int error_number = errno;
  std::string hint;
  if (error_number == EPERM || error_number == ENOMEM) {
    hint = "needs CAP_IPC_LOCK or RLIMIT_MEMLOCK above the process size (now " +
           rlimit_text(RLIMIT_MEMLOCK) +
           " bytes; systemd LimitMEMLOCK=infinity); running with pageable memory";
  }
  return refused(what, error_number, hint);
}

SetupResult prefault_stack(std::size_t bytes) {
  const std::string what = "pre-fault " + std::to_string(bytes) + " bytes of stack";
  if (bytes == 0) {
    return applied(what);
  }
  pthread_attr_t attr;
  int rc = pthread_getattr_np(pthread_self(), &attr);
  if (rc != 0) {
    return refused(what, rc, "cannot query the thread's stack");
  }
  void* stack_low = nullptr;
  std::size_t stack_size = 0;
  rc = pthread_attr_getstack(&attr, &stack_low, &stack_size);
  pthread_attr_destroy(&attr);
  if (rc != 0) {
    return refused(what, rc, "cannot query the thread's stack");
  }
  // The stack grows down from stack_low + stack_size; room left is from here down to stack_low,
  // less a margin for the frames of this call and of touch_stack.
  constexpr std::size_t kMargin = std::size_t{16} * 1024;
  const auto here = reinterpret_cast<std::uintptr_t>(&rc);
  const auto low = reinterpret_cast<std::uintptr_t>(stack_low);
  const std::size_t room = here > low ? static_cast<std::size_t>(here - low) : 0;
  if (bytes + kMargin > room) {
    return refused(what, ENOMEM,
                   "the thread's stack has " + std::to_string(room) + " bytes left of " +
                       std::to_string(stack_size) + "; raise the stack size");
  }
  touch_stack(bytes, static_cast<std::size_t>(sysconf(_SC_PAGESIZE)));
  return applied(what);
}

SetupResult set_stack_size(pthread_attr_t& attr, std::size_t bytes) {
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t rounded = (bytes + page - 1) / page * page;
  const std::string what = "thread stack size " + std::to_string(bytes) + " bytes";
  const auto minimum = static_cast<std::size_t>(PTHREAD_STACK_MIN);
  if (rounded < minimum) {
    return refused(what, EINVAL, "below PTHREAD_STACK_MIN (" + std::to_string(minimum) + ")");
  }
  const int rc = pthread_attr_setstacksize(&attr, rounded);
  if (rc != 0) {
    return refused(what, rc, "");
  }
  return applied(what);
}

SetupResult set_thread_name(const std::string& name) {
  const std::string what = "thread name '" + name + "'";
  constexpr std::size_t kMaxLength = 15;  // 16 bytes with the terminator (TASK_COMM_LEN)
  if (name.size() > kMaxLength) {
    return refused(what, ERANGE, "Linux allows at most 15 characters");
  }
  const int rc = pthread_setname_np(pthread_self(), name.c_str());
  if (rc != 0) {
    return refused(what, rc, "");
  }
  return applied(what);
}

}  // namespace ctracc::rt
