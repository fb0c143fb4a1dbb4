// SignalWait: which signal is returned, in which order, and how long wait() waits. The test
// sends itself SIGUSR1/SIGUSR2 (process-directed, as systemd's SIGTERM is); every test takes what
// it sent, so nothing is left pending for the next.

#include "ctracc/app/signal_wait.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <thread>

namespace ctracc::app {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// How much later than asked wait() may return on a loaded machine (two vCPUs shared with a
// build): the wake-up itself is microseconds, the rest is scheduling delay.
constexpr milliseconds kLateBound{300};

void send(int signal_number) {
  ASSERT_EQ(::kill(::getpid(), signal_number), 0);
}

TEST(SignalWait, APendingSignalIsReturnedAtOnce) {
  SignalWait signals({SIGUSR1, SIGUSR2});
  send(SIGUSR1);
  const auto start = Clock::now();
  EXPECT_EQ(signals.wait(std::chrono::seconds(10)), SIGUSR1);
  EXPECT_LT(Clock::now() - start, kLateBound);
  EXPECT_EQ(signals.take(), 0);
}

TEST(SignalWait, WithoutASignalTheTimeoutIsHonoured) {
  SignalWait signals({SIGUSR1});
  for (const milliseconds timeout :
       {milliseconds(0), milliseconds(1), milliseconds(20), milliseconds(150)}) {
    const auto start = Clock::now();
    EXPECT_EQ(signals.wait(timeout), 0);
    const auto waited = Clock::now() - start;
    EXPECT_GE(waited, timeout) << "returned early";
    EXPECT_LT(waited, timeout + kLateBound) << "timeout " << timeout.count() << " ms";
  }
}

TEST(SignalWait, ASignalSentDuringTheWaitEndsIt) {
  SignalWait signals({SIGUSR1, SIGUSR2});
  // The sender is created after the mask: it inherits it, so the signal stays pending for the
  // signalfd whichever thread the kernel would pick.
  const auto start = Clock::now();
  std::thread sender([] {
    std::this_thread::sleep_for(milliseconds(50));
    ::kill(::getpid(), SIGUSR2);
  });
  const int got = signals.wait(std::chrono::seconds(10));
  const auto waited = Clock::now() - start;
  sender.join();
  EXPECT_EQ(got, SIGUSR2);
  EXPECT_GE(waited, milliseconds(50));
  EXPECT_LT(waited, milliseconds(50) + kLateBound);
}

TEST(SignalWait, TakeReturnsEachPendingSignalOnceLowestFirst) {
  SignalWait signals({SIGUSR1, SIGUSR2});
  EXPECT_EQ(signals.take(), 0);
  send(SIGUSR2);
  send(SIGUSR1);
  send(SIGUSR1);  // not queued: a standard signal already pending is pending once
  EXPECT_EQ(signals.take(), SIGUSR1);
  EXPECT_EQ(signals.take(), SIGUSR2);
  EXPECT_EQ(signals.take(), 0);
  // Sent again after it was taken, it is a new one (ctraccd's "second SIGTERM").
  send(SIGUSR1);
  EXPECT_EQ(signals.take(), SIGUSR1);
  EXPECT_EQ(signals.take(), 0);
}

TEST(SignalWait, TheDescriptorIsReadableWhileASignalIsPending) {
  SignalWait signals({SIGUSR1});
  pollfd p{signals.fd(), POLLIN, 0};
  EXPECT_EQ(::poll(&p, 1, 0), 0);
  send(SIGUSR1);
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  EXPECT_TRUE(p.revents & POLLIN);
  EXPECT_EQ(signals.take(), SIGUSR1);
  EXPECT_EQ(::poll(&p, 1, 0), 0);
}

TEST(SignalWait, ASignalOutsideTheSetIsNotReturned) {
  // SIGUSR2 blocked by hand (its default action would end the test), not in the set.
  sigset_t other;
  sigemptyset(&other);
  sigaddset(&other, SIGUSR2);
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, &other, nullptr), 0);
  SignalWait signals({SIGUSR1});
  send(SIGUSR2);
  EXPECT_EQ(signals.wait(milliseconds(20)), 0);
  EXPECT_EQ(signals.take(), 0);
  const timespec none{0, 0};
  EXPECT_EQ(::sigtimedwait(&other, nullptr, &none), SIGUSR2) << "still pending, for its owner";
}

TEST(SignalWait, TheSignalsStayBlockedAfterTheDestructor) {
  { SignalWait signals({SIGUSR1}); }
  sigset_t mask;
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, nullptr, &mask), 0);
  EXPECT_EQ(sigismember(&mask, SIGUSR1), 1);
  send(SIGUSR1);  // pending, not fatal
  SignalWait again({SIGUSR1});
  EXPECT_EQ(again.take(), SIGUSR1);
}

TEST(SignalName, NamesAndNumbers) {
  EXPECT_EQ(signal_name(SIGTERM), "SIGTERM");
  EXPECT_EQ(signal_name(SIGINT), "SIGINT");
  EXPECT_EQ(signal_name(SIGHUP), "SIGHUP");
  EXPECT_EQ(signal_name(SIGCHLD), "SIGCHLD");
  EXPECT_EQ(signal_name(0), "signal 0");
  EXPECT_EQ(signal_name(1000), "signal 1000");
}

}  // namespace
}  // namespace ctracc::app
