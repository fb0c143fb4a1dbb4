#include "ctracc/traj/csv_reference.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "allocation_counter.hpp"
#include "ctracc/traj/trajectory_error.hpp"

namespace ctracc::traj {
namespace {

std::string load_error(const std::string& text, std::size_t expected_dof = 0) {
  std::istringstream in(text);
  CsvReferenceOptions options;
  options.expected_dof = expected_dof;
  try {
    CsvReference ref(in, "traj.csv", options);
  } catch (const TrajectoryError& e) {
    return e.what();
  }
  return "(no error)";
}

// Rows sampled from cubics per joint, in a file that starts at t = 2 s, with a header, comments,
// CRLF and blank lines. Not-a-knot reproduces cubics, so the reference is the cubic exactly, on
// the reference's time axis t = t_file − 2.
TEST(CsvReference, ReproducesCubicsOnTheShiftedTimeAxis) {
  auto q1 = [](double t) { return 0.1 + 0.5 * t - 0.2 * t * t + 0.05 * t * t * t; };
  auto q2 = [](double t) { return -0.3 * t * t; };
  std::ostringstream text;
  text << "# a test trajectory\r\n"
       << "t,q1,q2\r\n\r\n";
  for (double tf : {2.0, 2.1, 2.35, 2.5, 3.0, 3.2, 4.0}) {
    const double t = tf - 2.0;
    text.precision(17);
    text << tf << ", " << q1(t) << "," << q2(t) << "\r\n";
  }
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("ctracc-traj-" + std::to_string(getpid()) + ".csv"))
                               .string();
  std::ofstream(path) << text.str();
  CsvReferenceOptions options;
  options.path = path;
  options.expected_dof = 2;
  const CsvReference ref(options);
  std::filesystem::remove(path);
  ASSERT_EQ(ref.dof(), 2u);
  EXPECT_DOUBLE_EQ(ref.duration_s(), 2.0);
  EXPECT_EQ(ref.file_start_time_s(), 2.0);
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  for (double t = 0.0; t <= 2.0; t += 0.01) {
    ref.sample(t, qd, dqd, ddqd);
    EXPECT_NEAR(qd[0], q1(t), 1e-12) << t;
    EXPECT_NEAR(dqd[0], 0.5 - 0.4 * t + 0.15 * t * t, 1e-11) << t;
    EXPECT_NEAR(ddqd[0], -0.4 + 0.3 * t, 1e-10) << t;
    EXPECT_NEAR(qd[1], q2(t), 1e-12) << t;
    EXPECT_NEAR(dqd[1], -0.6 * t, 1e-11) << t;
    EXPECT_NEAR(ddqd[1], -0.6, 1e-10) << t;
  }
}

TEST(CsvReference, HoldsAtRestBeforeTheStartAndAfterTheEnd) {
  std::istringstream in("0,1.0\n1,2.0\n2,4.0\n3,3.0\n");
  const CsvReference ref(in, "traj.csv", {});
  Eigen::VectorXd qd(1), dqd(1), ddqd(1);
  ref.sample(-0.5, qd, dqd, ddqd);
  EXPECT_EQ(qd[0], 1.0);
  EXPECT_EQ(dqd[0], 0.0);
  EXPECT_EQ(ddqd[0], 0.0);
  ref.sample(3.0, qd, dqd, ddqd);
  EXPECT_NEAR(qd[0], 3.0, 1e-15);
  EXPECT_NE(dqd[0], 0.0);  // still on the spline at the last row
  ref.sample(3.0001, qd, dqd, ddqd);
  EXPECT_EQ(qd[0], 3.0);
  EXPECT_EQ(dqd[0], 0.0);
  EXPECT_EQ(ddqd[0], 0.0);
  ref.sample(1e9, qd, dqd, ddqd);
  EXPECT_EQ(qd[0], 3.0);
}

TEST(CsvReference, ClampedEndConditionMakesTheHoldVelocityContinuous) {
  std::istringstream in("0,1.0\n1,2.0\n2,4.0\n3,3.0\n");
  CsvReferenceOptions options;
  options.end_condition = SplineEnd::kClampedAtRest;
  const CsvReference ref(in, "traj.csv", options);
  Eigen::VectorXd qd(1), dqd(1), ddqd(1);
  ref.sample(3.0, qd, dqd, ddqd);
  EXPECT_NEAR(dqd[0], 0.0, 1e-14);
  ref.sample(0.0, qd, dqd, ddqd);
  EXPECT_NEAR(dqd[0], 0.0, 1e-14);
}

TEST(CsvReference, ErrorsNameFileAndLine) {
  EXPECT_EQ(load_error("t,q1\n0,0.1\n0.1,0.2\n0.2,0.3\n0.2,0.4\n"),
            "traj.csv:5: t = 0.20000000000000001 is not after t = 0.20000000000000001 on line 4 "
            "(time must increase strictly)");
  EXPECT_EQ(load_error("0,0.1\n# note\n0.05,0.3\n0.01,0.2\n"),
            "traj.csv:4: t = 0.01 is not after t = 0.050000000000000003 on line 3 (time must "
            "increase strictly)");
  EXPECT_EQ(load_error("t,q1,q2\n0,0.1,0.2\n1,0.2\n"),
            "traj.csv:3: 2 fields, expected 3 (t and 2 joint positions)");
  EXPECT_EQ(load_error("0,0.1\n1,abc\n"),
            "traj.csv:2: position of joint 1 'abc' is not a finite number");
  EXPECT_EQ(load_error("0,0.1\n1,inf\n"),
            "traj.csv:2: position of joint 1 'inf' is not a finite number");
  EXPECT_EQ(load_error("0,0.1\nx1,0.2\n"), "traj.csv:2: time 'x1' is not a finite number");
  EXPECT_EQ(load_error("t,q1\n0,0.1\n"), "traj.csv: 1 data row(s), a trajectory needs at least 2");
  EXPECT_EQ(load_error(""), "traj.csv: 0 data row(s), a trajectory needs at least 2");
  EXPECT_EQ(load_error("t\n0\n"),
            "traj.csv:1: header has 1 column, expected t and one position per joint");
  EXPECT_EQ(load_error("t,q1\n0,0.1\n1,0.2\n", 2),
            "traj.csv:2: 1 joint position column(s), the robot has 2 joints (or 6 columns of "
            "positions, velocities and accelerations)");
  CsvReferenceOptions options;
  options.path = "/nonexistent/traj.csv";
  EXPECT_THAT([&] { CsvReference ref(options); },
              ::testing::ThrowsMessage<TrajectoryError>(::testing::StrEq(
                  "/nonexistent/traj.csv: cannot open the trajectory file: No such file or "
                  "directory")));
}

// A looped file: one period of q1 = 0.2 sin(2π t / 0.8), q2 = −0.1 + 0.1 cos(2π t / 0.8) sampled
// at 17 rows from t = 1 s. The reference repeats it (the same state one period later, any
// number of periods on), has no end, and follows the sinusoids closely (a spline through 16
// samples per period).
TEST(CsvReference, ALoopedFileRepeatsWithItsPeriod) {
  const double period = 0.8, omega = 2.0 * M_PI / period;
  std::ostringstream text;
  text.precision(17);
  text << "t,q1,q2\n";
  for (int i = 0; i <= 16; ++i) {
    const double t = period * i / 16.0;
    const double q1 = i == 16 ? 0.0 : 0.2 * std::sin(omega * t);
    const double q2 = i == 16 ? 0.0 : -0.1 + 0.1 * std::cos(omega * t);
    text << 1.0 + t << "," << q1 << "," << q2 << "\n";
  }
  CsvReferenceOptions options;
  options.loop = true;
  std::istringstream in(text.str());
  const CsvReference ref(in, "loop.csv", options);
  EXPECT_TRUE(ref.looped());
  EXPECT_TRUE(std::isinf(ref.duration_s()));
  ASSERT_TRUE(ref.period_s().has_value());
  EXPECT_DOUBLE_EQ(*ref.period_s(), period);
  Eigen::VectorXd q(2), dq(2), ddq(2), qk(2), dqk(2), ddqk(2);
  for (double t = 0.0; t < period; t += 0.013) {
    ref.sample(t, q, dq, ddq);
    EXPECT_NEAR(q[0], 0.2 * std::sin(omega * t), 2e-4) << t;
    EXPECT_NEAR(dq[0], 0.2 * omega * std::cos(omega * t), 5e-3) << t;
    EXPECT_NEAR(q[1], -0.1 + 0.1 * std::cos(omega * t), 2e-4) << t;
    for (int k : {1, 2, 7, 1000}) {
      ref.sample(t + k * period, qk, dqk, ddqk);
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(qk[j], q[j], 1e-9) << t << " + " << k << " periods";
        EXPECT_NEAR(dqk[j], dq[j], 1e-7) << t << " + " << k << " periods";
        EXPECT_NEAR(ddqk[j], ddq[j], 1e-5) << t << " + " << k << " periods";
      }
    }
  }
  // Across the wrap the velocity does not jump (it would by 0.2 ω·2 with a clamped end).
  ref.sample(period - 1e-7, q, dq, ddq);
  ref.sample(period + 1e-7, qk, dqk, ddqk);
  EXPECT_NEAR(dqk[0], dq[0], 1e-4);
  EXPECT_NEAR(dq[0], 0.2 * omega, 5e-3);
}

