#include "ctracc/traj/quintic_hermite.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {

QuinticHermite::QuinticHermite(std::vector<double> knots, Eigen::MatrixXd q, Eigen::MatrixXd dq,
                               Eigen::MatrixXd ddq)
    : knots_(std::move(knots)), q_(std::move(q)), dq_(std::move(dq)), ddq_(std::move(ddq)) {
  const auto rows = static_cast<Eigen::Index>(knots_.size());
  if (rows < 2) throw TrajectoryError("a quintic Hermite curve needs at least 2 knots");
  if (q_.rows() != rows || dq_.rows() != rows || ddq_.rows() != rows || dq_.cols() != q_.cols() ||
      ddq_.cols() != q_.cols() || q_.cols() == 0)
    throw TrajectoryError("q, dq and ddq must each have one row per knot and the same columns");
  for (std::size_t k = 1; k < knots_.size(); ++k)
    if (!(knots_[k] > knots_[k - 1]))
      throw TrajectoryError("knot " + std::to_string(k) + " is not after the one before");
  if (!q_.allFinite() || !dq_.allFinite() || !ddq_.allFinite())
    throw TrajectoryError("a value, velocity or acceleration is not finite");
}

void QuinticHermite::evaluate(double t, Eigen::Ref<Eigen::VectorXd> value,
                              Eigen::Ref<Eigen::VectorXd> first,
                              Eigen::Ref<Eigen::VectorXd> second) const noexcept {
  const double tc = std::clamp(t, knots_.front(), knots_.back());
  // The interval [k, k + 1] holding tc (the last one for tc = t_end).
  const auto it = std::upper_bound(knots_.begin(), knots_.end(), tc);
  const auto k = static_cast<Eigen::Index>(std::clamp<std::ptrdiff_t>(
      it - knots_.begin() - 1, 0, static_cast<std::ptrdiff_t>(knots_.size()) - 2));
  const double h = knots_[static_cast<std::size_t>(k) + 1] - knots_[static_cast<std::size_t>(k)];
  const double s = tc - knots_[static_cast<std::size_t>(k)];
  const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
  for (Eigen::Index c = 0; c < q_.cols(); ++c) {
    // The quintic with p, p', p'' given at both ends: c0 … c2 from the start, c3 … c5 solved in
    // closed form from the end (as traj::StreamSegment).
    const double p0 = q_(k, c), v0 = dq_(k, c), a0 = ddq_(k, c);
    const double p1 = q_(k + 1, c), v1 = dq_(k + 1, c), a1 = ddq_(k + 1, c);
    const double d = p1 - p0;
    const double c3 = (20.0 * d - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3);
    const double c4 =
        (-30.0 * d + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h4);
    const double c5 = (12.0 * d - 6.0 * (v1 + v0) * h + (a1 - a0) * h2) / (2.0 * h5);
    const double c2 = 0.5 * a0;
    value[c] = p0 + s * (v0 + s * (c2 + s * (c3 + s * (c4 + s * c5))));
    first[c] = v0 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)));
    second[c] = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5));
  }
}

}  // namespace ctracc::traj
