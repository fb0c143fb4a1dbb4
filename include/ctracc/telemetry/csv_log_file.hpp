#pragma once
// The CSV telemetry log on disk (columns: tick_record_layout.hpp). Synchronous and buffered; used
// by the writer thread of LogWriter and directly by offline tools (`ctracc sim --out`). Numbers
// are written in the shortest form that reads back to the same double (std::to_chars), so a log
// read by read_telemetry_csv() reproduces the recorded values bit for bit.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ctracc/telemetry/tick_record_layout.hpp"

namespace ctracc::telemetry {

/// Options of CsvLogFile.
struct CsvLogFileOptions {
  bool fsync_on_close = false;         ///< fsync(2) before close: the log survives a power loss
  std::size_t buffer_bytes = 1 << 16;  ///< write(2) granularity
  /// Refuse anything but a regular file ("PATH: is a FIFO, not a regular file"); a symbolic link
  /// at the path is never followed (regular_file.hpp). false also takes a FIFO, pipe or character
  /// device (`ctracc sim --out /dev/stdout | ...`), written without blocking on its reader.
  bool regular_file_only = true;
  /// Not a regular file: how long one write may wait for a reader that does not read, s; then the
  /// rows of that write are lost (EAGAIN), as with any other write error.
  double pipe_write_timeout_s = 1.0;
};

/// Formats one record (layout.width() doubles) as a CSV line with '\n' into `out`; returns the
/// number of chars written, 0 if `out` is too small (max_row_chars() always suffices). The value
/// at `state_index` (none by default) is a state code, written as its name (kRowStateNames).
std::size_t format_csv_row(std::span<const double> record, std::span<char> out,
                           std::size_t state_index = static_cast<std::size_t>(-1)) noexcept;

/// Upper bound of a formatted row of `width` values, newline included.
constexpr std::size_t max_row_chars(std::size_t width) noexcept {
  return width * 25 + 1;  // 24 chars for the longest shortest-form double, plus a separator
}

/// A CSV log file being written: header at open, then one line per appended record.
class CsvLogFile {
 public:
  using Options = CsvLogFileOptions;

  /// Creates or truncates `path` and writes the header. Throws TelemetryError naming the path and
  /// the OS's reason when the file cannot be opened or is not of an accepted kind; never blocks
  /// (a FIFO without a reader is refused at once).
  CsvLogFile(std::string path, const TickRecordLayout& layout, const Options& options = {});
  ~CsvLogFile();
  CsvLogFile(const CsvLogFile&) = delete;
  CsvLogFile& operator=(const CsvLogFile&) = delete;

  /// Appends one record (layout.width() doubles) to the buffer. False after an I/O error (the
  /// first one is kept for error_message(); the file is not written again, so a row cut by the
  /// error is the file's last) or for a record of the wrong size; nothing is thrown.
  bool append(std::span<const double> record) noexcept;
  /// Writes the buffered lines out. False on an I/O error.
  bool flush() noexcept;
  /// flush(), fsync if configured, close. Idempotent; false if anything failed.
  bool close() noexcept;

  const std::string& path() const noexcept { return path_; }
  /// Rows accepted by append().
  std::uint64_t rows() const noexcept { return rows_; }
  /// Rows handed to the kernel whole (write(2) returned all their bytes).
  std::uint64_t rows_written() const noexcept { return rows_written_; }
  /// Rows accepted by append() that an I/O error kept from the file, a row cut short included.
  /// rows() = rows_written() + rows_lost() + rows still buffered.
  std::uint64_t rows_lost() const noexcept { return rows_lost_; }
  /// The errno of the first I/O error, 0 while ok().
  int error_number() const noexcept { return error_number_; }
  bool ok() const noexcept { return error_number_ == 0; }
  /// "PATH: write: No space left on device"; empty while ok().
  std::string error_message() const;

 private:
  /// Writes `size` bytes; returns how many were written (all, or fewer after an error).
  std::size_t write_out(const char* data, std::size_t size) noexcept;
  void fail(const char* call, int error_number) noexcept;

  std::string path_;
  Options options_;
  std::size_t width_;
  std::size_t state_index_;  // the state column, written as a word
  int fd_ = -1;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool regular_ = true;  // a regular file (else writes poll for the reader)
  std::uint64_t rows_ = 0;
  std::uint64_t buffered_rows_ = 0;  // rows in buffer_
  std::uint64_t rows_written_ = 0;
  std::uint64_t rows_lost_ = 0;
  int error_number_ = 0;
  const char* failed_call_ = "";
};

}  // namespace ctracc::telemetry
