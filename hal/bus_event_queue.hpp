#pragma once
// The bus's events between the frame that caused them and the loop's take_events(): a fixed
// ring written and read on the loop thread (and by start() before the loop runs). A full ring
// drops the newest and counts it; only that count is read from other threads (status).
// Private to the hal module.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "ctracc/hal/bus_event.hpp"

namespace ctracc::hal {

class BusEventQueue {
 public:
  static constexpr std::size_t kCapacity = 64;

  void push(const BusEvent& e) noexcept {
    if (count_ == kCapacity) {
      lost_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    events_[(head_ + count_) % kCapacity] = e;
    ++count_;
  }
  /// Up to `max` events, oldest first, into `out`; returns how many.
  std::size_t take(BusEvent* out, std::size_t max) noexcept {
    std::size_t n = 0;
    for (; n < max && count_ > 0; ++n) {
      out[n] = events_[head_];
      head_ = (head_ + 1) % kCapacity;
      --count_;
    }
    return n;
  }
  std::uint64_t lost() const noexcept { return lost_.load(std::memory_order_relaxed); }

 private:
  std::array<BusEvent, kCapacity> events_{};
  std::size_t head_ = 0, count_ = 0;
  std::atomic<std::uint64_t> lost_{0};
};

}  // namespace ctracc::hal
