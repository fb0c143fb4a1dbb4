#include "ctracc/traj/csv_reference.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "ctracc/common/csv_fields.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {

namespace {

using common::split_csv_line;
using common::trim_csv_field;

std::optional<double> parse_number(std::string_view text) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') {
    ++begin;
  }
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (begin == end || ec != std::errc{} || ptr != end) {
    return std::nullopt;
  }
  return value;
}

[[noreturn]] void fail(const std::string& source, std::size_t line, const std::string& what) {
  throw TrajectoryError(source + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

CsvReference::CsvReference(const Options& options)
    : CsvReference([&]() -> CsvReference {
        std::ifstream in(options.path);
        if (!in) {
          throw TrajectoryError(options.path + ": cannot open the trajectory file: " +
                                std::generic_category().message(errno));
        }
        return load(in, options.path, options);
      }()) {}

CsvReference::CsvReference(std::istream& in, const std::string& source, const Options& options)
    : CsvReference(load(in, source, options)) {}

CsvReference::CsvReference(CubicSpline spline, Eigen::VectorXd first, Eigen::VectorXd last,
                           bool loop)
    : spline_(std::move(spline)), first_(std::move(first)), last_(std::move(last)), loop_(loop) {}

CsvReference CsvReference::load(std::istream& in, const std::string& source,
                                const Options& options) {
  std::vector<double> times;
  std::vector<double> positions;  // row-major
  std::size_t columns = 0;
  std::size_t first_data_line = 0;
  std::size_t previous_line = 0;
  bool seen_first_line = false;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view text = trim_csv_field(line);
    if (text.empty() || text.front() == '#') {
      continue;
    }
    const std::vector<std::string_view> fields = split_csv_line(text);
    if (!seen_first_line) {
      seen_first_line = true;
      if (!parse_number(fields.front())) {
        if (fields.size() < 2) {
          fail(source, line_number,
               "header has " + std::to_string(fields.size()) +
                   " column, expected t and one position per joint");
        }
        columns = fields.size();  // a header: it fixes the column count
        continue;
      }
    }
    if (columns == 0) {
      columns = fields.size();
      if (columns < 2) {
        fail(source, line_number, "1 field, expected t and one position per joint");
      }
    }
    if (fields.size() != columns) {
      fail(source, line_number,
           std::to_string(fields.size()) + " fields, expected " + std::to_string(columns) +
               " (t and " + std::to_string(columns - 1) + " joint positions)");
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::optional<double> value = parse_number(fields[i]);
      if (!value || !std::isfinite(*value)) {
        fail(source, line_number,
             (i == 0 ? std::string("time") : "position of joint " + std::to_string(i)) + " '" +
                 std::string(fields[i]) + "' is not a finite number");
      }
      if (i == 0) {
        if (!times.empty() && !(*value > times.back())) {
          std::ostringstream msg;
          msg.precision(17);
          msg << "t = " << *value << " is not after t = " << times.back() << " on line "
              << previous_line << " (time must increase strictly)";
          fail(source, line_number, msg.str());
        }
        times.push_back(*value);
      } else {
        positions.push_back(*value);
      }
    }
    if (first_data_line == 0) {
      first_data_line = line_number;
    }
    previous_line = line_number;
  }
  if (in.bad()) {
    throw TrajectoryError(source + ": read error");
  }
  if (times.size() < 2) {
    throw TrajectoryError(source + ": " + std::to_string(times.size()) +
                          " data row(s), a trajectory needs at least 2");
  }
  const std::size_t dof = columns - 1;
  if (options.expected_dof != 0 && dof != options.expected_dof) {
    fail(source, first_data_line,
         std::to_string(dof) + " joint position column(s), the robot has " +
             std::to_string(options.expected_dof) + " joints");
  }
  const auto rows = static_cast<Eigen::Index>(times.size());
  Eigen::MatrixXd values =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          positions.data(), rows, static_cast<Eigen::Index>(dof));
  if (options.loop) {
    if (rows < 3) {
      throw TrajectoryError(source + ": " + std::to_string(rows) +
                            " data rows, a looped trajectory needs at least 3");
    }
    for (Eigen::Index j = 0; j < values.cols(); ++j) {
      if (!(std::abs(values(rows - 1, j) - values(0, j)) <= kLoopClosureRad)) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "a looped trajectory must end where it starts: joint " << j + 1 << " is "
            << values(rows - 1, j) << " on this last row and " << values(0, j)
            << " on the first (line " << first_data_line << ")";
        fail(source, previous_line, msg.str());
      }
    }
    values.row(rows - 1) = values.row(0);  // exactly closed for the periodic spline
  }
  Eigen::VectorXd first = values.row(0).transpose();
  Eigen::VectorXd last = values.row(rows - 1).transpose();
  const SplineEnd end = options.loop ? SplineEnd::kPeriodic : options.end_condition;
  try {
    return CsvReference(CubicSpline(std::move(times), values, end), std::move(first),
                        std::move(last), options.loop);
  } catch (const TrajectoryError& e) {
    throw TrajectoryError(source + ": " + e.what());
  }
}

double CsvReference::duration_s() const noexcept {
  return loop_ ? std::numeric_limits<double>::infinity() : spline_.t_end() - spline_.t_begin();
}

std::optional<double> CsvReference::period_s() const noexcept {
  if (!loop_) return std::nullopt;
  return spline_.t_end() - spline_.t_begin();
}

void CsvReference::sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd,
                          Eigen::Ref<Eigen::VectorXd> dqd,
                          Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  if (loop_ && t_s >= 0.0 && std::isfinite(t_s)) {
    // One period of the periodic spline, whatever the number of periods behind.
    const double span = spline_.t_end() - spline_.t_begin();
    spline_.evaluate(spline_.t_begin() + std::fmod(t_s, span), qd, dqd, ddqd);
    return;
  }
  if (!(t_s >= 0.0 && t_s <= duration_s())) {
    qd = t_s < 0.0 ? first_ : last_;  // hold at rest beyond the ends
    dqd.setZero();
    ddqd.setZero();
    return;
  }
  spline_.evaluate(std::min(spline_.t_begin() + t_s, spline_.t_end()), qd, dqd, ddqd);
}

}  // namespace ctracc::traj
