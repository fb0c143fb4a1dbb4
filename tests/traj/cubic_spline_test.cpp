#include "ctracc/traj/cubic_spline.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {
namespace {

struct Poly {  // p(t) = c0 + c1 t + c2 t² + c3 t³
  double c0, c1, c2, c3;
  double p(double t) const { return c0 + t * (c1 + t * (c2 + t * c3)); }
  double dp(double t) const { return c1 + t * (2 * c2 + t * 3 * c3); }
  double ddp(double t) const { return 2 * c2 + 6 * c3 * t; }
};

Eigen::MatrixXd sample_polys(const std::vector<double>& knots, const std::vector<Poly>& polys) {
  Eigen::MatrixXd values(static_cast<Eigen::Index>(knots.size()),
                         static_cast<Eigen::Index>(polys.size()));
  for (std::size_t i = 0; i < knots.size(); ++i) {
    for (std::size_t c = 0; c < polys.size(); ++c) {
      values(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c)) = polys[c].p(knots[i]);
    }
  }
  return values;
}

void expect_reproduces(const CubicSpline& spline, const std::vector<Poly>& polys, double t0,
                       double t1, double tolerance) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(polys.size())), d(v.size()), dd(v.size());
  for (int k = 0; k <= 400; ++k) {
    const double t = t0 + (t1 - t0) * k / 400.0;
    spline.evaluate(t, v, d, dd);
    for (std::size_t c = 0; c < polys.size(); ++c) {
      const auto e = static_cast<Eigen::Index>(c);
      EXPECT_NEAR(v[e], polys[c].p(t), tolerance) << "t " << t << " channel " << c;
      EXPECT_NEAR(d[e], polys[c].dp(t), tolerance) << "t " << t << " channel " << c;
      EXPECT_NEAR(dd[e], polys[c].ddp(t), tolerance) << "t " << t << " channel " << c;
    }
  }
}

// Not-a-knot: a cubic polynomial is its own not-a-knot spline, on any knots (here non-uniform).
TEST(CubicSpline, NotAKnotReproducesCubicsExactly) {
  const std::vector<double> knots{-1.0, -0.7, 0.0, 0.1, 0.55, 1.3, 2.0, 2.2};
  const std::vector<Poly> polys{{1.0, -2.0, 0.5, 0.3}, {0.0, 0.0, 0.0, -1.0}, {2.0, 1.0, 0.0, 0.0}};
  const CubicSpline spline(knots, sample_polys(knots, polys), SplineEnd::kNotAKnot);
  expect_reproduces(spline, polys, -1.0, 2.2, 1e-11);
}

TEST(CubicSpline, FewKnotsReproduceParabolaAndLine) {
  const std::vector<Poly> parabola{{0.5, -1.0, 2.0, 0.0}};
  const std::vector<double> three{0.0, 0.4, 1.0};
  expect_reproduces(CubicSpline(three, sample_polys(three, parabola), SplineEnd::kNotAKnot),
                    parabola, 0.0, 1.0, 1e-12);
  const std::vector<Poly> line{{0.5, -1.0, 0.0, 0.0}};
  const std::vector<double> two{0.0, 2.0};
  for (SplineEnd end : {SplineEnd::kNotAKnot, SplineEnd::kNatural}) {
    expect_reproduces(CubicSpline(two, sample_polys(two, line), end), line, 0.0, 2.0, 1e-12);
  }
}

// Natural spline through (0,0), (1,1), (2,0), solved by hand: curvature M(1) = −3 from
// (h/6) M0 + (2h/3) M1 + (h/6) M2 = δ1 − δ0 = −2 with M0 = M2 = 0, so on [0, 1]
// p(t) = 1.5 t − 0.5 t³: p(0.5) = 0.6875, p'(0.5) = 1.125, p''(0.5) = −1.5.
TEST(CubicSpline, NaturalMatchesTheHandSolution) {
  Eigen::MatrixXd values(3, 1);
  values << 0.0, 1.0, 0.0;
  const CubicSpline spline({0.0, 1.0, 2.0}, values, SplineEnd::kNatural);
  Eigen::VectorXd v(1), d(1), dd(1);
  spline.evaluate(0.5, v, d, dd);
  EXPECT_NEAR(v[0], 0.6875, 1e-15);
  EXPECT_NEAR(d[0], 1.125, 1e-15);
  EXPECT_NEAR(dd[0], -1.5, 1e-15);
  spline.evaluate(1.5, v, d, dd);  // mirror image
  EXPECT_NEAR(v[0], 0.6875, 1e-15);
  EXPECT_NEAR(d[0], -1.125, 1e-15);
  spline.evaluate(0.0, v, d, dd);
  EXPECT_NEAR(dd[0], 0.0, 1e-15);
  spline.evaluate(2.0, v, d, dd);
  EXPECT_NEAR(dd[0], 0.0, 1e-15);
  const std::vector<Poly> line{{-1.0, 3.0, 0.0, 0.0}};
  const std::vector<double> knots{0.0, 0.3, 1.1, 1.2, 3.0};
  expect_reproduces(CubicSpline(knots, sample_polys(knots, line), SplineEnd::kNatural), line, 0.0,
                    3.0, 1e-12);
}

