#include "ctracc/telemetry/csv_log_file.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <optional>
#include <string_view>
#include <system_error>
#include <utility>

#include "ctracc/telemetry/regular_file.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {

std::size_t format_csv_row(std::span<const double> record, std::span<char> out,
                           std::size_t state_index) noexcept {
  char* pos = out.data();
  char* const end = out.data() + out.size();
  for (std::size_t i = 0; i < record.size(); ++i) {
    if (i > 0) {
      if (pos == end) {
        return 0;
      }
      *pos++ = ',';
    }
    if (i == state_index) {
      if (const std::optional<std::string_view> name = row_state_name(record[i])) {
        if (static_cast<std::size_t>(end - pos) < name->size()) {
          return 0;
        }
        pos = std::copy(name->begin(), name->end(), pos);
        continue;
      }
      // Not a state code (a wiring error): the number, which the reader refuses by name.
    }
    const std::to_chars_result r = std::to_chars(pos, end, record[i]);
    if (r.ec != std::errc{}) {
      return 0;
    }
    pos = r.ptr;
  }
  if (pos == end) {
    return 0;
  }
  *pos++ = '\n';
  return static_cast<std::size_t>(pos - out.data());
}

CsvLogFile::CsvLogFile(std::string path, const TickRecordLayout& layout, const Options& options)
    : path_(std::move(path)),
      options_(options),
      width_(layout.width()),
      state_index_(layout.state_index()) {
  const std::size_t row = max_row_chars(width_);
  buffer_.resize(std::max(options.buffer_bytes, 2 * row));
  const SafeOpenResult opened =
      open_file_safely(path_, O_WRONLY | O_CREAT | O_TRUNC, 0644, options_.regular_file_only);
  if (!opened.ok()) {
    throw TelemetryError(opened.message(path_, "cannot open the telemetry log for writing"));
  }
  fd_ = opened.fd;
  regular_ = opened.regular;
  const std::string header = layout.csv_header() + "\n";
  if (write_out(header.data(), header.size()) != header.size()) {
    const std::string message = error_message();
    ::close(fd_);
    fd_ = -1;
    throw TelemetryError(message);
  }
}

CsvLogFile::~CsvLogFile() {
  close();
}

bool CsvLogFile::append(std::span<const double> record) noexcept {
  if (fd_ < 0 || !ok() || record.size() != width_) {
    return false;
  }
  if (buffer_.size() - used_ < max_row_chars(width_) && !flush()) {
    return false;
  }
  used_ += format_csv_row(record, std::span<char>(buffer_).subspan(used_), state_index_);
  ++rows_;
  ++buffered_rows_;
  return true;
}

bool CsvLogFile::flush() noexcept {
  if (fd_ < 0 || !ok()) {
    return false;
  }
  const std::size_t written = write_out(buffer_.data(), used_);
  // Rows whose newline reached the file are whole in it; the rest (one of them perhaps cut
  // short) are lost: after an error the file is not written again.
  const auto whole =
      static_cast<std::uint64_t>(std::count(buffer_.data(), buffer_.data() + written, '\n'));
  rows_written_ += whole;
  rows_lost_ += buffered_rows_ - whole;
  buffered_rows_ = 0;
  const bool complete = written == used_;
  used_ = 0;
  return complete;
}

bool CsvLogFile::close() noexcept {
  if (fd_ < 0) {
    return ok();
  }
  flush();
  if (options_.fsync_on_close && ok() && regular_ && ::fsync(fd_) != 0) {
    fail("fsync", errno);
  }
  if (::close(fd_) != 0 && ok()) {
    fail("close", errno);
  }
  fd_ = -1;
  return ok();
}

std::string CsvLogFile::error_message() const {
  if (ok()) {
    return {};
  }
  return path_ + ": " + failed_call_ + ": " + std::generic_category().message(error_number_);
}

std::size_t CsvLogFile::write_out(const char* data, std::size_t size) noexcept {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, data + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);  // a short write: the rest is retried
      continue;
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && !regular_) {
      // A pipe whose reader is slow: wait for room, but not forever (stop() joins the writer).
      pollfd p{fd_, POLLOUT, 0};
      const double wait_ms = std::clamp(options_.pipe_write_timeout_s * 1e3, 0.0, 3.6e6);
      const int ready = ::poll(&p, 1, static_cast<int>(wait_ms));
      if (ready > 0 && (p.revents & POLLOUT) != 0) {
        continue;
      }
      if (ready < 0 && errno == EINTR) {
        continue;
      }
      if (ready > 0) {
        continue;  // POLLERR/POLLHUP: the next write reports it (EPIPE)
      }
      fail("write", EAGAIN);
      return done;
    }
    // EPIPE (the reader of a pipe is gone; SIGPIPE is ignored by the daemon), ENOSPC, EIO,
    // EFBIG, or a write of 0 bytes, which would otherwise loop forever.
    fail("write", n < 0 ? errno : EIO);
    return done;
  }
  return done;
}

void CsvLogFile::fail(const char* call, int error_number) noexcept {
  if (error_number_ == 0) {
    error_number_ = error_number;
    failed_call_ = call;
  }
}

}  // namespace ctracc::telemetry
