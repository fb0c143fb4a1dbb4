#pragma once
// The telemetry record of one tick: the columns of the CSV log of `ctraccd` and `ctracc sim`
// (docs/CONFIG.md, telemetry.log_path: time, qd, q, q̇d, q̇, τ, ρ per joint, the state) and the
// record the loop pushes into the telemetry ring. For n joints a record is 2 + 6 n doubles, in this
// order:
//
//   index      column   quantity                                   unit
//   0          t        time                                       s
//   1 + 6 j    qd<J>    desired position of joint J = j + 1        rad (m for a prismatic joint)
//   2 + 6 j    q<J>     measured position                          rad (m)
//   3 + 6 j    dqd<J>   desired velocity                           rad/s (m/s)
//   4 + 6 j    dq<J>    measured velocity                          rad/s (m/s)
//   5 + 6 j    tau<J>   commanded torque (after the safety guard)  N·m (N)
//   6 + 6 j    rho<J>   robust bound ρ acting on joint J           rad/s² (the acceleration
//                       domain of Φf, eq. (9)); the paper's scalar ρ is repeated in every column
//   1 + 6 n    state    the daemon state the tick ran in           a code of kRowStateNames,
//   written
//                       (decided before the tick: the tick that    to the CSV as its name
//                       latches a fault still shows the state it latched in)
//
// so the CSV header for two joints is
//   t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state
// Joint numbers in the header are 1-based, as in the paper (qd1, qd2). The state lets a report
// count only the ticks that tracked a trajectory (not an approach, a stop or a fault reaction).

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ctracc::telemetry {

/// The words of the state column, indexed by code: the daemon's states (app::DaemonState, in the
/// same order; a test holds the two together). Part of the file format (docs/CONFIG.md).
inline constexpr std::array<std::string_view, 10> kRowStateNames{
    "disabled",  "holding", "moving",  "tracking",  "stopping",
    "disabling", "faulted", "stopped", "streaming", "teach"};
/// The code of the state `tracking`, the rows a report counts by default.
inline constexpr std::size_t kTrackingRowState = 3;

/// The word of a state code; nullopt for a value that is not one (not an integer in range).
std::optional<std::string_view> row_state_name(double code) noexcept;
/// The code of a state word; nullopt for any other text.
std::optional<std::size_t> parse_row_state(std::string_view name) noexcept;
/// "disabled, holding, ..., teach" (for error messages).
std::string row_state_list();

/// The per-joint quantities of a record, in column order.
enum class Quantity : std::size_t { kQd = 0, kQ, kDqd, kDq, kTau, kRho };

/// Column name prefix of a quantity: "qd", "q", "dqd", "dq", "tau", "rho".
const char* column_prefix(Quantity quantity) noexcept;

/// Index arithmetic and packing of the record described in the file comment.
class TickRecordLayout {
 public:
  static constexpr std::size_t kQuantitiesPerJoint = 6;
  static constexpr std::size_t kTimeIndex = 0;
  /// Name of the last column.
  static constexpr std::string_view kStateColumn = "state";

  /// Throws TelemetryError for dof == 0.
  explicit TickRecordLayout(std::size_t dof);

  std::size_t dof() const noexcept { return dof_; }
  /// Doubles per record: 2 + 6 dof.
  std::size_t width() const noexcept { return 2 + kQuantitiesPerJoint * dof_; }
  /// Index of the state column: the last one.
  std::size_t state_index() const noexcept { return 1 + kQuantitiesPerJoint * dof_; }
  /// Index of `quantity` of joint `joint` (0-based) in a record.
  std::size_t index(Quantity quantity, std::size_t joint) const noexcept {
    return 1 + kQuantitiesPerJoint * joint + static_cast<std::size_t>(quantity);
  }

  /// "t", "qd1", "q1", ..., "state" in record order.
  std::vector<std::string> column_names() const;
  /// The column names joined by commas (no newline).
  std::string csv_header() const;

  /// rt-safe: writes one tick into `record` (width() doubles), `state` a code of kRowStateNames.
  /// Returns false, writing nothing, when a size does not match or `state` is not a code (a
  /// wiring error that tests catch). Pass Eigen vectors, not
  /// expressions: an expression would be evaluated into a temporary, which allocates.
  bool pack(std::span<double> record, double t_s, const Eigen::Ref<const Eigen::VectorXd>& qd,
            const Eigen::Ref<const Eigen::VectorXd>& q,
            const Eigen::Ref<const Eigen::VectorXd>& dqd,
            const Eigen::Ref<const Eigen::VectorXd>& dq,
            const Eigen::Ref<const Eigen::VectorXd>& tau,
            const Eigen::Ref<const Eigen::VectorXd>& rho, std::size_t state) const noexcept;

 private:
  std::size_t dof_;
};

}  // namespace ctracc::telemetry