// At rest: smoothstep 3t² − 2t³ has zero slope at 0 and 1, so it is its own clamped spline.
TEST(CubicSpline, ClampedAtRestReproducesSmoothstep) {
  const std::vector<Poly> smoothstep{{0.0, 0.0, 3.0, -2.0}};
  const std::vector<double> knots{0.0, 0.2, 0.45, 0.5, 0.9, 1.0};
  const CubicSpline spline(knots, sample_polys(knots, smoothstep), SplineEnd::kClampedAtRest);
  expect_reproduces(spline, smoothstep, 0.0, 1.0, 1e-12);
  EXPECT_NEAR(spline.knot_slopes(0)[0], 0.0, 0.0);
  EXPECT_NEAR(spline.knot_slopes(0)[5], 0.0, 1e-15);
}

// C²: value, slope and curvature agree on both sides of every interior knot for arbitrary data.
// The left side is the previous segment evaluated one ulp before the knot (its cubic moves by
// about |p'''| · 1e-16 over that step), so only the rounding of the fit remains.
TEST(CubicSpline, IsTwiceContinuouslyDifferentiableAtTheKnots) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> knots{0.0};
  for (int i = 0; i < 30; ++i) {
    knots.push_back(knots.back() + 0.05 + 0.2 * (u(rng) + 1.0));
  }
  Eigen::MatrixXd values(static_cast<Eigen::Index>(knots.size()), 2);
  for (Eigen::Index i = 0; i < values.rows(); ++i) {
    values(i, 0) = u(rng);
    values(i, 1) = std::sin(knots[static_cast<std::size_t>(i)]);
  }
  for (SplineEnd end : {SplineEnd::kNotAKnot, SplineEnd::kNatural, SplineEnd::kClampedAtRest}) {
    const CubicSpline spline(knots, values, end);
    Eigen::VectorXd v0(2), d0(2), dd0(2), v1(2), d1(2), dd1(2);
    for (std::size_t k = 0; k < knots.size(); ++k) {
      spline.evaluate(knots[k], v1, d1, dd1);
      EXPECT_NEAR(v1[0], values(static_cast<Eigen::Index>(k), 0), 1e-12);  // interpolates
      if (k == 0 || k + 1 == knots.size()) {
        continue;
      }
      spline.evaluate(std::nextafter(knots[k], -1e9), v0, d0, dd0);
      for (int c = 0; c < 2; ++c) {
        EXPECT_NEAR(v0[c], v1[c], 1e-12 * (1 + std::abs(v1[c])));
        EXPECT_NEAR(d0[c], d1[c], 1e-10 * (1 + std::abs(d1[c])));
        EXPECT_NEAR(dd0[c], dd1[c], 1e-9 * (1 + std::abs(dd1[c]))) << "knot " << k;
      }
    }
  }
}

TEST(CubicSpline, DerivativesMatchFiniteDifferences) {
  std::vector<double> knots;
  for (int i = 0; i <= 20; ++i) {
    knots.push_back(0.1 * i * i);
  }
  Eigen::MatrixXd values(21, 1);
  for (Eigen::Index i = 0; i < 21; ++i) {
    values(i, 0) = std::cos(knots[static_cast<std::size_t>(i)]);
  }
  const CubicSpline spline(knots, values, SplineEnd::kNotAKnot);
  Eigen::VectorXd v(1), d(1), dd(1), vp(1), dp(1), ddp(1), vm(1), dm(1), ddm(1);
  const double h = 1e-6;
  for (double t = 0.013; t < 40.0; t += 0.71) {
    spline.evaluate(t, v, d, dd);
    spline.evaluate(t + h, vp, dp, ddp);
    spline.evaluate(t - h, vm, dm, ddm);
    // Within a segment: exact for the cubic up to h²/6 |p'''| plus rounding eps |p| / h.
    EXPECT_NEAR((vp[0] - vm[0]) / (2 * h), d[0], 1e-8) << t;
    EXPECT_NEAR((dp[0] - dm[0]) / (2 * h), dd[0], 1e-8) << t;
  }
}

TEST(CubicSpline, BadKnotsAreRefused) {
  Eigen::MatrixXd one(1, 1);
  one << 0.0;
  EXPECT_THROW(CubicSpline({0.0}, one, SplineEnd::kNatural), TrajectoryError);
  Eigen::MatrixXd three(3, 1);
  three << 0.0, 1.0, 2.0;
  EXPECT_THAT(
      [&] {
        CubicSpline spline({0.0, 1.0, 1.0}, three, SplineEnd::kNatural);
      },
      ::testing::ThrowsMessage<TrajectoryError>(
          ::testing::StrEq("spline: knot 3 (t = 1) is not after knot 2 (t = 1)")));
  EXPECT_THROW(CubicSpline({0.0, 1.0}, three, SplineEnd::kNatural), TrajectoryError);
  three(1, 0) = std::nan("");
  EXPECT_THROW(CubicSpline({0.0, 1.0, 2.0}, three, SplineEnd::kNatural), TrajectoryError);
}

