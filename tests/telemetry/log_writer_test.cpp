#include "ctracc/telemetry/log_writer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <thread>

#include "allocation_counter.hpp"
#include "ctracc/rt/rt_error.hpp"
#include "ctracc/telemetry/telemetry_csv_reader.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"
#include "file_size_limit.hpp"
#include "test_files.hpp"

namespace ctracc::telemetry {
namespace {

using ::testing::HasSubstr;

using testing::complete_lines;
using testing::read_text;
using testing::temp_path;

// One tick of a fake two-joint loop: values derived from the tick number, so that a row read
// back identifies its tick.
struct FakeTick {
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(2), q = Eigen::VectorXd::Zero(2),
                  dqd = Eigen::VectorXd::Zero(2), dq = Eigen::VectorXd::Zero(2),
                  tau = Eigen::VectorXd::Zero(2), rho = Eigen::VectorXd::Zero(2);
  double t = 0.0;
  std::size_t state = 0;
  void set(std::uint64_t k) {
    t = static_cast<double>(k) * 1e-3;
    state = static_cast<std::size_t>(k % kRowStateNames.size());
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double base = static_cast<double>(k) + 0.125 * static_cast<double>(j);
      qd[j] = base;
      q[j] = -base;
      dqd[j] = 2 * base;
      dq[j] = 3 * base;
      tau[j] = 4 * base;
      rho[j] = 5 * base;
    }
  }
  bool push(LogWriter& writer) { return writer.push(t, qd, q, dqd, dq, tau, rho, state); }
};

void expect_row_is_tick(const TelemetryLog& log, std::size_t row, std::uint64_t k) {
  FakeTick tick;
  tick.set(k);
  ASSERT_EQ(log.time_s(row), tick.t) << "row " << row;
  for (std::size_t j = 0; j < 2; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    EXPECT_EQ(log.value(row, Quantity::kQd, j), tick.qd[i]);
    EXPECT_EQ(log.value(row, Quantity::kQ, j), tick.q[i]);
    EXPECT_EQ(log.value(row, Quantity::kDqd, j), tick.dqd[i]);
    EXPECT_EQ(log.value(row, Quantity::kDq, j), tick.dq[i]);
    EXPECT_EQ(log.value(row, Quantity::kTau, j), tick.tau[i]);
    EXPECT_EQ(log.value(row, Quantity::kRho, j), tick.rho[i]);
  }
  EXPECT_EQ(log.state(row), tick.state) << "row " << row;
}

// A producer thread standing in for the loop pushes 20 000 ticks at full speed; the ring is large
// enough that nothing drops. After stop() the file holds every tick, in order, exactly.
TEST(LogWriter, LogIsCompleteAndOrderedAfterStop) {
  LogWriterOptions options;
  options.path = temp_path("complete.csv");
  options.ring_capacity_records = 1 << 15;
  options.fsync_on_stop = true;
  LogWriter writer(options, 2);
  writer.start();
  constexpr std::uint64_t kTicks = 20'000;
  std::uint64_t allocations = 1;
  std::thread loop([&] {
    FakeTick tick;
    ctracc::test::NoAllocationScope scope;
    for (std::uint64_t k = 0; k < kTicks; ++k) {
      tick.set(k);
      tick.push(writer);
    }
    allocations = scope.allocations();
  });
  loop.join();
  const LogSummary summary = writer.stop();
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(summary.ok) << summary.error;
  EXPECT_EQ(summary.counters.offered, kTicks);
  EXPECT_EQ(summary.counters.queued, kTicks);
  EXPECT_EQ(summary.counters.dropped, 0u);
  EXPECT_EQ(summary.counters.written, kTicks);

  const TelemetryLog log = read_telemetry_csv(options.path);
  ASSERT_EQ(log.size(), kTicks);
  for (std::uint64_t k = 0; k < kTicks; k += 997) {
    expect_row_is_tick(log, k, k);
  }
  expect_row_is_tick(log, kTicks - 1, kTicks - 1);
}

TEST(LogWriter, DecimationLogsEveryKthTickStartingWithTheFirst) {
  LogWriterOptions options;
  options.path = temp_path("decimated.csv");
  options.decimation = 10;
  LogWriter writer(options, 2);
  writer.start();
  FakeTick tick;
  for (std::uint64_t k = 0; k <= 1000; ++k) {
    tick.set(k);
    EXPECT_TRUE(tick.push(writer));
  }
  const LogSummary summary = writer.stop();
  EXPECT_EQ(summary.counters.offered, 1001u);
  EXPECT_EQ(summary.counters.decimated, 900u);
  EXPECT_EQ(summary.counters.written, 101u);
  const TelemetryLog log = read_telemetry_csv(options.path);
  ASSERT_EQ(log.size(), 101u);
  for (std::size_t row = 0; row < log.size(); ++row) {
    expect_row_is_tick(log, row, 10 * row);
  }
}

// A tiny ring and a sleeping writer: the ring fills, further pushes fail and are counted; what
// was accepted is still written at stop.
TEST(LogWriter, OverflowIsCountedNeverSilent) {
  LogWriterOptions options;
  options.path = temp_path("overflow.csv");
  options.ring_capacity_records = 4;
  options.poll_period_s = 1.0;
  LogWriter writer(options, 2);
  writer.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the writer is asleep now
  FakeTick tick;
  int refused = 0;
  for (std::uint64_t k = 0; k < 10; ++k) {
    tick.set(k);
    refused += tick.push(writer) ? 0 : 1;
  }
  const LogSummary summary = writer.stop();
  EXPECT_GT(summary.counters.dropped, 0u);
  EXPECT_EQ(summary.counters.dropped, static_cast<std::uint64_t>(refused));
  EXPECT_EQ(summary.counters.queued + summary.counters.dropped, 10u);
  EXPECT_EQ(summary.counters.written, summary.counters.queued);
  const TelemetryLog log = read_telemetry_csv(options.path);
  EXPECT_EQ(log.size(), summary.counters.written);
  for (std::size_t row = 0; row < log.size(); ++row) {
    expect_row_is_tick(log, row, row);  // the accepted ones are the first ones, in order
  }
}

TEST(LogWriter, PushBeforeStartOrAfterStopIsADrop) {
  LogWriterOptions options;
  options.path = temp_path("lifecycle.csv");
  LogWriter writer(options, 2);
  FakeTick tick;
  EXPECT_FALSE(tick.push(writer));
  writer.start();
  EXPECT_TRUE(writer.running());
  EXPECT_TRUE(tick.push(writer));
  const LogSummary first = writer.stop();
  EXPECT_FALSE(writer.running());
  EXPECT_FALSE(tick.push(writer));
  const LogSummary second = writer.stop();  // idempotent
  EXPECT_EQ(first.counters.written, 1u);
  EXPECT_EQ(second.counters.written, 1u);
  EXPECT_EQ(writer.counters().dropped, 2u);
  EXPECT_THROW(writer.start(), TelemetryError);
}

TEST(LogWriter, WrongSizesAreRefused) {
  LogWriterOptions options;
  options.path = temp_path("sizes.csv");
  LogWriter writer(options, 2);
  writer.start();
  const Eigen::VectorXd two = Eigen::VectorXd::Zero(2), three = Eigen::VectorXd::Zero(3);
  EXPECT_FALSE(writer.push(0.0, two, two, two, two, two, three, 3));
  EXPECT_FALSE(writer.push(0.0, two, two, two, two, two, two, kRowStateNames.size()));
  const std::vector<double> short_record(13);
  EXPECT_FALSE(writer.push_record(short_record));
  const std::vector<double> record(14, 1.0);
  EXPECT_TRUE(writer.push_record(record));
  const LogSummary summary = writer.stop();
  EXPECT_EQ(summary.counters.dropped, 3u);
  EXPECT_EQ(summary.counters.written, 1u);
}

TEST(LogWriter, InvalidOptionsAndPathsAreRefusedAtSetUp) {
  LogWriterOptions options;
  EXPECT_THROW(LogWriter(options, 2), TelemetryError);  // no path
  options.path = temp_path("x.csv");
  options.decimation = 0;
  EXPECT_THROW(LogWriter(options, 2), TelemetryError);
  options.decimation = 1;
  options.ring_capacity_records = 1000;
  EXPECT_THROW(LogWriter(options, 2), rt::RtError);
  options.ring_capacity_records = 1024;
  options.poll_period_s = 0.0;
  EXPECT_THROW(LogWriter(options, 2), TelemetryError);
  options.poll_period_s = 0.01;
  EXPECT_THROW(LogWriter(options, 0), TelemetryError);

  options.path = temp_path("missing-dir/run.csv");
  LogWriter writer(options, 2);
  EXPECT_THAT([&] { writer.start(); },
              ::testing::ThrowsMessage<TelemetryError>(HasSubstr(options.path)))
      << "started on " << options.path;
}

// Disk full while running (here: a file-size limit): the loop keeps pushing, the summary carries
// the error and the count of records that could not be written.
TEST(LogWriter, IoErrorWhileRunningIsReportedAtStop) {
  test::FileSizeLimit limit(8192);
  ASSERT_TRUE(limit.active());
  LogWriterOptions options;
  options.path = temp_path("full.csv");
  options.file_buffer_bytes = 1024;
  options.ring_capacity_records = 4096;
  LogSummary summary;
  {
    LogWriter writer(options, 2);
    writer.start();
    FakeTick tick;
    for (std::uint64_t k = 0; k < 2000; ++k) {
      tick.set(k);
      tick.push(writer);
    }
    summary = writer.stop();
  }
  limit.restore();
  EXPECT_FALSE(summary.ok);
  EXPECT_EQ(summary.error, options.path + ": write: File too large");
  EXPECT_GT(summary.counters.write_failed, 0u);
  EXPECT_EQ(summary.counters.written + summary.counters.write_failed, summary.counters.queued);
  // `written` is what is in the file: the rows the failed write carried are not counted there.
  EXPECT_EQ(summary.counters.written, complete_lines(read_text(options.path)) - 1);
  EXPECT_EQ(summary.counters.lost, summary.counters.write_failed + summary.counters.dropped);
}

// spdlog lines, captured from any thread.
class LineSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  std::vector<std::string> lines() {
    std::lock_guard lock(mutex_);
    return lines_;
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& message) override {
    lines_.emplace_back(message.payload.data(), message.payload.size());
  }
  void flush_() override {}