TEST(CsvReference, ALoopedFileMustEndWhereItStarts) {
  CsvReferenceOptions options;
  options.loop = true;
  const auto error = [&](const std::string& text) {
    std::istringstream in(text);
    try {
      CsvReference ref(in, "loop.csv", options);
    } catch (const TrajectoryError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error("t,q1,q2\n0,0.1,0.2\n# middle\n0.5,0.3,0.2\n1,0.1,0.25\n"),
            "loop.csv:5: a looped trajectory must end where it starts: joint 2 is 0.25 on this "
            "last row and 0.20000000000000001 on the first (line 2)");
  EXPECT_EQ(error("0,0.1\n1,0.1\n"), "loop.csv: 2 data rows, a looped trajectory needs at least 3");
  EXPECT_EQ(error("0,0.1\n0.5,0.2\n1,0.1\n"), "(no error)");
  EXPECT_EQ(error("0,0.1\n0.5,0.2\n1,0.1000000000001\n"), "(no error)");  // within 1e-9
  // Without loop the same open file is an ordinary trajectory.
  options.loop = false;
  EXPECT_EQ(error("t,q1,q2\n0,0.1,0.2\n0.5,0.3,0.2\n1,0.1,0.25\n"), "(no error)");
}

TEST(CsvReference, SampleDoesNotAllocate) {
  std::ostringstream text;
  for (int i = 0; i < 500; ++i) {
    text << i * 0.01 << "," << std::sin(i * 0.01) << "," << std::cos(i * 0.02) << "\n";
  }
  std::istringstream in(text.str());
  const CsvReference ref(in, "traj.csv", {});
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  ctracc::test::NoAllocationScope scope;
  for (int k = -10; k < 6000; ++k) {
    ref.sample(k * 1e-3, qd, dqd, ddqd);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

// The looped reference is sampled in the tick too: wrapping many periods on allocates nothing.
TEST(CsvReference, LoopedSampleDoesNotAllocate) {
  std::istringstream in("0,0.1,0.2\n0.5,0.3,0.1\n1,0.1,0.2\n");
  CsvReferenceOptions options;
  options.loop = true;
  const CsvReference ref(in, "loop.csv", options);
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  ctracc::test::NoAllocationScope scope;
  for (int k = -10; k < 60000; ++k) {
    ref.sample(k * 1e-3, qd, dqd, ddqd);
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(qd.allFinite());
}

// Files with velocity and acceleration columns (t, q1 q2, dq1 dq2, ddq1 ddq2): the curve is the
// piecewise quintic through every row's q, q̇, q̈. Rows sampled from a quintic (the rest-to-rest
// 10u³ − 15u⁴ + 6u⁵) are reproduced exactly between the rows, where a cubic spline would not.
TEST(CsvReference, WithDerivativeColumnsFollowsTheGivenVelocitiesAndAccelerations) {
  const double T = 2.0;
  auto q = [&](double t, int d) {
    const double u = t / T;
    if (d == 0) return u * u * u * (10 - 15 * u + 6 * u * u);
    if (d == 1) return 30 * u * u * (1 - u) * (1 - u) / T;
    return 60 * u * (1 - 3 * u + 2 * u * u) / (T * T);
  };
  std::ostringstream text;
  text.precision(17);
  text << "t,q1,q2,dq1,dq2,ddq1,ddq2\n";
  for (double t : {0.0, 0.3, 0.7, 1.0, 1.6, 2.0})
    text << t << "," << q(t, 0) << "," << -q(t, 0) << "," << q(t, 1) << "," << -q(t, 1) << ","
         << q(t, 2) << "," << -q(t, 2) << "\n";
  std::istringstream in(text.str());
  CsvReferenceOptions options;
  options.expected_dof = 2;
  const CsvReference ref(in, "traj.csv", options);
  EXPECT_TRUE(ref.with_derivatives());
  EXPECT_EQ(ref.dof(), 2U);
  EXPECT_DOUBLE_EQ(ref.duration_s(), 2.0);
  Eigen::VectorXd qd(2), dqd(2), ddqd(2);
  for (double t = 0.0; t <= 2.0; t += 0.01) {
    ref.sample(t, qd, dqd, ddqd);
    EXPECT_NEAR(qd[0], q(t, 0), 1e-12) << t;
    EXPECT_NEAR(qd[1], -q(t, 0), 1e-12) << t;
    EXPECT_NEAR(dqd[0], q(t, 1), 1e-11) << t;
    EXPECT_NEAR(ddqd[1], -q(t, 2), 1e-9) << t;
  }
  // Without the derivative columns, the spline through the same positions is not the quintic.
  std::ostringstream positions;
  positions.precision(17);
  for (double t : {0.0, 0.3, 0.7, 1.0, 1.6, 2.0}) positions << t << "," << q(t, 0) << "\n";
  std::istringstream in2(positions.str());
  CsvReferenceOptions one;
  one.expected_dof = 1;
  const CsvReference spline(in2, "traj.csv", one);
  EXPECT_FALSE(spline.with_derivatives());
  Eigen::VectorXd a(1), b(1), c(1);
  spline.sample(0.5, a, b, c);
  EXPECT_GT(std::abs(a[0] - q(0.5, 0)), 1e-5);
}

TEST(CsvReference, LoopedWithDerivativeColumnsIsC2AcrossTheWrap) {
  const double T = 1.0, w = 2 * M_PI / T;
  std::ostringstream text;
  text.precision(17);
  for (int k = 0; k <= 8; ++k) {
    const double t = T * k / 8.0;
    // sin, cos and -sin at 2π are 0, 1, 0 up to 1e-16: within the closure tolerance.
    text << t << "," << 0.2 * std::sin(w * t) << "," << 0.2 * w * std::cos(w * t) << ","
         << -0.2 * w * w * std::sin(w * t) << "\n";
  }
  std::istringstream in(text.str());
  CsvReferenceOptions options;
  options.expected_dof = 1;
  options.loop = true;
  const CsvReference ref(in, "loop.csv", options);
  ASSERT_TRUE(ref.with_derivatives());
  Eigen::VectorXd q0(1), v0(1), a0(1), q1(1), v1(1), a1(1);
  const double e = 1e-7;
  ref.sample(3 * T - e, q0, v0, a0);
  ref.sample(3 * T + e, q1, v1, a1);
  EXPECT_NEAR(q0[0], q1[0], 1e-6);
  EXPECT_NEAR(v0[0], v1[0], 1e-5);
  EXPECT_NEAR(a0[0], a1[0], 1e-4);
  EXPECT_NEAR(v1[0], 0.2 * w, 1e-9);  // the given velocity at the wrap
}

TEST(CsvReference, DerivativeColumnsAreCheckedWithTheirNames) {
  EXPECT_EQ(load_error("0,0,0,0,0,0,0\n1,0.1,0,abc,0,0,0\n", 2),
            "traj.csv:2: velocity of joint 1 'abc' is not a finite number");
  EXPECT_EQ(load_error("0,0,0,0,0,0,0\n1,0.1,0,0,0,0,nan\n", 2),
            "traj.csv:2: acceleration of joint 2 'nan' is not a finite number");
  EXPECT_EQ(load_error("0,0,0,0,0,0,0\n1,0.1,0,0.5,0,0,0\n", 2),
            "traj.csv:2: the last row must be at rest (velocity and acceleration 0; joint 1 is "
            "not): the reference holds it after the end (or play it with --loop)");
  EXPECT_EQ(load_error("0,0,0,0,0,0,0\n1,0.1,0,0,0,0\n", 2),
            "traj.csv:2: 6 fields, expected 7 (t, then 2 joint positions, velocities and "
            "accelerations)");
  EXPECT_EQ(load_error("0,0,0,0,0\n1,0,0,0,0\n", 2),
            "traj.csv:1: 4 joint position column(s), the robot has 2 joints (or 6 columns of "
            "positions, velocities and accelerations)");
}

}  // namespace
}  // namespace ctracc::traj