// Closed form: on uniform knots t_i = i h over one period of sin(ω t), the periodic system is
// circulant, s_{i−1} + 4 s_i + s_{i+1} = 3 (y_{i+1} − y_{i−1}) / h, and s_i = A cos(ω t_i)
// solves it with A = 3 sin(ω h) / (h (2 + cos(ω h))). Not-a-knot or natural ends would not
// give this (their end rows differ), so this checks the wrap rows.
TEST(CubicSpline, PeriodicSlopesMatchTheCirculantClosedForm) {
  for (int segments : {2, 3, 8, 25}) {
    const double period = 1.7, omega = 2.0 * M_PI / period, h = period / segments;
    std::vector<double> knots;
    Eigen::MatrixXd values(segments + 1, 2);
    for (int i = 0; i <= segments; ++i) {
      knots.push_back(i * h);
      values(i, 0) = std::sin(omega * i * h);
      values(i, 1) = 0.3 - 0.2 * std::cos(omega * i * h);
    }
    values(segments, 0) = values(0, 0);  // sin(2π) is not exactly 0 in floating point
    values(segments, 1) = values(0, 1);
    const CubicSpline spline(knots, values, SplineEnd::kPeriodic);
    const double a = 3.0 * std::sin(omega * h) / (h * (2.0 + std::cos(omega * h)));
    const Eigen::VectorXd s0 = spline.knot_slopes(0), s1 = spline.knot_slopes(1);
    for (int i = 0; i <= segments; ++i) {
      EXPECT_NEAR(s0[i], a * std::cos(omega * i * h), 1e-11) << segments << " segments, knot " << i;
      EXPECT_NEAR(s1[i], 0.2 * a * std::sin(omega * i * h), 1e-11) << segments << " segments";
    }
    if (segments == 25) {  // and converges to the derivative: A → ω as h → 0
      EXPECT_NEAR(a, omega, 2e-3 * omega);
    }
  }
}

TEST(CubicSpline, PeriodicIsTwiceContinuouslyDifferentiableAcrossTheWrap) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> knots{0.3};
  for (int i = 0; i < 12; ++i) knots.push_back(knots.back() + 0.05 + 0.3 * (u(rng) + 1.0));
  Eigen::MatrixXd values(static_cast<Eigen::Index>(knots.size()), 3);
  for (Eigen::Index i = 0; i < values.rows(); ++i) {
    for (Eigen::Index c = 0; c < 3; ++c) values(i, c) = u(rng);
  }
  values.row(values.rows() - 1) = values.row(0);
  const CubicSpline spline(knots, values, SplineEnd::kPeriodic);
  Eigen::VectorXd v0(3), d0(3), dd0(3), v1(3), d1(3), dd1(3);
  spline.evaluate(knots.front(), v0, d0, dd0);
  spline.evaluate(knots.back(), v1, d1, dd1);  // the end of the last segment
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(v1[c], v0[c], 1e-12);
    EXPECT_NEAR(d1[c], d0[c], 1e-10 * (1 + std::abs(d0[c]))) << "slope, channel " << c;
    EXPECT_NEAR(dd1[c], dd0[c], 1e-9 * (1 + std::abs(dd0[c]))) << "curvature, channel " << c;
  }
  // A jump at the wrap would not be caught above if the spline were clamped: it is not at rest.
  EXPECT_GT(d0.cwiseAbs().maxCoeff(), 0.1);
}

TEST(CubicSpline, PeriodicRefusesOpenEndsAndTooFewKnots) {
  Eigen::MatrixXd open(3, 2);
  open << 0.0, 1.0, 0.5, 2.0, 0.0, 1.5;
  EXPECT_THAT(
      [&] {
        CubicSpline spline({0.0, 1.0, 2.0}, open, SplineEnd::kPeriodic);
      },
      ::testing::ThrowsMessage<TrajectoryError>(::testing::StrEq(
          "spline: periodic, but channel 2 ends at 1.5, not at its first value 1")));
  Eigen::MatrixXd two(2, 1);
  two << 0.0, 0.0;
  EXPECT_THAT(
      [&] {
        CubicSpline spline({0.0, 1.0}, two, SplineEnd::kPeriodic);
      },
      ::testing::ThrowsMessage<TrajectoryError>(
          ::testing::StrEq("spline: a periodic spline needs at least 3 knots, got 2")));
}

TEST(CubicSpline, EvaluateDoesNotAllocate) {
  std::vector<double> knots;
  for (int i = 0; i < 1000; ++i) {
    knots.push_back(i * 0.01);
  }
  const CubicSpline spline(knots, Eigen::MatrixXd::Random(1000, 6), SplineEnd::kNotAKnot);
  Eigen::VectorXd v(6), d(6), dd(6);
  ctracc::test::NoAllocationScope scope;
  for (int k = 0; k < 2000; ++k) {
    spline.evaluate(k * 0.005 - 0.5, v, d, dd);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace ctracc::traj