 private:
  std::vector<std::string> lines_;
};

class CapturedLog {
 public:
  CapturedLog() : previous_(spdlog::default_logger()), sink_(std::make_shared<LineSink>()) {
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink_));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::vector<std::string> lines() { return sink_->lines(); }

 private:
  std::shared_ptr<spdlog::logger> previous_;
  std::shared_ptr<LineSink> sink_;
};

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0;
}

// Polls `condition` for up to 5 s.
template <class Condition>
bool eventually(Condition condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// The disk fills while the daemon runs (a file-size limit here; a real tmpfs below): the loss
// shows in counters() while the writer still runs (status reads them), with the error, and the
// writer thread logs it at once, then at most one summary per loss_report_period_s.
TEST(LogWriter, WriteLossIsCountedLiveAndLoggedRateLimited) {
  CapturedLog log;
  test::FileSizeLimit limit(8192);
  ASSERT_TRUE(limit.active());
  LogWriterOptions options;
  options.path = temp_path("full-live.csv");
  options.file_buffer_bytes = 1024;
  options.poll_period_s = 0.005;
  options.loss_report_period_s = 0.25;
  LogWriter writer(options, 2);
  writer.start();
  FakeTick tick;
  std::uint64_t k = 0;
  auto push_some = [&](int n) {
    for (int i = 0; i < n; ++i, ++k) {
      tick.set(k);
      tick.push(writer);
    }
  };
  push_some(200);  // ~50 kB of rows: beyond the limit
  EXPECT_TRUE(eventually([&] { return writer.counters().lost > 0; }));
  EXPECT_EQ(writer.error(), options.path + ": write: File too large");
  const LogWriterCounters live = writer.counters();
  EXPECT_EQ(live.lost, live.write_failed + live.dropped);
  EXPECT_TRUE(eventually([&] { return !log.lines().empty(); }));
  ASSERT_EQ(log.lines().size(), 1u) << "the first loss is logged once, at once";
  EXPECT_TRUE(starts_with(log.lines()[0], "telemetry log " + options.path + ": records lost: "))
      << log.lines()[0];
  EXPECT_THAT(log.lines()[0],
              HasSubstr(" not written (" + options.path + ": write: File too large)"))
      << log.lines()[0];
  // 1.2 s of losses at 0.25 s between summaries: at most 5 more lines (fewer on a loaded machine).
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(1200)) {
    push_some(10);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const std::size_t while_running = log.lines().size();
  const LogSummary summary = writer.stop();
  limit.restore();
  EXPECT_GE(while_running, 2u);
  EXPECT_LE(while_running, 7u);  // unlimited, it would be one line per lost batch: hundreds
  const std::vector<std::string> lines = log.lines();
  for (std::size_t i = 1; i < lines.size(); ++i) {
    EXPECT_TRUE(starts_with(lines[i], "telemetry log " + options.path + ": "));
    EXPECT_THAT(lines[i], HasSubstr(" more records lost in the last "));
  }
  EXPECT_THAT(lines.back(), HasSubstr(std::to_string(summary.counters.lost) + " in all: "))
      << "stop() reports the rest: " << lines.back();
  EXPECT_EQ(summary.counters.lost, summary.counters.write_failed + summary.counters.dropped);
  EXPECT_EQ(summary.counters.written + summary.counters.write_failed, summary.counters.queued);
}

// A full ring is a loss too: counted by the producer and logged by the writer within its poll
// period, not only in the summary at stop.
TEST(LogWriter, RingFullLossIsLoggedWhileRunning) {
  CapturedLog log;
  LogWriterOptions options;
  options.path = temp_path("ring-full.csv");
  options.ring_capacity_records = 4;
  options.poll_period_s = 0.05;
  LogWriter writer(options, 2);
  writer.start();
  FakeTick tick;
  for (std::uint64_t k = 0; k < 100; ++k) {
    tick.set(k);
    tick.push(writer);
  }
  EXPECT_GT(writer.counters().dropped, 0u);
  EXPECT_EQ(writer.counters().lost, writer.counters().dropped);
  EXPECT_TRUE(eventually([&] { return !log.lines().empty(); }));
  ASSERT_FALSE(log.lines().empty());
  EXPECT_TRUE(starts_with(log.lines()[0], "telemetry log " + options.path + ": records lost: "))
      << log.lines()[0];
  EXPECT_THAT(log.lines()[0], HasSubstr(" dropped at the ring (full or not running)"))
      << log.lines()[0];
  writer.stop();
}

// The reader of a pipe exits: EPIPE (SIGPIPE ignored, as by the daemon) is counted loss, and the
// daemon does not crash.
TEST(LogWriter, APipeWhoseReaderExitsIsCountedLoss) {
  CapturedLog log;
  std::signal(SIGPIPE, SIG_IGN);
  int ends[2];
  ASSERT_EQ(::pipe(ends), 0);
  LogWriterOptions options;
  options.path = "/proc/self/fd/" + std::to_string(ends[1]);
  options.regular_file_only = false;
  options.file_buffer_bytes = 1024;
  options.poll_period_s = 0.005;
  LogWriter writer(options, 2);
  writer.start();
  ::close(ends[1]);
  ::close(ends[0]);  // the reader exits
  FakeTick tick;
  for (std::uint64_t k = 0; k < 500; ++k) {
    tick.set(k);
    tick.push(writer);
  }
  EXPECT_TRUE(eventually([&] { return writer.counters().write_failed > 0; }));
  EXPECT_EQ(writer.error(), options.path + ": write: Broken pipe");
  const LogSummary summary = writer.stop();
  EXPECT_FALSE(summary.ok);
  EXPECT_EQ(summary.counters.written, 0u);
  EXPECT_EQ(summary.counters.write_failed, summary.counters.queued);
  EXPECT_EQ(summary.counters.lost, 500u);
  ASSERT_FALSE(log.lines().empty());
  EXPECT_THAT(log.lines()[0], HasSubstr("write: Broken pipe"));
}

// ENOSPC for real, as root: a 64 KiB tmpfs mounted in a private mount namespace of a child
// process (gone with it). The child reports the figures on a pipe.
TEST(LogWriter, AFullTmpfsIsCountedLossAndTheLogReadsBack) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a tmpfs needs root";
  int ends[2];
  ASSERT_EQ(::pipe(ends), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ends[0]);
    std::string report;
    int status = 0;
    char dir[] = "/tmp/ctracc-tmpfs-XXXXXX";
    if (::unshare(CLONE_NEWNS) != 0 ||
        ::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
        ::mkdtemp(dir) == nullptr || ::mount("tmpfs", dir, "tmpfs", 0, "size=64k") != 0) {
      report = std::string("skip: ") + std::strerror(errno);
      status = 3;
    } else {
      try {
        LogWriterOptions options;
        options.path = std::string(dir) + "/log.csv";
        options.ring_capacity_records = 1 << 15;
        LogWriter writer(options, 2);
        writer.start();
        FakeTick tick;
        for (std::uint64_t k = 0; k < 5000; ++k) {
          tick.set(k);
          tick.push(writer);
        }
        const LogSummary s = writer.stop();
        const std::string text = read_text(options.path);
        const TelemetryLog back = read_telemetry_csv(options.path);
        report = std::to_string(s.counters.queued) + " " + std::to_string(s.counters.written) +
                 " " + std::to_string(s.counters.write_failed) + " " +
                 std::to_string(s.counters.lost) + " " + std::to_string(back.size()) + " " +
                 std::to_string(complete_lines(text)) + " " +
                 std::to_string(back.warnings().size()) + " " + std::to_string(text.size()) + "\n" +
                 s.error + "\n" + (back.warnings().empty() ? "" : back.warnings()[0]);
      } catch (const std::exception& e) {
        report = std::string("error: ") + e.what();
        status = 1;
      }
      ::umount2(dir, MNT_DETACH);
      ::rmdir(dir);
    }
    [[maybe_unused]] const ssize_t n = ::write(ends[1], report.data(), report.size());
    ::_exit(status);
  }
  ::close(ends[1]);
  std::string report;
  char chunk[4096];
  for (ssize_t n; (n = ::read(ends[0], chunk, sizeof chunk)) > 0;) report.append(chunk, n);
  ::close(ends[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 3) GTEST_SKIP() << report;
  ASSERT_EQ(WEXITSTATUS(status), 0) << report;
  std::istringstream in(report);
  std::uint64_t queued = 0, written = 0, failed = 0, lost = 0, rows = 0, lines = 0, warnings = 0,
                bytes = 0;
  in >> queued >> written >> failed >> lost >> rows >> lines >> warnings >> bytes;
  std::string error, warning;
  std::getline(in, error);
  std::getline(in, error);
  std::getline(in, warning);
  EXPECT_EQ(queued, 5000u);
  EXPECT_GT(written, 100u) << report;
  EXPECT_GT(failed, 0u);
  EXPECT_EQ(written + failed, queued);
  EXPECT_EQ(lost, failed);
  EXPECT_EQ(rows, written) << "the reader reads exactly the rows counted written";
  EXPECT_EQ(lines, written + 1);
  EXPECT_THAT(error, HasSubstr("/log.csv: write: No space left on device"));
  EXPECT_EQ(bytes, 64u * 1024u) << "the disk is full to the last byte";
  // The write that filled the disk cut a row: the reader leaves it out and says so.
  EXPECT_EQ(warnings, 1u);
  EXPECT_THAT(warning, HasSubstr(": the last row is cut short"));
}

