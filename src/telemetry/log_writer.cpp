#include "ctracc/telemetry/log_writer.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "ctracc/telemetry/log_rotation.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {

namespace {
constexpr auto kRelaxed = std::memory_order_relaxed;

void bump(std::atomic<std::uint64_t>& counter) noexcept {
  counter.store(counter.load(kRelaxed) + 1, kRelaxed);  // single writer: exact increment
}

const LogWriterOptions& validated(const LogWriterOptions& options) {
  if (options.path.empty()) {
    throw TelemetryError("telemetry log path: empty");
  }
  if (options.decimation == 0) {
    throw TelemetryError("telemetry decimation 0: must be >= 1 (1 = every tick)");
  }
  if (!(options.poll_period_s > 0.0) || options.poll_period_s > 1.0) {
    std::ostringstream msg;
    msg << "telemetry poll_period_s " << options.poll_period_s << ": must be in (0, 1] s";
    throw TelemetryError(msg.str());
  }
  if (options.keep_previous > kMaxKeepPrevious) {
    throw TelemetryError("telemetry keep_previous " + std::to_string(options.keep_previous) +
                         ": must be at most " + std::to_string(kMaxKeepPrevious));
  }
  if (!(options.loss_report_period_s > 0.0) || !std::isfinite(options.loss_report_period_s)) {
    std::ostringstream msg;
    msg << "telemetry loss_report_period_s " << options.loss_report_period_s
        << ": must be positive and finite, s";
    throw TelemetryError(msg.str());
  }
  return options;
}

// "3 dropped at the ring (full or not running), 120 not written (PATH: write: No space left on
// device)".
std::string loss_parts(const LogWriterCounters& c, const std::string& error) {
  std::string text;
  if (c.dropped > 0) text = fmt::format("{} dropped at the ring (full or not running)", c.dropped);
  if (c.write_failed > 0 || !error.empty()) {
    if (!text.empty()) text += ", ";
    text += fmt::format("{} not written", c.write_failed);
    if (!error.empty()) text += " (" + error + ")";
  }
  return text;
}
}  // namespace

LogWriter::LogWriter(const Options& options, std::size_t dof)
    : options_(validated(options)),
      layout_(dof),
      ring_(rt::SpscRingOptions{options.ring_capacity_records}, layout_.width()),
      scratch_(layout_.width(), 0.0) {}

LogWriter::~LogWriter() {
  stop();
}

