#pragma once
// Lock-free single-producer single-consumer ring of fixed-size records (docs/ARCHITECTURE.md, "The
// tick": "telemetry ring push (lock-free SPSC)"). The record size is chosen at construction because
// the number of joints is a runtime value: a record is `record_size` consecutive elements of T,
// e.g. SpscRing<double> with record_size = 1 + 6 n for a telemetry tick. All storage is allocated
// (and touched) by the constructor; push and pop never allocate, lock, block or throw.
//
// Overflow policy: a push into a full ring fails, returns false and is counted. Nothing is ever
// overwritten, so the consumer sees every record it is given in push order, and
// pushed() + overflows() is the number of attempts.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <type_traits>

namespace ctracc::rt {

/// Options of SpscRing.
struct SpscRingOptions {
  /// Number of records the ring holds; a power of two (so that index -> slot is a mask), >= 2.
  std::size_t capacity_records = 4096;
};

/// Throws RtError when `options` or `record_size` cannot make a ring (message names the value).
void validate_spsc_ring(const SpscRingOptions& options, std::size_t record_size,
                        std::size_t element_size);

/// Counters of a ring, read from any thread (each value exact, the set not a single snapshot).
struct SpscRingCounters {
  std::uint64_t pushed = 0;     ///< records accepted by the ring
  std::uint64_t overflows = 0;  ///< pushes refused because the ring was full
  std::uint64_t popped = 0;     ///< records taken out by the consumer
};

/// Lock-free SPSC ring; exactly one producer thread and one consumer thread at a time.
template <class T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "records are copied as bytes");

 public:
  using Options = SpscRingOptions;

  /// Allocates capacity_records * record_size elements (zero-initialised, so the pages are
  /// faulted in before the loop starts). Throws RtError on invalid options.
  explicit SpscRing(const Options& options, std::size_t record_size = 1)
      : capacity_((validate_spsc_ring(options, record_size, sizeof(T)), options.capacity_records)),
        mask_(capacity_ - 1),
        record_size_(record_size),
        storage_(new T[capacity_ * record_size_]()) {}

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  std::size_t capacity() const noexcept { return capacity_; }
  std::size_t record_size() const noexcept { return record_size_; }

  // ---- producer side ----------------------------------------------------------------------

  /// rt-safe. Copies one record (exactly record_size() elements) into the ring. Returns false and
  /// counts an overflow when the ring is full; returns false without counting when the record
  /// has the wrong size (a programming error the caller's tests catch).
  bool try_push(std::span<const T> record) noexcept {
    if (record.size() != record_size_) {
      return false;
    }
    T* slot = try_begin_push();
    if (slot == nullptr) {
      return false;
    }
    std::memcpy(slot, record.data(), record_size_ * sizeof(T));
    commit_push();
    return true;
  }

  /// rt-safe. Zero-copy push, step 1: the slot to fill in place (record_size() elements), or
  /// nullptr (overflow counted) when the ring is full. Calling it again before commit_push()
  /// returns the same slot without counting anything twice.
  T* try_begin_push() noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);  // only we write head_
    if (head - cached_tail_ >= capacity_) {
      // Acquire pairs with the consumer's release store of tail_: everything the consumer did
      // with the slot it released (reading it) happens before we overwrite that slot.
      cached_tail_ = tail_.load(std::memory_order_acquire);
      if (head - cached_tail_ >= capacity_) {
        // Single writer of overflows_: a relaxed load+store is an exact increment, and readers on
        // other threads see an untorn (possibly slightly old) value.
        overflows_.store(overflows_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return nullptr;
      }
    }
    return slot(head);
  }

  /// rt-safe. Zero-copy push, step 2: publishes the slot returned by try_begin_push().
  void commit_push() noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    // Release pairs with the consumer's acquire load of head_: the record's contents written
    // before this store are visible to the consumer once it sees the new head.
    head_.store(head + 1, std::memory_order_release);
  }

  // ---- consumer side ----------------------------------------------------------------------

  /// Copies the oldest record into `out` (record_size() elements) and removes it; false when the
  /// ring is empty or `out` has the wrong size. rt-safe (it is also used off the loop).
  bool try_pop(std::span<T> out) noexcept {
    if (out.size() != record_size_) {
      return false;
    }
    const T* record = front();
    if (record == nullptr) {
      return false;
    }
    std::memcpy(out.data(), record, record_size_ * sizeof(T));
    pop();
    return true;
  }

  /// Zero-copy pop, step 1: the oldest record (valid until pop()), or nullptr when empty.
  const T* front() noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);  // only we write tail_
    if (tail == cached_head_) {
      // Acquire pairs with the producer's release store of head_ in commit_push(): the record's
      // contents are visible before we read them.
      cached_head_ = head_.load(std::memory_order_acquire);
      if (tail == cached_head_) {
        return nullptr;
      }
    }
    return slot(tail);
  }

  /// Zero-copy pop, step 2: releases the record returned by front() (which must be non-null).
  void pop() noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    // Release pairs with the producer's acquire load of tail_: our reads of the slot happen
    // before the producer may reuse it.
    tail_.store(tail + 1, std::memory_order_release);
  }

  // ---- any thread ---------------------------------------------------------------------------

  /// Records in the ring now (exact only when neither side is active).
  std::size_t size_approx() const noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    return head >= tail ? static_cast<std::size_t>(head - tail) : 0;
  }

  /// Counters; relaxed loads are enough because each is a monotone counter with one writer.
  SpscRingCounters counters() const noexcept {
    SpscRingCounters c;
    c.popped = tail_.load(std::memory_order_relaxed);
    c.pushed = head_.load(std::memory_order_relaxed);
    c.overflows = overflows_.load(std::memory_order_relaxed);
    return c;
  }

 private:
  // 64 bytes: the cache line of x86-64 and most ARMv8 cores. The producer's and the consumer's
  // indices live on different lines so that the two threads do not false-share.
  static constexpr std::size_t kCacheLine = 64;

  T* slot(std::uint64_t index) const noexcept {
    return storage_.get() + static_cast<std::size_t>(index & mask_) * record_size_;
  }

  const std::size_t capacity_;
  const std::uint64_t mask_;
  const std::size_t record_size_;
  const std::unique_ptr<T[]> storage_;

  // Indices are monotonic record counts (2^64 records never wrap in practice); slot = index & mask.
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};  ///< written by the producer only
  std::uint64_t cached_tail_ = 0;                           ///< producer's copy of tail_
  std::atomic<std::uint64_t> overflows_{0};                 ///< written by the producer only
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};  ///< written by the consumer only
  std::uint64_t cached_head_ = 0;                           ///< consumer's copy of head_
  // alignas makes sizeof a multiple of the line: neighbouring objects stay off tail_'s line.
};

}  // namespace ctracc::rt