// Logs of previous runs are kept (PATH.1 newest ... PATH.keep oldest); a log with no data row
// (a start that failed) is overwritten, not kept; keep_previous 0 truncates as before.
TEST(LogWriter, PreviousLogsAreKept) {
  const std::string path = temp_path("kept/run.csv");
  std::filesystem::remove_all(temp_path("kept"));
  std::filesystem::create_directories(temp_path("kept"));
  auto run = [&](std::uint64_t first_tick, std::size_t keep) {
    LogWriterOptions options;
    options.path = path;
    options.keep_previous = keep;
    LogWriter writer(options, 2);
    writer.start();
    FakeTick tick;
    tick.set(first_tick);
    tick.push(writer);
    writer.stop();
  };
  // A start that logs nothing (header only), as a start that failed leaves it.
  auto header_only_run = [&] {
    LogWriterOptions options;
    options.path = path;
    options.keep_previous = 2;
    LogWriter writer(options, 2);
    writer.start();
    writer.stop();
  };
  auto first_tick_of = [](const std::string& file) -> long {
    const TelemetryLog log = read_telemetry_csv(file);
    return log.empty() ? -1 : static_cast<long>(std::lround(log.time_s(0) * 1e3));
  };
  run(1, 2);
  EXPECT_FALSE(std::filesystem::exists(path + ".1"));
  run(2, 2);
  EXPECT_EQ(first_tick_of(path), 2);
  EXPECT_EQ(first_tick_of(path + ".1"), 1);
  run(3, 2);
  EXPECT_EQ(first_tick_of(path), 3);
  EXPECT_EQ(first_tick_of(path + ".1"), 2);
  EXPECT_EQ(first_tick_of(path + ".2"), 1);
  run(4, 2);
  EXPECT_EQ(first_tick_of(path), 4);
  EXPECT_EQ(first_tick_of(path + ".1"), 3);
  EXPECT_EQ(first_tick_of(path + ".2"), 2);
  EXPECT_FALSE(std::filesystem::exists(path + ".3"));
  // A start that logged nothing (header only) does not push the last real log out.
  header_only_run();
  EXPECT_EQ(first_tick_of(path), -1);
  EXPECT_EQ(first_tick_of(path + ".1"), 4);
  header_only_run();
  EXPECT_EQ(first_tick_of(path + ".1"), 4);
  EXPECT_EQ(first_tick_of(path + ".2"), 3);
  // 0: truncated, nothing moved.
  run(5, 2);
  run(6, 0);
  EXPECT_EQ(first_tick_of(path), 6);
  EXPECT_EQ(first_tick_of(path + ".1"), 4);
  EXPECT_EQ(LogWriterOptions{}.keep_previous, 5u);
}

TEST(LogWriter, AFifoOrLinkAtThePathIsRefusedAtOnce) {
  const std::string fifo = temp_path("writer.fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::size_t keep : {std::size_t{0}, std::size_t{5}}) {
    LogWriterOptions options;
    options.path = fifo;
    options.keep_previous = keep;
    LogWriter writer(options, 2);
    EXPECT_EQ(testing::error_of_call_on_fifo([&] { writer.start(); }, fifo, O_RDONLY),
              fifo + ": is a FIFO, not a regular file")
        << "keep_previous " << keep;
    EXPECT_FALSE(writer.running());
  }
  LogWriterOptions options;
  options.path = temp_path("x.csv");
  options.keep_previous = kMaxKeepPrevious + 1;
  EXPECT_THROW(LogWriter(options, 2), TelemetryError);
  options.keep_previous = 1;
  options.loss_report_period_s = std::nan("");
  EXPECT_THROW(LogWriter(options, 2), TelemetryError);
}

}  // namespace
}  // namespace ctracc::telemetry
