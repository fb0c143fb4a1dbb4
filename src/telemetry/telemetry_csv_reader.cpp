#include "ctracc/telemetry/telemetry_csv_reader.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <streambuf>
#include <string_view>
#include <system_error>
#include <vector>

#include "ctracc/common/csv_fields.hpp"
#include "ctracc/telemetry/regular_file.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {

namespace {

using common::split_csv_line;
using common::trim_csv_field;

std::optional<double> parse_number(std::string_view text) {
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (!text.empty() && *begin == '+') {
    ++begin;  // from_chars does not take a leading '+'
  }
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc{} || ptr != end || begin == end) {
    return std::nullopt;
  }
  return value;
}

[[noreturn]] void fail(const std::string& source, std::size_t line, const std::string& what) {
  throw TelemetryError(source + ":" + std::to_string(line) + ": " + what);
}

std::size_t parse_header(const std::string& source, std::size_t line_number,
                         std::string_view line) {
  const std::vector<std::string_view> names = split_csv_line(line);
  const std::string expectation =
      " (the header is t, then qd<J>,q<J>,dqd<J>,dq<J>,tau<J>,rho<J> for J = 1..n)";
  if (names.front() != "t") {
    fail(source, line_number,
         "column 1 is '" + std::string(names.front()) + "', expected 't'" + expectation);
  }
  const std::size_t per_joint = TickRecordLayout::kQuantitiesPerJoint;
  if (names.size() < 1 + per_joint || (names.size() - 1) % per_joint != 0) {
    fail(source, line_number,
         std::to_string(names.size()) + " columns, expected 1 + 6 n" + expectation);
  }
  const std::size_t dof = (names.size() - 1) / per_joint;
  const std::vector<std::string> expected = TickRecordLayout(dof).column_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] != expected[i]) {
      fail(source, line_number,
           "column " + std::to_string(i + 1) + " is '" + std::string(names[i]) + "', expected '" +
               expected[i] + "'" + expectation);
    }
  }
  return dof;
}

// A read-only stream buffer over a descriptor (the file was opened by open_file_safely, which
// std::ifstream cannot do); closes it.
class FdInputBuffer : public std::streambuf {
 public:
  explicit FdInputBuffer(int fd) : fd_(fd) {}
  ~FdInputBuffer() override { ::close(fd_); }
  FdInputBuffer(const FdInputBuffer&) = delete;
  FdInputBuffer& operator=(const FdInputBuffer&) = delete;
  int error_number() const noexcept { return error_number_; }

 protected:
  int_type underflow() override {
    for (;;) {
      const ssize_t n = ::read(fd_, buffer_, sizeof buffer_);
      if (n > 0) {
        setg(buffer_, buffer_, buffer_ + n);
        return traits_type::to_int_type(buffer_[0]);
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) error_number_ = errno;
      return traits_type::eof();
    }
  }

 private:
  int fd_;
  int error_number_ = 0;
  char buffer_[1 << 16];
};

}  // namespace

TelemetryLog parse_telemetry_csv(std::istream& in, const std::string& source) {
  std::string line;
  std::size_t line_number = 0;
  std::optional<TelemetryLog> log;
  std::vector<std::string> names;
  std::vector<double> record;
  double previous_t = 0.0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view text = trim_csv_field(line);
    if (text.empty()) {
      continue;  // blank lines (e.g. a trailing one) carry nothing
    }
    const bool cut_short = in.eof();  // getline stopped at the end, not at a newline
    if (cut_short && !log) {
      fail(source, line_number, "the header line is cut short (no newline at the end of the file)");
    }
    if (cut_short) {
      log->add_warning(source + ":" + std::to_string(line_number) +
                       ": the last row is cut short (no newline at the end of the file: the "
                       "writer was interrupted or its disk is full); left out");
      break;
    }
    if (!log) {
      log.emplace(parse_header(source, line_number, text), source);
      names = log->layout().column_names();
      record.resize(log->layout().width());
      continue;
    }
    const std::vector<std::string_view> fields = split_csv_line(text);
    if (fields.size() != record.size()) {
      fail(source, line_number,
           std::to_string(fields.size()) + " fields, expected " + std::to_string(record.size()) +
               " as in the header");
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::optional<double> value = parse_number(fields[i]);
      if (!value) {
        fail(source, line_number,
             "field " + std::to_string(i + 1) + " (" + names[i] + "): '" + std::string(fields[i]) +
                 "' is not a number");
      }
      record[i] = *value;
    }
    const double t = record[TickRecordLayout::kTimeIndex];
    if (!std::isfinite(t)) {
      fail(source, line_number, "t is not finite");
    }
    if (!log->empty() && !(t > previous_t)) {
      std::ostringstream msg;
      msg.precision(17);
      msg << "t = " << t << " is not after the previous row's t = " << previous_t
          << " (time must increase strictly)";
      fail(source, line_number, msg.str());
    }
    previous_t = t;
    log->append(record);
  }
  if (in.bad()) {
    throw TelemetryError(source + ": read error");
  }
  if (!log) {
    throw TelemetryError(source + ": empty, expected a header line starting with 't,qd1,q1'");
  }
  return std::move(*log);
}

TelemetryLog read_telemetry_csv(const std::string& path) {
  const SafeOpenResult opened = open_file_safely(path, O_RDONLY, 0, true);
  if (!opened.ok()) {
    throw TelemetryError(opened.message(path, "cannot open the telemetry log"));
  }
  FdInputBuffer buffer(opened.fd);
  std::istream in(&buffer);
  TelemetryLog log = parse_telemetry_csv(in, path);
  if (buffer.error_number() != 0) {
    throw TelemetryError(path +
                         ": read: " + std::generic_category().message(buffer.error_number()));
  }
  return log;
}

}  // namespace ctracc::telemetry
