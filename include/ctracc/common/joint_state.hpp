#pragma once
// The feedback of the joints and the status of one cyclic bus call: what the hal produces and
// the safety layer and the tick read (docs/ARCHITECTURE.md, "Modules"). Here rather than in the
// hal so that safety depends on these types only, not on the hardware boundary.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace ctracc::common {

/// Feedback of all joints in SI units (rad, rad/s, N·m; m, m/s, N for prismatic joints),
/// preallocated for a fixed number of joints so that read() never allocates.
struct JointState {
  JointState() = default;
  explicit JointState(std::size_t dof)
      : q(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))),
        dq(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))),
        tau(Eigen::VectorXd::Constant(static_cast<Eigen::Index>(dof),
                                      std::numeric_limits<double>::quiet_NaN())),
        stamp_ns(dof, 0),
        drive_fault(dof, 0) {}

  std::size_t dof() const { return stamp_ns.size(); }

  Eigen::VectorXd q;    ///< position, rad (m)
  Eigen::VectorXd dq;   ///< velocity, rad/s (m/s)
  Eigen::VectorXd tau;  ///< torque reported by the drive, N·m (N); NaN where not reported
  /// CLOCK_MONOTONIC time (ns) at which each joint's feedback was last refreshed; 0 = never.
  /// The safety layer derives staleness from it.
  std::vector<std::int64_t> stamp_ns;
  /// Fault code reported by each joint's drive, 0 = none (CiA 402: the EMCY error code or
  /// 0xFF00 | statusword fault bit; MIT: a backend-specific code). Latched by the safety layer.
  std::vector<std::uint32_t> drive_fault;
};

/// Result of one cyclic call. Anything but kOk is counted by the caller; the safety layer
/// decides (staleness limits, fault latch) what it means for the robot.
enum class BusStatus : std::uint8_t {
  kOk = 0,
  kPartialFeedback,  ///< some joints did not refresh their feedback this tick
  kDriveFault,       ///< at least one drive reports a fault (see JointState::drive_fault)
  kBusError,         ///< the transport failed (bus-off, socket error, send buffer full)
  kNotStarted,       ///< called before start() or after stop()
};

const char* to_string(BusStatus status) noexcept;

}  // namespace ctracc::common
