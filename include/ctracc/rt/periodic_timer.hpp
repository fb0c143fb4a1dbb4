#pragma once
// Loop timing (docs/ARCHITECTURE.md, "Real-time rules"): absolute deadlines d_k = d_0 + k P on
// CLOCK_MONOTONIC, slept to with clock_nanosleep(TIMER_ABSTIME). Deadlines lie on one fixed grid
// for the whole run, so neither wake latency nor a late tick shifts later ticks (no drift). A
// deadline already in the past when the loop asks for it is missed: the timer skips forward by
// whole periods to the first grid deadline still in the future and counts the skipped ones as
// overruns.

#include <cstdint>

namespace ctracc::rt {

/// Options of PeriodicTimer.
struct PeriodicTimerOptions {
  /// Loop rate; accepted kMinRateHz..kMaxRateHz (docs/CONFIG.md, loop.rate_hz).
  double rate_hz = 1000.0;
};

/// What one wait() observed.
struct TickTiming {
  std::uint64_t index = 0;           ///< grid index k of this tick's deadline (d_k = d_0 + k P)
  std::int64_t deadline_ns = 0;      ///< d_k, CLOCK_MONOTONIC ns
  std::int64_t wake_ns = 0;          ///< when the thread actually woke, CLOCK_MONOTONIC ns
  std::int64_t wake_latency_ns = 0;  ///< wake_ns − deadline_ns
  /// Deadlines skipped since the previous tick (0 normally); the controller's dt for this tick is
  /// (1 + missed_periods) P.
  std::uint64_t missed_periods = 0;
  /// Consecutive ticks (this one included) that found their deadline missed; 0 when on time.
  std::uint64_t overrun_streak = 0;
};

/// Result of skip_missed_deadlines().
struct DeadlineAdvance {
  std::int64_t deadline_ns = 0;  ///< first grid deadline >= now
  std::uint64_t missed = 0;      ///< grid deadlines < now that were skipped
};

/// Pure function behind the overrun rule: given the next grid deadline and the time now, the
/// first deadline at or after now on the same grid and how many were skipped. A deadline equal
/// to now is not missed (the sleep returns at once and the tick runs on time).
DeadlineAdvance skip_missed_deadlines(std::int64_t next_deadline_ns, std::int64_t now_ns,
                                      std::int64_t period_ns) noexcept;

/// Periodic timer of the loop thread (one thread owns it).
class PeriodicTimer {
 public:
  using Options = PeriodicTimerOptions;
  static constexpr double kMinRateHz = 250.0;
  static constexpr double kMaxRateHz = 8000.0;

  /// Throws RtError when rate_hz is outside [kMinRateHz, kMaxRateHz] or not finite.
  explicit PeriodicTimer(const Options& options = {});

  /// Period in integer ns, round(1e9 / rate_hz): exact when rate_hz divides 1e9 (250, 500, 1000,
  /// 2000, 4000, 8000 Hz, ...); otherwise the loop runs at 1e9 / period_ns(), and the controller
  /// must use period_s() as its dt (the grid itself never drifts).
  std::int64_t period_ns() const noexcept { return period_ns_; }
  double period_s() const noexcept { return static_cast<double>(period_ns_) * 1e-9; }

  /// rt-safe: sets d_0 (the first deadline) and resets the counters.
  void start(std::int64_t first_deadline_ns) noexcept;
  /// rt-safe: d_0 = now + one period.
  void start() noexcept;

  /// rt-safe: sleeps to the next deadline (skipping missed ones, see the file comment) and
  /// reports what it saw. Call start() first.
  TickTiming wait() noexcept;

  /// Total deadlines skipped since start().
  std::uint64_t missed_periods() const noexcept { return missed_total_; }
  /// d_0 of the current run.
  std::int64_t first_deadline_ns() const noexcept { return first_deadline_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t first_deadline_ns_ = 0;
  std::int64_t next_deadline_ns_ = 0;
  std::uint64_t next_index_ = 0;
  std::uint64_t missed_total_ = 0;
  std::uint64_t overrun_streak_ = 0;
};

}  // namespace ctracc::rt
