#pragma once
// The desired trajectory of the loop (docs/ARCHITECTURE.md, "The tick": traj::Reference::sample(t)
// -> qd, dqd, ddqd). Implementations: SinusoidReference (the paper's qd), CsvReference (a file of
// time and positions through a C² spline), HoldReference, QuinticMove (the approach move) and
// ApproachThenTrack (approach, then a trajectory whose time starts at 0 after it).

#include <Eigen/Core>
#include <cstddef>
#include <optional>

namespace ctracc::traj {

/// A desired joint trajectory qd(t) with its first two derivatives.
class Reference {
 public:
  virtual ~Reference() = default;

  /// Number of joints, fixed at construction.
  virtual std::size_t dof() const noexcept = 0;

  /// rt-safe: qd, q̇d, q̈d at time t_s (s; 0 is the start of this reference) into the caller's
  /// preallocated vectors, each of dof() entries (rad, rad/s, rad/s²; m for prismatic joints).
  virtual void sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> dqd,
                      Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept = 0;

  /// Time after which the reference stands still (holds its last position); +inf if it never
  /// ends (sinusoids).
  virtual double duration_s() const noexcept = 0;

  /// The period T when the reference is periodic (the window of the eq. (24) metrics).
  virtual std::optional<double> period_s() const noexcept { return std::nullopt; }

 protected:
  Reference() = default;
  Reference(const Reference&) = default;
  Reference& operator=(const Reference&) = default;
};

}  // namespace ctracc::traj
