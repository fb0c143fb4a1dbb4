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

// What a header holds besides the record's columns.
struct HeaderShape {
  std::size_t dof = 0;
  bool has_state = true;          // false: a log written before the state column existed
  std::size_t extra_columns = 0;  // tau_req<J> of a post-mortem dump (ctraccctl dump)
};

HeaderShape parse_header(const std::string& source, std::size_t line_number,
                         std::string_view line) {
  const std::vector<std::string_view> names = split_csv_line(line);
  const std::string expectation =
      " (the header is t, then qd<J>,q<J>,dqd<J>,dq<J>,tau<J>,rho<J> for J = 1..n, then state; a "
      "post-mortem dump adds tau_req<J> for J = 1..n)";
  if (names.front() != "t") {
    fail(source, line_number,
         "column 1 is '" + std::string(names.front()) + "', expected 't'" + expectation);
  }
  const std::size_t per_joint = TickRecordLayout::kQuantitiesPerJoint;
  HeaderShape shape;
  // The joints are the rho<J> columns before the first non-joint column (state, or the end).
  std::size_t joint_columns = 0;
  while (1 + joint_columns < names.size() &&
         names[1 + joint_columns] != TickRecordLayout::kStateColumn) {
    ++joint_columns;
  }
  shape.has_state = 1 + joint_columns < names.size();
  if (joint_columns < per_joint || joint_columns % per_joint != 0) {
    fail(source, line_number,
         std::to_string(names.size()) + " columns, expected 2 + 6 n" + expectation);
  }
  shape.dof = joint_columns / per_joint;
  shape.extra_columns = names.size() - 1 - joint_columns - (shape.has_state ? 1 : 0);
  std::vector<std::string> expected = TickRecordLayout(shape.dof).column_names();
  if (!shape.has_state) expected.pop_back();
  if (shape.extra_columns > 0) {
    for (std::size_t j = 1; j <= shape.dof; ++j) expected.push_back("tau_req" + std::to_string(j));
  }
  if (names.size() != expected.size()) {
    fail(source, line_number,
         std::to_string(names.size()) + " columns, expected " + std::to_string(expected.size()) +
             " for " + std::to_string(shape.dof) + " joints" + expectation);
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] != expected[i]) {
      fail(source, line_number,
           "column " + std::to_string(i + 1) + " is '" + std::string(names[i]) + "', expected '" +
               expected[i] + "'" + expectation);
    }
  }
  return shape;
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
  char buffer_[1 << 16]{};  // filled by read(2) before the get area points into it
};

}  // namespace

TelemetryLog parse_telemetry_csv(std::istream& in, const std::string& source) {
  std::string line;
  std::size_t line_number = 0;
  std::optional<TelemetryLog> log;
  HeaderShape shape;
  std::vector<std::string> names;  // of the file's columns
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
      shape = parse_header(source, line_number, text);
      log.emplace(shape.dof, source);
      const std::vector<std::string_view> header = split_csv_line(text);
      names.assign(header.begin(), header.end());
      record.resize(log->layout().width());
      if (!shape.has_state) {
        // Every row is taken as tracking, so that such a log reports as it did.
        record[log->layout().state_index()] = static_cast<double>(kTrackingRowState);
        log->add_warning(source + ":" + std::to_string(line_number) +
                         ": no state column (a log written before the state was logged): "
                         "every row counts as tracking");
      }
      continue;
    }
    const std::vector<std::string_view> fields = split_csv_line(text);
    if (fields.size() != names.size()) {
      fail(source, line_number,
           std::to_string(fields.size()) + " fields, expected " + std::to_string(names.size()) +
               " as in the header");
    }
    const std::size_t state_field = shape.has_state ? log->layout().state_index() : names.size();
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i == state_field) {
        const std::optional<std::size_t> state = parse_row_state(fields[i]);
        if (!state) {
          fail(source, line_number,
               "field " + std::to_string(i + 1) + " (state): '" + std::string(fields[i]) +
                   "' is not a state (" + row_state_list() + ")");
        }
        record[i] = static_cast<double>(*state);
        continue;
      }
      const std::optional<double> value = parse_number(fields[i]);
      if (!value) {
        fail(source, line_number,
             "field " + std::to_string(i + 1) + " (" + names[i] + "): '" + std::string(fields[i]) +
                 "' is not a number");
      }
      // The post-mortem's tau_req columns are checked but not kept: no metric uses them.
      if (i < record.size()) record[i] = *value;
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
