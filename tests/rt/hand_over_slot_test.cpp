// The hand-over slot: the preparing thread learns that the loop has finished with an object,
// not only that it took it. A loop thread that reads the replaced object while it applies the
// new one (as the adaptive law's Θ is carried over) must never see it freed: run under ASan and
// TSan, a release on "taken" alone is reported as a use-after-free or a data race.

#include "ctracc/rt/hand_over_slot.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <numeric>
#include <thread>
#include <vector>

namespace {

using ctracc::rt::HandOverResult;
using ctracc::rt::HandOverSlot;

struct Params {
  explicit Params(int g) : generation(g), values(512, g) {}
  int generation;
  std::vector<int> values;
  std::vector<int> carried = std::vector<int>(8, -1);  // copied from the object it replaces
};

struct Changes {
  Params* next = nullptr;
  bool carried_over = false;
};

TEST(HandOverSlot, TheOldObjectIsReleasedOnlyAfterTheLoopIsDone) {
  HandOverSlot<Changes> slot;
  auto current = std::make_unique<Params>(0);
  std::atomic<Params*> in_use{current.get()};
  std::atomic<bool> stop{false};
  std::atomic<long> applied{0};
  std::atomic<long> bad{0};

  std::thread loop([&] {
    while (!stop.load()) {
      if (Changes* c = slot.take()) {
        // Copy out of the object being replaced, slowly, while the preparing thread waits.
        Params* old = in_use.load(std::memory_order_relaxed);
        const long sum = std::accumulate(old->values.begin(), old->values.end(), 0L);
        if (sum != 512L * old->generation) bad.fetch_add(1);
        std::copy(old->values.begin(), old->values.begin() + 8, c->next->carried.begin());
        c->carried_over = true;
        in_use.store(c->next, std::memory_order_relaxed);
        slot.done(c);
        applied.fetch_add(1);
      }
      // Every tick reads the object in use.
      const Params* p = in_use.load(std::memory_order_relaxed);
      if (p->values[100] != p->generation) bad.fetch_add(1);
    }
  });

  for (int g = 1; g <= 2000; ++g) {
    auto next = std::make_unique<Params>(g);
    Changes c;
    c.next = next.get();
    ASSERT_EQ(slot.offer_and_wait(&c, std::chrono::seconds(5), [] { return true; }),
              HandOverResult::kApplied);
    EXPECT_TRUE(c.carried_over);
    EXPECT_EQ(next->carried[7], g - 1);
    // Acknowledged: the loop no longer uses the old object.
    current = std::move(next);
  }
  stop.store(true);
  loop.join();
  EXPECT_EQ(applied.load(), 2000);
  EXPECT_EQ(bad.load(), 0);
}

TEST(HandOverSlot, AnOfferTheLoopNeverTakesIsWithdrawn) {
  HandOverSlot<Changes> slot;
  Changes c;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(slot.offer_and_wait(&c, std::chrono::milliseconds(30), [] { return true; }),
            HandOverResult::kWithdrawn);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(30));
  EXPECT_EQ(slot.take(), nullptr);  // withdrawn: nothing left on offer

  // A loop that has ended: withdrawn at once.
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(slot.offer_and_wait(&c, std::chrono::seconds(10), [] { return false; }),
            HandOverResult::kWithdrawn);
  EXPECT_LT(std::chrono::steady_clock::now() - t1, std::chrono::seconds(1));
  EXPECT_EQ(slot.take(), nullptr);
}

TEST(HandOverSlot, TakenAtTheLastMomentCountsAsApplied) {
  HandOverSlot<Changes> slot;
  Changes c;
  std::atomic<bool> alive{true};
  std::thread loop([&] {
    while (true) {
      if (Changes* taken = slot.take()) {
        alive.store(false);  // the loop ends right after taking it ...
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        taken->carried_over = true;
        slot.done(taken);  // ... but finishes applying it first
        return;
      }
      std::this_thread::yield();
    }
  });
  EXPECT_EQ(slot.offer_and_wait(&c, std::chrono::seconds(5), [&] { return alive.load(); }),
            HandOverResult::kApplied);
  EXPECT_TRUE(c.carried_over);
  loop.join();
}

}  // namespace