void LogWriter::start() {
  if (file_ || summary_) {
    throw TelemetryError(options_.path + ": telemetry log writer already started");
  }
  CsvLogFileOptions file_options;
  file_options.fsync_on_close = options_.fsync_on_stop;
  file_options.buffer_bytes = options_.file_buffer_bytes;
  file_options.regular_file_only = options_.regular_file_only;
  struct stat st {};
  const bool pipe_or_device = !options_.regular_file_only &&
                              ::stat(options_.path.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
  if (!pipe_or_device) {
    rotate_previous_logs(options_.path, options_.keep_previous);
  }
  file_ = std::make_unique<CsvLogFile>(options_.path, layout_, file_options);
  stop_requested_.store(false, kRelaxed);
  writer_ = std::thread([this] { writer_main(); });
  // Release: a producer that sees accepting_ (acquire) runs after the ring and file exist.
  accepting_.store(true, std::memory_order_release);
}

LogWriter::Admission LogWriter::admit() noexcept {
  const std::uint64_t n = offered_.load(kRelaxed);
  offered_.store(n + 1, kRelaxed);
  if (!accepting_.load(std::memory_order_acquire)) {
    bump(rejected_);
    return Admission::kReject;
  }
  if (n % options_.decimation != 0) {
    bump(decimated_);
    return Admission::kSkip;
  }
  return Admission::kQueue;
}

bool LogWriter::push(double t_s, const Eigen::Ref<const Eigen::VectorXd>& qd,
                     const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& dqd,
                     const Eigen::Ref<const Eigen::VectorXd>& dq,
                     const Eigen::Ref<const Eigen::VectorXd>& tau,
                     const Eigen::Ref<const Eigen::VectorXd>& rho, std::size_t state) noexcept {
  const Admission admission = admit();
  if (admission != Admission::kQueue) {
    return admission == Admission::kSkip;
  }
  double* slot = ring_.try_begin_push();
  if (slot == nullptr) {
    return false;  // counted by the ring as an overflow
  }
  if (!layout_.pack(std::span<double>(slot, layout_.width()), t_s, qd, q, dqd, dq, tau, rho,
                    state)) {
    bump(rejected_);
    return false;  // slot not committed: it is reused by the next push
  }
  ring_.commit_push();
  return true;
}

bool LogWriter::push_record(std::span<const double> record) noexcept {
  const Admission admission = admit();
  if (admission != Admission::kQueue) {
    return admission == Admission::kSkip;
  }
  if (record.size() != layout_.width()) {
    bump(rejected_);
    return false;
  }
  return ring_.try_push(record);
}

std::size_t LogWriter::drain() noexcept {
  std::size_t n = 0;
  while (const double* record = ring_.front()) {
    if (!file_->append(std::span<const double>(record, layout_.width()))) {
      ++refused_appends_;  // the file failed before: this record is lost too
    }
    ring_.pop();
    ++n;
  }
  publish_file_counters();
  return n;
}

void LogWriter::publish_file_counters() noexcept {
  written_.store(file_->rows_written(), kRelaxed);
  write_failed_.store(refused_appends_ + file_->rows_lost(), kRelaxed);
  if (!file_->ok()) {
    try {
      std::lock_guard lock(error_mutex_);
      if (error_.empty()) error_ = file_->error_message();
    } catch (...) {
      // std::bad_alloc of the message: the counters still tell the loss.
    }
  }
}

void LogWriter::report_losses(bool final) noexcept {
  const LogWriterCounters c = counters();
  const bool new_error = !reported_error_ && file_ && !file_->ok();
  if (c.lost == reported_lost_ && !new_error) return;
  const auto now = std::chrono::steady_clock::now();
  const bool first = reported_lost_ == 0 && !reported_error_;
  const auto period = std::chrono::duration<double>(options_.loss_report_period_s);
  if (!first && !new_error && !final && now - last_report_ < period) return;
  try {
    const std::string parts = loss_parts(c, error());
    if (first) {
      spdlog::warn("telemetry log {}: records lost: {}", options_.path, parts);
    } else {
      const double since_s = std::chrono::duration<double>(now - last_report_).count();
      spdlog::warn("telemetry log {}: {} more records lost in the last {:.1f} s; {} in all: {}",
                   options_.path, c.lost - reported_lost_, since_s, c.lost, parts);
    }
  } catch (...) {
    // Logging must not take the writer down; the counters keep the count.
  }
  reported_lost_ = c.lost;
  reported_error_ = reported_error_ || new_error;
  last_report_ = now;
}

void LogWriter::writer_main() noexcept {
  const auto poll = std::chrono::duration<double>(options_.poll_period_s);
  for (;;) {
    // Acquire pairs with stop()'s release store: pushes that happened before stop() was called
    // are in the ring when we drain below, so the final drain sees them.
    const bool stopping = stop_requested_.load(std::memory_order_acquire);
    const std::size_t drained = drain();
    if (stopping) {
      break;
    }
    if (drained == 0) {
      file_->flush();  // idle: keep the file current for readers (tail -f, ctracc report)
      publish_file_counters();
      report_losses(false);
      std::this_thread::sleep_for(poll);
    } else {
      report_losses(false);
    }
  }
}

LogSummary LogWriter::stop() {
  if (summary_) {
    return *summary_;
  }
  LogSummary summary;
  if (file_) {
    accepting_.store(false, std::memory_order_release);
    stop_requested_.store(true, std::memory_order_release);
    writer_.join();
    drain();  // the writer is gone: this thread is now the only consumer
    file_->close();
    publish_file_counters();
    report_losses(true);
    summary.ok = file_->ok();
    summary.error = file_->error_message();
  }
  summary.counters = counters();
  summary_ = summary;
  return summary;
}

LogWriterCounters LogWriter::counters() const noexcept {
  LogWriterCounters c;
  const rt::SpscRingCounters ring = ring_.counters();
  c.offered = offered_.load(kRelaxed);
  c.decimated = decimated_.load(kRelaxed);
  c.queued = ring.pushed;
  c.dropped = ring.overflows + rejected_.load(kRelaxed);
  c.written = written_.load(kRelaxed);
  c.write_failed = write_failed_.load(kRelaxed);
  c.lost = c.dropped + c.write_failed;
  return c;
}

std::string LogWriter::error() const {
  std::lock_guard lock(error_mutex_);
  return error_;
}

}  // namespace ctracc::telemetry
