#include "ctracc/rt/spsc_ring.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/rt/rt_error.hpp"

namespace ctracc::rt {
namespace {

TEST(SpscRing, RejectsCapacityThatIsNotAPowerOfTwo) {
  for (std::size_t capacity : {0u, 1u, 3u, 6u, 1000u}) {
    EXPECT_THAT([&] { SpscRing<double> ring(SpscRingOptions{capacity}, 4); },
                ::testing::ThrowsMessage<RtError>(
                    ::testing::HasSubstr("capacity_records " + std::to_string(capacity))))
        << "capacity " << capacity;
  }
  EXPECT_THROW(SpscRing<double>(SpscRingOptions{8}, 0), RtError);
  EXPECT_NO_THROW(SpscRing<double>(SpscRingOptions{8}, 13));
}

TEST(SpscRing, FullRingRefusesAndCountsWithoutOverwriting) {
  SpscRing<int> ring(SpscRingOptions{4}, 2);
  for (int i = 0; i < 4; ++i) {
    const std::array<int, 2> record{i, -i};
    EXPECT_TRUE(ring.try_push(record));
  }
  const std::array<int, 2> extra{99, 99};
  EXPECT_FALSE(ring.try_push(extra));
  EXPECT_FALSE(ring.try_push(extra));
  EXPECT_EQ(ring.counters().overflows, 2u);
  EXPECT_EQ(ring.counters().pushed, 4u);
  EXPECT_EQ(ring.size_approx(), 4u);

  std::array<int, 2> out{};
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out[0], i);  // oldest first, the refused records never got in
    EXPECT_EQ(out[1], -i);
  }
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_EQ(ring.counters().popped, 4u);
  // Room again after popping.
  EXPECT_TRUE(ring.try_push(extra));
}

TEST(SpscRing, WrongRecordSizeIsRefusedWithoutCounting) {
  SpscRing<double> ring(SpscRingOptions{4}, 3);
  const std::array<double, 2> short_record{1.0, 2.0};
  EXPECT_FALSE(ring.try_push(short_record));
  std::array<double, 4> long_out{};
  EXPECT_FALSE(ring.try_pop(long_out));
  EXPECT_EQ(ring.counters().overflows, 0u);
  EXPECT_EQ(ring.counters().pushed, 0u);
}

TEST(SpscRing, ZeroCopyPushAndPopWrapAroundManyTimes) {
  SpscRing<double> ring(SpscRingOptions{8}, 3);
  double next_push = 0.0;
  double next_pop = 0.0;
  for (int round = 0; round < 1000; ++round) {
    const int burst = 1 + round % 8;  // 1..8 records, crossing the wrap point at every offset
    for (int i = 0; i < burst; ++i) {
      double* slot = ring.try_begin_push();
      ASSERT_NE(slot, nullptr);
      slot[0] = next_push;
      slot[1] = 2 * next_push;
      slot[2] = -next_push;
      ring.commit_push();
      next_push += 1.0;
    }
    for (int i = 0; i < burst; ++i) {
      const double* record = ring.front();
      ASSERT_NE(record, nullptr);
      EXPECT_EQ(record[0], next_pop);
      EXPECT_EQ(record[1], 2 * next_pop);
      EXPECT_EQ(record[2], -next_pop);
      ring.pop();
      next_pop += 1.0;
    }
    EXPECT_EQ(ring.front(), nullptr);
  }
  EXPECT_EQ(ring.counters().overflows, 0u);
}

TEST(SpscRing, PushAndPopDoNotAllocate) {
  SpscRing<double> ring(SpscRingOptions{16}, 7);
  std::array<double, 7> record{1, 2, 3, 4, 5, 6, 7};
  std::array<double, 7> out{};
  ctracc::test::NoAllocationScope scope;
  for (int i = 0; i < 100; ++i) {
    ring.try_push(record);
    if (i % 3 == 0) {
      ring.try_pop(out);
    }
  }
  (void)ring.counters();
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_GT(ring.counters().overflows, 0u);  // the test did exercise the full path
}

// Two threads, a small ring, the producer retrying on full: every record arrives exactly once and
// in order, and the refused attempts are exactly the counted overflows.
TEST(SpscRing, TwoThreadStressKeepsOrderAndCompleteness) {
  constexpr std::uint64_t kRecords = 2'000'000;
  constexpr std::size_t kWidth = 5;  // like a telemetry record: several words that must match
  SpscRing<std::uint64_t> ring(SpscRingOptions{64}, kWidth);
  std::uint64_t producer_failures = 0;

  std::thread producer([&] {
    std::array<std::uint64_t, kWidth> record{};
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      for (std::size_t w = 0; w < kWidth; ++w) {
        record[w] = i * kWidth + w;
      }
      while (!ring.try_push(record)) {
        ++producer_failures;
      }
    }
  });

  std::uint64_t expected = 0;
  std::uint64_t mismatches = 0;
  std::array<std::uint64_t, kWidth> out{};
  while (expected < kRecords) {
    if (!ring.try_pop(out)) {
      continue;
    }
    for (std::size_t w = 0; w < kWidth; ++w) {
      if (out[w] != expected * kWidth + w) {
        ++mismatches;
      }
    }
    ++expected;
  }
  producer.join();
  EXPECT_EQ(mismatches, 0u);
  EXPECT_FALSE(ring.try_pop(out));  // nothing extra
  const SpscRingCounters c = ring.counters();
  EXPECT_EQ(c.pushed, kRecords);
  EXPECT_EQ(c.popped, kRecords);
  EXPECT_EQ(c.overflows, producer_failures);
}

// A producer that never retries (the telemetry policy): what arrives is a strictly increasing
// subsequence, and arrivals + overflows account for every attempt.
TEST(SpscRing, TwoThreadLossyProducerAccountsForEveryAttempt) {
  constexpr std::uint64_t kAttempts = 1'000'000;
  SpscRing<std::uint64_t> ring(SpscRingOptions{16}, 2);
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kAttempts; ++i) {
      const std::array<std::uint64_t, 2> record{i, ~i};
      ring.try_push(record);
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t received = 0;
  std::uint64_t last = 0;
  bool ordered = true;
  std::array<std::uint64_t, 2> out{};
  for (;;) {
    const bool finished = done.load(std::memory_order_acquire);
    while (ring.try_pop(out)) {
      if ((received > 0 && out[0] <= last) || out[1] != ~out[0]) {
        ordered = false;
      }
      last = out[0];
      ++received;
    }
    if (finished) {
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(ordered);
  const SpscRingCounters c = ring.counters();
  EXPECT_EQ(received, c.pushed);
  EXPECT_EQ(c.pushed + c.overflows, kAttempts);
}

}  // namespace
}  // namespace ctracc::rt
