#include "ctracc/app/signal_wait.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <string.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace ctracc::app {

SignalWait::SignalWait(std::initializer_list<int> signals) {
  sigset_t set;
  sigemptyset(&set);
  for (const int s : signals) sigaddset(&set, s);
  // Blocked first: a signal sent between the two calls is pending, then readable.
  const int masked = pthread_sigmask(SIG_BLOCK, &set, nullptr);
  if (masked != 0) throw std::system_error(masked, std::generic_category(), "pthread_sigmask");
  fd_ = signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "signalfd");
}

SignalWait::~SignalWait() {
  ::close(fd_);
}

int SignalWait::take() noexcept {
  signalfd_siginfo info{};
  for (;;) {
    const ssize_t n = ::read(fd_, &info, sizeof info);
    if (n == static_cast<ssize_t>(sizeof info)) return static_cast<int>(info.ssi_signo);
    if (n < 0 && errno == EINTR) continue;
    return 0;  // EAGAIN: none pending (a signalfd read is all of a record or nothing)
  }
}

int SignalWait::wait(std::chrono::nanoseconds timeout) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    if (const int s = take()) return s;
    const auto left = deadline - Clock::now();
    if (left <= Clock::duration::zero()) return 0;
    const auto left_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    const timespec ts{static_cast<time_t>(left_ns / 1'000'000'000),
                      static_cast<long>(left_ns % 1'000'000'000)};
    pollfd p{fd_, POLLIN, 0};
    // ppoll's nanosecond timeout (poll's is whole milliseconds); its result is not needed: the
    // loop takes the signal if there is one and compares the clock with the deadline otherwise.
    (void)::ppoll(&p, 1, &ts, nullptr);
  }
}

std::string signal_name(int signal_number) {
  if (const char* abbreviation = sigabbrev_np(signal_number))
    return "SIG" + std::string(abbreviation);
  return "signal " + std::to_string(signal_number);
}

}  // namespace ctracc::app
