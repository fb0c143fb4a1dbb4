#pragma once
// A trajectory from a CSV file of time and positions:
//
//   # comment lines and blank lines are ignored
//   t,q1,q2            <- optional header (a first line that does not start with a number)
//   0.0,0.10,-0.20
//   0.1,0.12,-0.21
//   ...
//
// Time in s, strictly increasing (checked, with the file and line in the error); positions in
// rad (m). Time is relative to the first row: sample(0) is the first row. Velocities and
// accelerations come from a C² cubic spline through the positions (cubic_spline.hpp; not-a-knot by
// default). Before the first row the reference holds the first position, after the last row the
// last position, both with zero velocity and acceleration (use SplineEnd::kClampedAtRest for a
// trajectory whose velocity is continuous into that hold). With `loop`, the file is one period:
// its last row repeats its first, the spline is periodic (C² across the wrap) and the reference
// repeats it for ever.
//
// With the robot's joint count n given (expected_dof), a file may also carry velocities and
// accelerations: rows of t, q1…qn, dq1…dqn, ddq1…ddqn (1 + 3n fields). The curve is then the
// piecewise quintic through every row's q, q̇ and q̈ (quintic_hermite.hpp) instead of a spline;
// a file that is not looped must end at rest (q̇ = q̈ = 0 on its last row), because the reference
// holds that row after the end.

#include <cstddef>
#include <istream>
#include <optional>
#include <string>

#include "ctracc/traj/cubic_spline.hpp"
#include "ctracc/traj/quintic_hermite.hpp"
#include "ctracc/traj/reference.hpp"

namespace ctracc::traj {

/// Options of CsvReference.
struct CsvReferenceOptions {
  std::string path;  ///< the CSV file
  SplineEnd end_condition = SplineEnd::kNotAKnot;
  std::size_t expected_dof = 0;  ///< joints the robot has; 0 = take from the file
  /// Repeat the file for ever: its last row's positions must equal its first's (within
  /// kLoopClosureRad); end_condition is then ignored (SplineEnd::kPeriodic).
  bool loop = false;
};

/// How far the last row of a looped file may be from its first, rad (m): a file written with
/// the same numbers at both ends, not a closure the spline would have to bridge.
inline constexpr double kLoopClosureRad = 1e-9;

/// Spline through the rows of a CSV file.
class CsvReference final : public Reference {
 public:
  using Options = CsvReferenceOptions;

  /// Loads options.path. Throws TrajectoryError naming the file (and line): cannot be opened,
  /// a field that is not a finite number, a row with a different number of fields, time not
  /// strictly increasing, fewer than 2 rows, a joint count other than expected_dof.
  explicit CsvReference(const Options& options);
  /// The same from a stream; `source` names it in error messages.
  CsvReference(std::istream& in, const std::string& source, const Options& options);

  std::size_t dof() const noexcept override { return static_cast<std::size_t>(first_.size()); }
  void sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
              Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept override;  // rt-safe
  /// Time of the last row minus time of the first; +inf when looped.
  double duration_s() const noexcept override;
  /// Looped: the file's span (t of the last row minus t of the first).
  std::optional<double> period_s() const noexcept override;
  bool looped() const noexcept { return loop_; }

  /// The file gave velocities and accelerations (the piecewise quintic through them).
  bool with_derivatives() const noexcept { return hermite_.has_value(); }
  /// Time of the first row in the file (the reference's t = 0), s.
  double file_start_time_s() const noexcept { return t_begin_; }

 private:
  CsvReference(std::optional<CubicSpline> spline, std::optional<QuinticHermite> hermite,
               Eigen::VectorXd first, Eigen::VectorXd last, bool loop);
  static CsvReference load(std::istream& in, const std::string& source, const Options& options);
  // rt-safe: the curve at file time t (within [t_begin_, t_end_]).
  void evaluate(double t, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
                Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept;

  std::optional<CubicSpline> spline_;      // positions only
  std::optional<QuinticHermite> hermite_;  // positions, velocities, accelerations
  double t_begin_ = 0.0, t_end_ = 0.0;
  Eigen::VectorXd first_;
  Eigen::VectorXd last_;
  bool loop_ = false;
};

}  // namespace ctracc::traj
