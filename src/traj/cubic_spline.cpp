#include "ctracc/traj/cubic_spline.hpp"

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {

namespace {

// The linear system for the knot slopes s_i (h_i = t_{i+1} − t_i, δ_i = (y_{i+1} − y_i) / h_i).
// Each segment is the cubic Hermite interpolant of (y_i, s_i), (y_{i+1}, s_{i+1}), so values and
// slopes are continuous by construction; the rows impose the rest:
//   interior knot i (C²):  h_i s_{i−1} + 2 (h_{i−1} + h_i) s_i + h_{i−1} s_{i+1}
//                            = 3 (h_i δ_{i−1} + h_{i−1} δ_i)
//   natural end:           2 s_0 + s_1 = 3 δ_0;   s_{N−2} + 2 s_{N−1} = 3 δ_{N−2}
//   at rest:               s_0 = 0;   s_{N−1} = 0
//   not-a-knot (N >= 4):   p''' equal on both sides of knot 1, with p''' = 6 (s_i + s_{i+1} − 2
//   δ_i)
//                            / h_i² on segment i:  h_1² s_0 + (h_1² − h_0²) s_1 − h_0² s_2
//                            = 2 (h_1² δ_0 − h_0² δ_1), and its mirror image at knot N−2
//   not-a-knot (N = 3):    p''' = 0 on both segments (the parabola): s_0 + s_1 = 2 δ_0, s_1 + s_2 =
//   2 δ_1 not-a-knot (N = 2):    as natural (the line).
//   periodic (y_{N−1} = y_0): knot 0 is an interior knot whose left neighbour is knot N−2 (the
//                            wrap): h_0 s_{N−2} + 2 (h_{N−2} + h_0) s_0 + h_{N−2} s_1
//                            = 3 (h_0 δ_{N−2} + h_{N−2} δ_0);   s_{N−1} − s_0 = 0
Eigen::MatrixXd solve_slopes(const std::vector<double>& t, const Eigen::MatrixXd& y,
                             SplineEnd end) {
  const auto n = static_cast<Eigen::Index>(t.size());
  const Eigen::Index channels = y.cols();
  std::vector<double> h(t.size() - 1);
  Eigen::MatrixXd delta(n - 1, channels);
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    h[static_cast<std::size_t>(i)] =
        t[static_cast<std::size_t>(i + 1)] - t[static_cast<std::size_t>(i)];
    delta.row(i) = (y.row(i + 1) - y.row(i)) / h[static_cast<std::size_t>(i)];
  }
  auto H = [&](Eigen::Index i) { return h[static_cast<std::size_t>(i)]; };

  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, channels);
  for (Eigen::Index i = 1; i + 1 < n; ++i) {
    entries.emplace_back(i, i - 1, H(i));
    entries.emplace_back(i, i, 2.0 * (H(i - 1) + H(i)));
    entries.emplace_back(i, i + 1, H(i - 1));
    rhs.row(i) = 3.0 * (H(i) * delta.row(i - 1) + H(i - 1) * delta.row(i));
  }
  const Eigen::Index last = n - 1;
  if (end == SplineEnd::kPeriodic) {
    const Eigen::Index wrap = last - 1;   // the knot before the last, left of knot 0
    entries.emplace_back(0, wrap, H(0));  // with N = 3, wrap = 1: added to the entry below
    entries.emplace_back(0, 0, 2.0 * (H(wrap) + H(0)));
    entries.emplace_back(0, 1, H(wrap));
    rhs.row(0) = 3.0 * (H(0) * delta.row(wrap) + H(wrap) * delta.row(0));
    entries.emplace_back(last, last, 1.0);
    entries.emplace_back(last, 0, -1.0);
  } else if (end == SplineEnd::kClampedAtRest) {
    entries.emplace_back(0, 0, 1.0);
    entries.emplace_back(last, last, 1.0);
  } else if (end == SplineEnd::kNatural || n == 2) {
    entries.emplace_back(0, 0, 2.0);
    entries.emplace_back(0, 1, 1.0);
    rhs.row(0) = 3.0 * delta.row(0);
    entries.emplace_back(last, last - 1, 1.0);
    entries.emplace_back(last, last, 2.0);
    rhs.row(last) = 3.0 * delta.row(last - 1);
  } else if (n == 3) {
    entries.emplace_back(0, 0, 1.0);
    entries.emplace_back(0, 1, 1.0);
    rhs.row(0) = 2.0 * delta.row(0);
    entries.emplace_back(2, 1, 1.0);
    entries.emplace_back(2, 2, 1.0);
    rhs.row(2) = 2.0 * delta.row(1);
  } else {
    const double h0 = H(0) * H(0), h1 = H(1) * H(1);
    entries.emplace_back(0, 0, h1);
    entries.emplace_back(0, 1, h1 - h0);
    entries.emplace_back(0, 2, -h0);
    rhs.row(0) = 2.0 * (h1 * delta.row(0) - h0 * delta.row(1));
    const double a = H(last - 2) * H(last - 2), b = H(last - 1) * H(last - 1);
    entries.emplace_back(last, last - 2, b);
    entries.emplace_back(last, last - 1, b - a);
    entries.emplace_back(last, last, -a);
    rhs.row(last) = 2.0 * (b * delta.row(last - 2) - a * delta.row(last - 1));
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(entries.begin(), entries.end());
  A.makeCompressed();
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) {
    throw TrajectoryError("spline: the slope system is singular (" + lu.lastErrorMessage() + ")");
  }
  Eigen::MatrixXd slopes = lu.solve(rhs);
  if (lu.info() != Eigen::Success || !slopes.allFinite()) {
    throw TrajectoryError("spline: solving the slope system failed");
  }
  return slopes;
}

}  // namespace

