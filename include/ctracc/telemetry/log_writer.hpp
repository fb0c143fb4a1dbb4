#pragma once
// Telemetry from the loop to disk (docs/ARCHITECTURE.md, "The tick"): the loop thread pushes one
// record per tick into a lock-free SPSC ring (rt-safe, never blocks); a writer thread pops the
// records and appends them to the CSV log. Decimation (log every k-th tick) is applied on the push
// side, so the ring and the writer only carry the ticks that are logged. A full ring refuses the
// record and counts a drop; a write that fails (ENOSPC, EIO, EPIPE, EFBIG, a short write) counts
// every record it kept from the file: nothing is lost silently. Losses are counted live
// (counters()), and the writer thread logs them (spdlog warn: the first at once, then at most one
// summary line per loss_report_period_s). stop() joins the writer, drains what is left, flushes
// (and optionally fsyncs) the file: the log is complete up to the last accepted record, unless an
// I/O error stopped the writing (the file then ends at the error, perhaps with a row cut short).

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "ctracc/rt/spsc_ring.hpp"
#include "ctracc/telemetry/csv_log_file.hpp"
#include "ctracc/telemetry/tick_record_layout.hpp"

namespace ctracc::telemetry {

/// Options of LogWriter.
struct LogWriterOptions {
  std::string path;                          ///< the CSV log; required
  std::size_t decimation = 1;                ///< log every k-th tick (k >= 1); the first is logged
  std::size_t ring_capacity_records = 4096;  ///< power of two; 4 s of ticks at 1 kHz, k = 1
  double poll_period_s = 0.01;               ///< writer's sleep when the ring is empty, s
  bool fsync_on_stop = false;                ///< fsync the log before closing it
  std::size_t file_buffer_bytes = 1 << 16;   ///< write(2) granularity
  /// start() keeps this many previous logs (PATH.1 newest .. PATH.k oldest, log_rotation.hpp);
  /// 0 truncates PATH. At most kMaxKeepPrevious.
  std::size_t keep_previous = 5;
  /// After the first loss is logged, at most one summary line per this many seconds, s.
  double loss_report_period_s = 10.0;
  /// Refuse anything but a regular file at `path` (CsvLogFileOptions::regular_file_only).
  bool regular_file_only = true;
};

/// The largest LogWriterOptions::keep_previous.
inline constexpr std::size_t kMaxKeepPrevious = 1000;

/// Counters of a LogWriter, readable from any thread (each exact; not one atomic snapshot).
struct LogWriterCounters {
  std::uint64_t offered = 0;       ///< push() calls
  std::uint64_t decimated = 0;     ///< skipped by decimation (not a loss)
  std::uint64_t queued = 0;        ///< accepted into the ring
  std::uint64_t dropped = 0;       ///< refused: ring full, not started, wrong size (a loss)
  std::uint64_t written = 0;       ///< rows handed to the kernel whole (write(2) took them)
  std::uint64_t write_failed = 0;  ///< queued rows an I/O error kept from the file (a loss)
  std::uint64_t lost = 0;          ///< dropped + write_failed: every record that is not in the log
};

/// What stop() reports.
struct LogSummary {
  LogWriterCounters counters;
  bool ok = true;     ///< no I/O error
  std::string error;  ///< the first I/O error ("PATH: write: No space left on device")
};

/// Ring plus writer thread. One producer thread calls push(); set-up calls from another.
class LogWriter {
 public:
  using Options = LogWriterOptions;

  /// Validates the options and allocates the ring (throws TelemetryError / rt::RtError naming the
  /// option). The file is opened by start().
  LogWriter(const Options& options, std::size_t dof);
  /// Calls stop() if still running.
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// Keeps the previous log (options().keep_previous), opens (truncates) the log, writes the
  /// header, starts the writer thread. Throws TelemetryError naming the path when the file cannot
  /// be opened or is not a regular file, or if already started. Never blocks on a FIFO.
  void start();

  /// rt-safe: logs one tick (decimated; `state` a code of kRowStateNames). True when the record was
  /// queued or skipped by decimation; false when it was dropped (ring full, or not started, or a
  /// size mismatch).
  bool push(double t_s, const Eigen::Ref<const Eigen::VectorXd>& qd,
            const Eigen::Ref<const Eigen::VectorXd>& q,
            const Eigen::Ref<const Eigen::VectorXd>& dqd,
            const Eigen::Ref<const Eigen::VectorXd>& dq,
            const Eigen::Ref<const Eigen::VectorXd>& tau,
            const Eigen::Ref<const Eigen::VectorXd>& rho, std::size_t state) noexcept;

  /// rt-safe: the same for a record already packed (layout().width() doubles).
  bool push_record(std::span<const double> record) noexcept;

  /// Stops the writer, drains the ring, flushes and closes the log. Call after the producer has
  /// stopped pushing (e.g. after joining the loop thread): records pushed later are dropped.
  /// Idempotent: a second call returns the same summary.
  LogSummary stop();

  /// Live, from any thread; `written` and `write_failed` move when the writer thread writes
  /// (at least every poll_period_s while records arrive).
  LogWriterCounters counters() const noexcept;
  /// The first I/O error ("PATH: write: No space left on device"), empty while there is none.
  /// Any thread.
  std::string error() const;
  const TickRecordLayout& layout() const noexcept { return layout_; }
  const Options& options() const noexcept { return options_; }
  bool running() const noexcept { return accepting_.load(std::memory_order_acquire); }

 private:
  enum class Admission { kReject, kSkip, kQueue };
  Admission admit() noexcept;  // counts the offer; accepting check and decimation (producer side)
  void writer_main() noexcept;
  std::size_t drain() noexcept;
  void publish_file_counters() noexcept;    // consumer: written_, write_failed_, error_
  void report_losses(bool final) noexcept;  // logs new losses, rate-limited

  Options options_;
  TickRecordLayout layout_;
  rt::SpscRing<double> ring_;
  std::vector<double> scratch_;  // one record, used by the consumer only
  std::unique_ptr<CsvLogFile> file_;
  std::thread writer_;
  std::optional<LogSummary> summary_;

  std::atomic<bool> accepting_{false};  // push() allowed (set by start, cleared by stop)
  std::atomic<bool> stop_requested_{false};
  // Producer-only counters (single writer, relaxed; see rt::SpscRing for the argument).
  std::atomic<std::uint64_t> offered_{0};
  std::atomic<std::uint64_t> decimated_{0};
  std::atomic<std::uint64_t> rejected_{0};  // not accepting or wrong size
  // Consumer-only counters.
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> write_failed_{0};
  std::uint64_t refused_appends_ = 0;  // popped after the file failed

  mutable std::mutex error_mutex_;
  std::string error_;  // guarded by error_mutex_

  // Loss reports, by the writer thread (then by stop(), after joining it).
  std::uint64_t reported_lost_ = 0;
  bool reported_error_ = false;
  std::chrono::steady_clock::time_point last_report_{};
};

}  // namespace ctracc::telemetry
