#pragma once
// Signals taken synchronously by a process's main thread (signalfd), shared by ctraccd's and
// ctracc-plantd's process mains: no handler runs on any thread, so nothing is interrupted and
// nothing runs in a signal context. Not real-time: the main thread waits here, never the loop.

#include <chrono>
#include <initializer_list>
#include <string>

namespace ctracc::app {

/// The given signals blocked and readable through one non-blocking signalfd.
///
/// The constructor blocks the signals in the calling thread; every thread it creates from then on
/// inherits the mask, so create it before the other threads. The destructor closes the
/// descriptor and leaves the signals blocked: a signal arriving after the last take() stays
/// pending rather than running its default action (a late SIGTERM would otherwise kill a
/// process that is already writing its summary).
///
/// Standard signals do not queue: two of the same number that arrive before one is taken are
/// taken once. A "second SIGTERM" is one sent after the first was taken.
class SignalWait {
 public:
  /// Throws std::system_error ("signalfd: reason") when the descriptor cannot be made.
  explicit SignalWait(std::initializer_list<int> signals);
  ~SignalWait();
  SignalWait(const SignalWait&) = delete;
  SignalWait& operator=(const SignalWait&) = delete;

  /// Waits until one of the signals is pending or `timeout` has passed; returns its number, or 0
  /// after the timeout. Returns no earlier than `timeout` without a signal (a wake-up that is not
  /// one, such as EINTR, waits again for the rest); a pending signal is returned at once.
  int wait(std::chrono::nanoseconds timeout);

  /// Takes one pending signal without waiting: its number, or 0 when none is pending. Several
  /// pending ones are taken lowest number first.
  int take() noexcept;

  /// The descriptor, for a poll() over it and other descriptors (readable when a signal is
  /// pending); then take() until it returns 0.
  int fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
};

/// "SIGTERM", "SIGINT", "SIGHUP", ...; "signal N" for a number without a name.
std::string signal_name(int signal_number);

}  // namespace ctracc::app
