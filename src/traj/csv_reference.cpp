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

CsvReference::CsvReference(std::optional<CubicSpline> spline, std::optional<QuinticHermite> hermite,
                           Eigen::VectorXd first, Eigen::VectorXd last, bool loop)
    : spline_(std::move(spline)),
      hermite_(std::move(hermite)),
      t_begin_(spline_ ? spline_->t_begin() : hermite_->t_begin()),
      t_end_(spline_ ? spline_->t_end() : hermite_->t_end()),
      first_(std::move(first)),
      last_(std::move(last)),
      loop_(loop) {}

void CsvReference::evaluate(double t, Eigen::Ref<Eigen::VectorXd> qd,
                            Eigen::Ref<Eigen::VectorXd> dqd,
                            Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  if (hermite_) {
    hermite_->evaluate(t, qd, dqd, ddqd);
  } else {
    spline_->evaluate(t, qd, dqd, ddqd);
  }
}

CsvReference CsvReference::load(std::istream& in, const std::string& source,
                                const Options& options) {
  std::vector<double> times;
  std::vector<double> positions;  // row-major: q, or q, dq, ddq (with derivatives)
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
    // With the joint count known: t, q, dq, ddq rows (1 + 3n fields) carry derivatives.
    const std::size_t n = options.expected_dof;
    const bool derivatives = n > 0 && columns == 1 + 3 * n;
    if (fields.size() != columns) {
      fail(source, line_number,
           std::to_string(fields.size()) + " fields, expected " + std::to_string(columns) +
               (derivatives ? " (t, then " + std::to_string(n) +
                                  " joint positions, velocities and accelerations)"
                            : " (t and " + std::to_string(columns - 1) + " joint positions)"));
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::optional<double> value = parse_number(fields[i]);
      if (!value || !std::isfinite(*value)) {
        const char* what = !derivatives || i <= n ? "position"
                           : i <= 2 * n           ? "velocity"
                                                  : "acceleration";
        const std::size_t joint = derivatives && i > 0 ? (i - 1) % n + 1 : i;
        fail(source, line_number,
             (i == 0 ? std::string("time")
                     : std::string(what) + " of joint " + std::to_string(joint)) +
                 " '" + std::string(fields[i]) + "' is not a finite number");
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
  const bool derivatives = options.expected_dof > 0 && columns == 1 + 3 * options.expected_dof;
  const std::size_t dof = derivatives ? options.expected_dof : columns - 1;
  if (options.expected_dof != 0 && dof != options.expected_dof) {
    fail(source, first_data_line,
         std::to_string(dof) + " joint position column(s), the robot has " +
             std::to_string(options.expected_dof) + " joints (or " +
             std::to_string(3 * options.expected_dof) +
             " columns of positions, velocities and accelerations)");
  }
  const auto rows = static_cast<Eigen::Index>(times.size());
  const auto n = static_cast<Eigen::Index>(dof);
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
      table(positions.data(), rows, derivatives ? 3 * n : n);
  Eigen::MatrixXd values = table.leftCols(n);
  Eigen::MatrixXd velocities, accelerations;
  if (derivatives) {
    velocities = table.middleCols(n, n);
    accelerations = table.rightCols(n);
  }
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
    if (derivatives) {
      for (Eigen::Index j = 0; j < n; ++j) {
        if (!(std::abs(velocities(rows - 1, j) - velocities(0, j)) <= kLoopClosureRad) ||
            !(std::abs(accelerations(rows - 1, j) - accelerations(0, j)) <= kLoopClosureRad)) {
          fail(source, previous_line,
               "a looped trajectory must end where it starts: the velocity and acceleration of "
               "joint " +
                   std::to_string(j + 1) + " on this last row differ from the first's (line " +
                   std::to_string(first_data_line) + ")");
        }
      }
      velocities.row(rows - 1) = velocities.row(0);
      accelerations.row(rows - 1) = accelerations.row(0);
    }
  } else if (derivatives) {
    // The reference holds the last row after the end: it must be at rest there.
    for (Eigen::Index j = 0; j < n; ++j) {
      if (velocities(rows - 1, j) != 0.0 || accelerations(rows - 1, j) != 0.0) {
        fail(source, previous_line,
             "the last row must be at rest (velocity and acceleration 0; joint " +
                 std::to_string(j + 1) +
                 " is not): the reference holds it after the end (or play it with --loop)");
      }
    }
  }
  Eigen::VectorXd first = values.row(0).transpose();
  Eigen::VectorXd last = values.row(rows - 1).transpose();
  const SplineEnd end = options.loop ? SplineEnd::kPeriodic : options.end_condition;
  try {
    if (derivatives) {
      return CsvReference(std::nullopt,
                          QuinticHermite(std::move(times), std::move(values), std::move(velocities),
                                         std::move(accelerations)),
                          std::move(first), std::move(last), options.loop);
    }
    return CsvReference(CubicSpline(std::move(times), values, end), std::nullopt, std::move(first),
                        std::move(last), options.loop);
  } catch (const TrajectoryError& e) {
    throw TrajectoryError(source + ": " + e.what());
  }
}

double CsvReference::duration_s() const noexcept {
  return loop_ ? std::numeric_limits<double>::infinity() : t_end_ - t_begin_;
}

std::optional<double> CsvReference::period_s() const noexcept {
  if (!loop_) return std::nullopt;
  return t_end_ - t_begin_;
}

void CsvReference::sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd,
                          Eigen::Ref<Eigen::VectorXd> dqd,
                          Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  if (loop_ && t_s >= 0.0 && std::isfinite(t_s)) {
    // One period of the periodic curve, whatever the number of periods behind.
    const double span = t_end_ - t_begin_;
    evaluate(t_begin_ + std::fmod(t_s, span), qd, dqd, ddqd);
    return;
  }
  if (!(t_s >= 0.0 && t_s <= duration_s())) {
    qd = t_s < 0.0 ? first_ : last_;  // hold at rest beyond the ends
    dqd.setZero();
    ddqd.setZero();
    return;
  }
  evaluate(std::min(t_begin_ + t_s, t_end_), qd, dqd, ddqd);
}

}  // namespace ctracc::traj
