#pragma once
// One object at a time handed from a preparing thread to the loop thread, with an explicit
// acknowledgement: the preparing thread learns not only that the loop took the object but that
// the loop has finished applying it (and no longer touches what it replaced), and only then
// releases the old objects. Releasing on "taken" alone is a use-after-free when the loop still
// reads the old object while applying the new one (e.g. carrying the adaptive state over).
// docs/ARCHITECTURE.md, "One hand-over".

#include <atomic>
#include <chrono>
#include <thread>

namespace ctracc::rt {

/// Outcome of HandOverSlot::offer_and_wait.
enum class HandOverResult {
  kApplied,    ///< the loop took the object and called done() on it
  kWithdrawn,  ///< the loop did not take it in time (or has ended): taken back, never used
};

template <class T>
class HandOverSlot {
 public:
  /// rt-safe, loop thread: the object on offer, or nullptr. After a non-null take() the loop must
  /// call done() with it in the same tick.
  T* take() noexcept { return pending_.exchange(nullptr, std::memory_order_acq_rel); }
  /// rt-safe, loop thread: the loop has applied `item` and no longer uses what it replaced.
  void done(T* item) noexcept { done_.store(item, std::memory_order_release); }

  /// Preparing thread (one at a time, e.g. under the daemon's control mutex): offers `item`,
  /// then waits until the loop has applied it, or withdraws it when `timeout` passes or
  /// `loop_alive()` turns false before the loop took it. Once taken, it waits for done() without
  /// a time limit: the loop calls done() in the tick that took it.
  template <class Alive>
  HandOverResult offer_and_wait(T* item, std::chrono::steady_clock::duration timeout,
                                Alive&& loop_alive) {
    done_.store(nullptr, std::memory_order_relaxed);
    pending_.store(item, std::memory_order_release);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (done_.load(std::memory_order_acquire) == item) {
        done_.store(nullptr, std::memory_order_relaxed);
        return HandOverResult::kApplied;
      }
      if (!loop_alive() || std::chrono::steady_clock::now() > deadline) {
        T* expected = item;
        if (pending_.compare_exchange_strong(expected, nullptr, std::memory_order_acq_rel))
          return HandOverResult::kWithdrawn;
        // Taken at the last moment: done() follows within the tick.
        while (done_.load(std::memory_order_acquire) != item) std::this_thread::yield();
        done_.store(nullptr, std::memory_order_relaxed);
        return HandOverResult::kApplied;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }

 private:
  std::atomic<T*> pending_{nullptr};
  std::atomic<T*> done_{nullptr};
};

}  // namespace ctracc::rt