CubicSpline::CubicSpline(std::vector<double> knots, const Eigen::MatrixXd& values, SplineEnd end)
    : knots_(std::move(knots)), channels_(static_cast<std::size_t>(values.cols())) {
  if (knots_.size() < 2) {
    throw TrajectoryError("spline: " + std::to_string(knots_.size()) +
                          " knot(s), at least 2 needed");
  }
  if (static_cast<std::size_t>(values.rows()) != knots_.size() || channels_ == 0) {
    throw TrajectoryError("spline: " + std::to_string(values.rows()) + " x " +
                          std::to_string(values.cols()) + " values for " +
                          std::to_string(knots_.size()) + " knots");
  }
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    if (!std::isfinite(knots_[i])) {
      throw TrajectoryError("spline: knot " + std::to_string(i + 1) + " is not finite");
    }
    if (i > 0 && !(knots_[i] > knots_[i - 1])) {
      std::ostringstream msg;
      msg.precision(17);
      msg << "spline: knot " << i + 1 << " (t = " << knots_[i] << ") is not after knot " << i
          << " (t = " << knots_[i - 1] << ")";
      throw TrajectoryError(msg.str());
    }
  }
  if (!values.allFinite()) {
    throw TrajectoryError("spline: a value is not finite");
  }
  if (end == SplineEnd::kPeriodic) {
    if (knots_.size() < 3) {
      throw TrajectoryError("spline: a periodic spline needs at least 3 knots, got " +
                            std::to_string(knots_.size()));
    }
    const auto last = values.rows() - 1;
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      if (values(last, c) != values(0, c)) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "spline: periodic, but channel " << c + 1 << " ends at " << values(last, c)
            << ", not at its first value " << values(0, c);
        throw TrajectoryError(msg.str());
      }
    }
  }
  const Eigen::MatrixXd slopes = solve_slopes(knots_, values, end);
  const std::size_t segments = knots_.size() - 1;
  coefficients_.resize(segments * channels_ * 4);
  for (std::size_t i = 0; i < segments; ++i) {
    const double h = knots_[i + 1] - knots_[i];
    const auto r = static_cast<Eigen::Index>(i);
    for (std::size_t c = 0; c < channels_; ++c) {
      const auto k = static_cast<Eigen::Index>(c);
      const double y0 = values(r, k), y1 = values(r + 1, k);
      const double s0 = slopes(r, k), s1 = slopes(r + 1, k);
      const double delta = (y1 - y0) / h;
      double* coefficient = &coefficients_[(i * channels_ + c) * 4];
      coefficient[0] = y0;
      coefficient[1] = s0;
      coefficient[2] = (3.0 * delta - 2.0 * s0 - s1) / h;
      coefficient[3] = (s0 + s1 - 2.0 * delta) / (h * h);
    }
  }
}

std::size_t CubicSpline::segment(double t) const noexcept {
  const auto it = std::upper_bound(knots_.begin(), knots_.end(), t);
  const auto index = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - knots_.begin(), 1));
  return std::min(index - 1, knots_.size() - 2);
}

void CubicSpline::evaluate(double t, Eigen::Ref<Eigen::VectorXd> value,
                           Eigen::Ref<Eigen::VectorXd> first,
                           Eigen::Ref<Eigen::VectorXd> second) const noexcept {
  const std::size_t i = segment(t);
  const double tau = t - knots_[i];
  for (std::size_t c = 0; c < channels_; ++c) {
    const double* k = &coefficients_[(i * channels_ + c) * 4];
    const auto e = static_cast<Eigen::Index>(c);
    value[e] = k[0] + tau * (k[1] + tau * (k[2] + tau * k[3]));
    first[e] = k[1] + tau * (2.0 * k[2] + tau * 3.0 * k[3]);
    second[e] = 2.0 * k[2] + tau * 6.0 * k[3];
  }
}

Eigen::VectorXd CubicSpline::knot_slopes(std::size_t channel) const {
  Eigen::VectorXd slopes(static_cast<Eigen::Index>(knots_.size()));
  const std::size_t segments = knots_.size() - 1;
  for (std::size_t i = 0; i < segments; ++i) {
    slopes[static_cast<Eigen::Index>(i)] = coefficients_[(i * channels_ + channel) * 4 + 1];
  }
  const double h = knots_[segments] - knots_[segments - 1];
  const double* k = &coefficients_[((segments - 1) * channels_ + channel) * 4];
  slopes[static_cast<Eigen::Index>(segments)] = k[1] + h * (2.0 * k[2] + h * 3.0 * k[3]);
  return slopes;
}

}  // namespace ctracc::traj
