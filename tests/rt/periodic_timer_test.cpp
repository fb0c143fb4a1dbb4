#include "ctracc/rt/periodic_timer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "allocation_counter.hpp"
#include "ctracc/rt/monotonic_clock.hpp"
#include "ctracc/rt/rt_error.hpp"

namespace ctracc::rt {
namespace {

using ::testing::HasSubstr;

TEST(PeriodicTimer, AcceptsOnly250HzTo8kHz) {
  for (double rate : {249.9, 8000.1, 0.0, -1000.0, std::numeric_limits<double>::quiet_NaN(),
                      std::numeric_limits<double>::infinity()}) {
    EXPECT_THAT([&] { PeriodicTimer timer(PeriodicTimerOptions{rate}); },
                ::testing::ThrowsMessage<RtError>(
                    ::testing::AllOf(HasSubstr("rate_hz"), HasSubstr("250 Hz to 8000 Hz"))))
        << "rate " << rate;
  }
  EXPECT_EQ(PeriodicTimer(PeriodicTimerOptions{250.0}).period_ns(), 4'000'000);
  EXPECT_EQ(PeriodicTimer(PeriodicTimerOptions{1000.0}).period_ns(), 1'000'000);
  EXPECT_EQ(PeriodicTimer(PeriodicTimerOptions{8000.0}).period_ns(), 125'000);
  EXPECT_EQ(PeriodicTimer(PeriodicTimerOptions{3000.0}).period_ns(), 333'333);
  EXPECT_DOUBLE_EQ(PeriodicTimer(PeriodicTimerOptions{4000.0}).period_s(), 250e-6);
}

TEST(SkipMissedDeadlines, OnTimeAndExactlyAtTheDeadlineSkipNothing) {
  EXPECT_EQ(skip_missed_deadlines(1000, 400, 100).missed, 0u);
  EXPECT_EQ(skip_missed_deadlines(1000, 400, 100).deadline_ns, 1000);
  EXPECT_EQ(skip_missed_deadlines(1000, 1000, 100).missed, 0u);
  EXPECT_EQ(skip_missed_deadlines(1000, 1000, 100).deadline_ns, 1000);
}

TEST(SkipMissedDeadlines, LateSkipsWholePeriodsToTheFirstFutureGridPoint) {
  // 1 ns late: that deadline is missed, the next one (1100) is in the future.
  EXPECT_EQ(skip_missed_deadlines(1000, 1001, 100).missed, 1u);
  EXPECT_EQ(skip_missed_deadlines(1000, 1001, 100).deadline_ns, 1100);
  // 3.5 periods late: 1000, 1100, 1200, 1300 passed; 1400 is next.
  EXPECT_EQ(skip_missed_deadlines(1000, 1350, 100).missed, 4u);
  EXPECT_EQ(skip_missed_deadlines(1000, 1350, 100).deadline_ns, 1400);
  // Landing exactly on a later grid point: that one is not missed.
  EXPECT_EQ(skip_missed_deadlines(1000, 1300, 100).missed, 3u);
  EXPECT_EQ(skip_missed_deadlines(1000, 1300, 100).deadline_ns, 1300);
}

// Real clock, 1 kHz: every deadline sits on the grid d0 + k P (no drift however late a wake is),
// the thread never wakes before its deadline, and waiting allocates nothing.
TEST(PeriodicTimer, DeadlinesStayOnTheGridAndWakesAreNeverEarly) {
  PeriodicTimer timer(PeriodicTimerOptions{1000.0});
  timer.start();
  const std::int64_t d0 = timer.first_deadline_ns();
  std::uint64_t previous_index = 0;
  std::uint64_t missed = 0;
  ctracc::test::NoAllocationScope scope;
  for (int i = 0; i < 200; ++i) {
    const TickTiming tick = timer.wait();
    EXPECT_EQ(tick.deadline_ns, d0 + static_cast<std::int64_t>(tick.index) * timer.period_ns());
    EXPECT_GE(tick.wake_ns, tick.deadline_ns);
    EXPECT_EQ(tick.wake_latency_ns, tick.wake_ns - tick.deadline_ns);
    if (i > 0) {
      EXPECT_EQ(tick.index, previous_index + 1 + tick.missed_periods);
    }
    previous_index = tick.index;
    missed += tick.missed_periods;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(timer.missed_periods(), missed);
  EXPECT_EQ(previous_index, 199u + missed);
}

// A tick that computes for 3.5 periods misses at least three deadlines; the timer skips them,
// counts them and stays on the grid.
TEST(PeriodicTimer, OverrunIsDetectedCountedAndSkipped) {
  PeriodicTimer timer(PeriodicTimerOptions{1000.0});
  timer.start();
  const std::int64_t p = timer.period_ns();
  const std::int64_t d0 = timer.first_deadline_ns();
  const TickTiming first = timer.wait();
  const std::int64_t busy_until = first.wake_ns + 7 * p / 2;
  while (monotonic_now_ns() < busy_until) {
  }
  const TickTiming late = timer.wait();
  EXPECT_GE(late.missed_periods, 3u);
  EXPECT_GE(late.overrun_streak, 1u);
  EXPECT_EQ(late.index, first.index + 1 + late.missed_periods);
  EXPECT_EQ(late.deadline_ns, d0 + static_cast<std::int64_t>(late.index) * p);
  EXPECT_GT(late.deadline_ns, busy_until);  // skipped to a future deadline, not run at once
  EXPECT_GE(timer.missed_periods(), 3u);

  // Back on time: the streak resets (allow a few ticks on a loaded machine).
  bool reset = false;
  for (int i = 0; i < 50 && !reset; ++i) {
    const TickTiming tick = timer.wait();
    reset = tick.overrun_streak == 0 && tick.missed_periods == 0;
  }
  EXPECT_TRUE(reset);
}

TEST(PeriodicTimer, RestartResetsCounters) {
  PeriodicTimer timer(PeriodicTimerOptions{8000.0});
  const std::int64_t now = monotonic_now_ns();
  timer.start(now - 10 * timer.period_ns());  // start in the past: the first wait skips
  const TickTiming tick = timer.wait();
  EXPECT_GE(tick.missed_periods, 10u);
  timer.start(monotonic_now_ns() + timer.period_ns());
  EXPECT_EQ(timer.missed_periods(), 0u);
  const TickTiming again = timer.wait();
  EXPECT_EQ(again.deadline_ns - timer.first_deadline_ns(),
            static_cast<std::int64_t>(again.index) * timer.period_ns());
}

}  // namespace
}  // namespace ctracc::rt
