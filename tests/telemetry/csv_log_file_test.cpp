#include "ctracc/telemetry/csv_log_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <vector>

#include "ctracc/telemetry/telemetry_csv_reader.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"
#include "file_size_limit.hpp"
#include "test_files.hpp"

namespace ctracc::telemetry {
namespace {

using ::testing::HasSubstr;

using testing::read_text;
using testing::temp_path;

TEST(FormatCsvRow, ShortestRoundTripForm) {
  const std::vector<double> record{0.0, 0.5, -1.0, 1e-300, 3.0, 0.1, 1.0 / 3.0};
  std::vector<char> out(max_row_chars(record.size()));
  const std::size_t n = format_csv_row(record, out);
  EXPECT_EQ(std::string(out.data(), n), "0,0.5,-1,1e-300,3,0.1,0.3333333333333333\n");
  std::vector<char> small(5);
  EXPECT_EQ(format_csv_row(record, small), 0u);
}

TEST(FormatCsvRow, TheStateColumnIsWrittenAsItsWordAndANonCodeAsANumber) {
  std::vector<char> out(max_row_chars(3));
  const std::vector<double> tracking{0.5, 1.25, 3.0};
  EXPECT_EQ(std::string(out.data(), format_csv_row(tracking, out, 2)), "0.5,1.25,tracking\n");
  const std::vector<double> teach{0.5, 9.0, 9.0};  // only the state column is a word
  EXPECT_EQ(std::string(out.data(), format_csv_row(teach, out, 2)), "0.5,9,teach\n");
  const std::vector<double> not_a_code{0.5, 1.25, 2.5};
  EXPECT_EQ(std::string(out.data(), format_csv_row(not_a_code, out, 2)), "0.5,1.25,2.5\n");
  std::vector<char> small(12);  // "0.5,1.25," fits, "tracking\n" does not
  EXPECT_EQ(format_csv_row(tracking, small, 2), 0u);
}

TEST(FormatCsvRow, WorstCaseFitsTheBound) {
  const std::vector<double> record(14, -2.2250738585072014e-308);
  std::vector<char> out(max_row_chars(record.size()));
  EXPECT_GT(format_csv_row(record, out), 0u);
}

TEST(CsvLogFile, WritesHeaderAndRowsByteForByte) {
  const std::string path = temp_path("bytes.csv");
  {
    CsvLogFile file(path, TickRecordLayout(1));
    EXPECT_TRUE(file.append(std::vector<double>{0, 0.5, 0.25, 1, -1, 2.5, 0, 2}));
    EXPECT_TRUE(file.append(std::vector<double>{0.001, 0.5, 0.25, 1, -1, 2.5, 0.125, 3}));
    EXPECT_FALSE(file.append(std::vector<double>{1, 2}));  // wrong size, refused
    EXPECT_EQ(file.rows(), 2u);
    EXPECT_TRUE(file.close());
  }
  EXPECT_EQ(read_text(path),
            "t,qd1,q1,dqd1,dq1,tau1,rho1,state\n"
            "0,0.5,0.25,1,-1,2.5,0,moving\n"
            "0.001,0.5,0.25,1,-1,2.5,0.125,tracking\n");
}

TEST(CsvLogFile, ValuesReadBackBitForBit) {
  const std::string path = temp_path("roundtrip.csv");
  const TickRecordLayout layout(3);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-1e3, 1e3);
  std::vector<std::vector<double>> rows;
  {
    CsvLogFileOptions options;
    options.buffer_bytes = 700;  // forces many write(2) calls across row boundaries
    options.fsync_on_close = true;
    CsvLogFile file(path, layout, options);
    for (int i = 0; i < 500; ++i) {
      std::vector<double> row(layout.width());
      row[0] = i * 1e-3;
      for (std::size_t k = 1; k < layout.state_index(); ++k) {
        row[k] = uniform(rng) * std::pow(10.0, static_cast<int>(k % 7) - 3);
      }
      row[layout.state_index()] = static_cast<double>(i % kRowStateNames.size());
      if (i == 3) {
        row[5] = std::numeric_limits<double>::quiet_NaN();  // a drive that reports no torque
        row[6] = -std::numeric_limits<double>::infinity();
      }
      rows.push_back(row);
      ASSERT_TRUE(file.append(row));
    }
    ASSERT_TRUE(file.close());
  }
  const TelemetryLog log = read_telemetry_csv(path);
  ASSERT_EQ(log.size(), rows.size());
  ASSERT_EQ(log.dof(), 3u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto row = log.row(i);
    for (std::size_t k = 0; k < row.size(); ++k) {
      // memcmp: bit-exact, and NaN equals NaN.
      EXPECT_EQ(std::memcmp(&row[k], &rows[i][k], sizeof(double)), 0)
          << "row " << i << " column " << k << ": " << row[k] << " vs " << rows[i][k];
    }
  }
}

TEST(CsvLogFile, UnopenablePathNamesTheFileAndTheReason) {
  const std::string path = temp_path("no-such-dir/run.csv");
  EXPECT_THAT([&] { CsvLogFile file(path, TickRecordLayout(2)); },
              ::testing::ThrowsMessage<TelemetryError>(
                  ::testing::AllOf(HasSubstr(path), HasSubstr("No such file or directory"))))
      << "opened " << path;
}

// /dev/full accepts open() and fails every write with ENOSPC: the header write already fails.
// It is a character device: taken only when asked for (regular_file_only = false).
TEST(CsvLogFile, WriteErrorIsReportedWithThePath) {
  CsvLogFileOptions options;
  options.regular_file_only = false;
  EXPECT_THAT([&] { CsvLogFile file("/dev/full", TickRecordLayout(2), options); },
              ::testing::ThrowsMessage<TelemetryError>(
                  ::testing::StrEq("/dev/full: write: No space left on device")))
      << "/dev/full accepted the header";
}

TEST(CsvLogFile, AnythingButARegularFileIsRefusedByItsKind) {
  auto error_of = [](const std::string& path) -> std::string {
    try {
      CsvLogFile file(path, TickRecordLayout(2));
    } catch (const TelemetryError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error_of("/dev/full"), "/dev/full: is a character device, not a regular file");
  EXPECT_EQ(error_of("/dev/null"), "/dev/null: is a character device, not a regular file");
  const std::string dir = temp_path("a-directory");
  std::filesystem::create_directories(dir);
  EXPECT_EQ(error_of(dir), dir + ": is a directory, not a regular file");
  // A symbolic link is not followed: a link planted in the log directory cannot make the daemon
  // truncate the file it points to.
  const std::string victim = temp_path("victim.txt");
  testing::write_text(victim, "precious\n");
  const std::string link = temp_path("link.csv");
  std::filesystem::remove(link);
  std::filesystem::create_symlink(victim, link);
  EXPECT_EQ(error_of(link),
            link + ": is a symbolic link, not a regular file (symbolic links are not followed)");
  EXPECT_EQ(read_text(victim), "precious\n");
}

// A FIFO with no reader used to block open(2) forever (the daemon hung at start-up); with a
// reader it is refused all the same: a log is a regular file.
TEST(CsvLogFile, AFifoIsRefusedAtOnceWithOrWithoutAReader) {
  std::signal(SIGPIPE, SIG_IGN);  // as the daemon does
  const std::string fifo = temp_path("log.fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto open_log = [&] { CsvLogFile file(fifo, TickRecordLayout(2)); };
  EXPECT_EQ(testing::error_of_call_on_fifo(open_log, fifo, O_RDONLY),
            fifo + ": is a FIFO, not a regular file");
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  EXPECT_EQ(testing::error_of_call_on_fifo(open_log, fifo, O_RDONLY),
            fifo + ": is a FIFO, not a regular file");
  ::close(reader);
}

// Asked to write to a pipe (regular_file_only = false), a reader that goes away is a write error
// (EPIPE, SIGPIPE ignored as by the daemon), kept like any other; the rows it cut off are counted.
TEST(CsvLogFile, APipeWhoseReaderExitsIsAWriteErrorNotACrash) {
  std::signal(SIGPIPE, SIG_IGN);
  int ends[2];
  ASSERT_EQ(::pipe(ends), 0);
  const std::string path = "/proc/self/fd/" + std::to_string(ends[1]);
  CsvLogFileOptions options;
  options.regular_file_only = false;
  options.buffer_bytes = 1024;
  CsvLogFile file(path, TickRecordLayout(2), options);
  ::close(ends[1]);  // the log holds its own descriptor of the pipe
  char header[256];
  EXPECT_GT(::read(ends[0], header, sizeof header), 0);
  ::close(ends[0]);  // the reader exits
  const std::vector<double> row(14, 0.5);
  bool refused = false;
  for (int i = 0; i < 1000 && !refused; ++i) refused = !file.append(row);
  EXPECT_TRUE(refused);
  EXPECT_FALSE(file.close());
  EXPECT_EQ(file.error_message(), path + ": write: Broken pipe");
  EXPECT_EQ(file.error_number(), EPIPE);
  EXPECT_EQ(file.rows_written(), 0u);
  EXPECT_EQ(file.rows_lost(), file.rows());
  EXPECT_GT(file.rows_lost(), 0u);
}

// A pipe whose reader stays but does not read: the write waits pipe_write_timeout_s, then the
// rows are lost with EAGAIN instead of the writer (and the daemon's stop) hanging.
TEST(CsvLogFile, APipeThatIsNotReadTimesOutInsteadOfBlocking) {
  int ends[2];
  ASSERT_EQ(::pipe(ends), 0);
  CsvLogFileOptions options;
  options.regular_file_only = false;
  options.pipe_write_timeout_s = 0.05;
  CsvLogFile file("/proc/self/fd/" + std::to_string(ends[1]), TickRecordLayout(2), options);
  const std::vector<double> row(14, 0.5);
  const auto start = std::chrono::steady_clock::now();
  bool refused = false;
  for (int i = 0; i < 100000 && !refused; ++i) refused = !file.append(row);  // > 64 KiB pipe
  EXPECT_TRUE(refused);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_EQ(file.error_number(), EAGAIN);
  file.close();
  ::close(ends[0]);
  ::close(ends[1]);
}

// A file-size limit makes write(2) fail with EFBIG part-way through the log (SIGXFSZ ignored, as
// the daemon would): append() reports it, the first error is kept, nothing crashes.
TEST(CsvLogFile, WriteErrorWhileLoggingIsKeptAndReported) {
  const std::string path = temp_path("too-large.csv");
  test::FileSizeLimit limit(4096);
  ASSERT_TRUE(limit.active());
  bool failed = false;
  std::string message;
  {
    CsvLogFileOptions options;
    options.buffer_bytes = 1024;
    CsvLogFile file(path, TickRecordLayout(2), options);
    const std::vector<double> row(14, 0.123456789);
    for (int i = 0; i < 1000 && !failed; ++i) {
      failed = !file.append(row);
    }
    EXPECT_FALSE(file.ok());
    EXPECT_FALSE(file.close());
    message = file.error_message();
    // Rows whose newline is in the file were written; the others, a cut one among them, lost.
    const std::string text = read_text(path);
    EXPECT_EQ(text.size(), 4096u);
    EXPECT_EQ(file.rows_written(), testing::complete_lines(text) - 1);  // less the header
    EXPECT_GT(file.rows_lost(), 0u);
    EXPECT_EQ(file.rows_written() + file.rows_lost(), file.rows());
  }
  limit.restore();
  EXPECT_TRUE(failed);
  EXPECT_EQ(message, path + ": write: File too large");
}

}  // namespace
}  // namespace ctracc::telemetry
