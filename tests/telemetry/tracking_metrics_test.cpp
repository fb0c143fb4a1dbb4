#include "ctracc/telemetry/tracking_metrics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {
namespace {

constexpr double kPi = std::numbers::pi;

// A log sampled every dt on [0, duration] in which the tracking errors are
// e1 = c + a sin t,  ė1 = b cos 3t  (joint 1),   e2 = a sin 2t,  ė2 = 0  (joint 2),
// built as qd − q with arbitrary qd (the metrics must only see the differences).
TelemetryLog make_log(double dt, double duration, double a, double b, double c) {
  TelemetryLog log(2, "synthetic");
  const auto steps = static_cast<int>(std::llround(duration / dt));
  std::vector<double> r(log.layout().width());
  const TickRecordLayout& L = log.layout();
  r[L.state_index()] = static_cast<double>(kTrackingRowState);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    r[0] = t;
    r[L.index(Quantity::kQd, 0)] = std::cos(t);
    r[L.index(Quantity::kQ, 0)] = std::cos(t) - (c + a * std::sin(t));
    r[L.index(Quantity::kDqd, 0)] = 0.3;
    r[L.index(Quantity::kDq, 0)] = 0.3 - b * std::cos(3 * t);
    r[L.index(Quantity::kQd, 1)] = 0.0;
    r[L.index(Quantity::kQ, 1)] = -a * std::sin(2 * t);
    r[L.index(Quantity::kDqd, 1)] = 2.0;
    r[L.index(Quantity::kDq, 1)] = 2.0;
    log.append(r);
  }
  return log;
}

// Closed forms over one period T = 2π: mean (c + a sin t)² = c² + a²/2, mean (b cos 3t)² = b²/2,
// mean (a sin 2t)² = a²/2. Sampling tolerance: the window (t_end − T, t_end] holds N uniformly
// spaced samples with N dt in [T, T + dt). For such samples the Dirichlet-kernel sums obey
// |Σ sin(φ + k dt)| <= |sin(N dt/2) / sin(dt/2)| <= 1 and |Σ cos(φ + 2 m k dt)| <= 1 for the
// harmonics m = 1, 3 used here (N m dt = 2π m + m δ with 0 <= m δ < m dt < π/2). Hence, exactly:
//   |Ep1 − (c² + a²/2)| <= (2|a c| + a²/2) / N,  |Ev1 − b²/2| <= (b²/2) / N,
//   |Ep2 − a²/2| <= (a²/2) / N,
// a bound of about 1e-4 relative at 1 kHz; the test uses it as the tolerance (plus rounding).
TEST(TrackingMetrics, MatchClosedFormsWithinTheSamplingBound) {
  const double a = 0.05, b = 0.2, c = 0.01, dt = 1e-3;
  const TelemetryLog log = make_log(dt, 20.0, a, b, c);
  const TrackingMetrics m = compute_tracking_metrics(log);  // T = 2π by default
  const auto N = static_cast<double>(m.window_samples);
  EXPECT_EQ(m.window_samples, static_cast<std::size_t>(std::ceil(2 * kPi / dt)));
  EXPECT_DOUBLE_EQ(m.window_end_s, 20.0);
  EXPECT_DOUBLE_EQ(m.window_start_s, 20.0 - 2 * kPi);
  ASSERT_EQ(m.joints.size(), 2u);
  const double rounding = 1e-12;
  EXPECT_NEAR(m.joints[0].Ep, c * c + a * a / 2, (2 * a * c + a * a / 2) / N + rounding);
  EXPECT_NEAR(m.joints[0].Ev, b * b / 2, (b * b / 2) / N + rounding);
  EXPECT_NEAR(m.joints[1].Ep, a * a / 2, (a * a / 2) / N + rounding);
  EXPECT_EQ(m.joints[1].Ev, 0.0);
  // max |e| over the run: c + a, reached at t = π/2 + 2πk to within the grid: a sample lies
  // within dt/2 of the peak, where sin is 1 − O(dt²/8).
  EXPECT_NEAR(m.joints[0].max_abs_e, a + c, a * dt * dt / 8 + rounding);
  EXPECT_LE(m.joints[0].max_abs_e, a + c);
  EXPECT_NEAR(m.joints[1].max_abs_e, a, a * dt * dt / 2 + rounding);
}

// The window is the last period only: an error that is large early and zero in the last cycle
// gives Ep = 0, but it still counts in max |e|.
TEST(TrackingMetrics, WindowIsTheLastFullPeriod) {
  TelemetryLog log(1, "two-phase");
  std::vector<double> r(log.layout().width(), 0.0);
  r[log.layout().state_index()] = static_cast<double>(kTrackingRowState);
  for (int k = 0; k <= 3000; ++k) {
    r[0] = k * 0.01;  // 0 .. 30 s
    r[log.layout().index(Quantity::kQ, 0)] = r[0] < 10.0 ? 0.5 : 0.0;
    log.append(r);
  }
  const TrackingMetrics m = compute_tracking_metrics(log, TrackingMetricsOptions{10.0});
  EXPECT_EQ(m.window_samples, 1000u);  // (20, 30]: 20.01 .. 30.00
  EXPECT_EQ(m.joints[0].Ep, 0.0);
  EXPECT_EQ(m.joints[0].max_abs_e, 0.5);
  // A window reaching into the error phase: (9.5, 30] has 49 samples (9.51 .. 9.99) with e² = 0.25.
  const TrackingMetrics wide = compute_tracking_metrics(log, TrackingMetricsOptions{20.5});
  EXPECT_EQ(wide.window_samples, 2050u);
  EXPECT_NEAR(wide.joints[0].Ep, 49 * 0.25 / 2050.0, 1e-15);
}

TEST(TrackingMetrics, LogShorterThanOnePeriodIsAClearError) {
  const TelemetryLog log = make_log(1e-3, 5.0, 0.1, 0.1, 0.0);
  EXPECT_THAT([&] { compute_tracking_metrics(log); },
              ::testing::ThrowsMessage<TelemetryError>(::testing::StrEq(
                  "synthetic: the rows in state tracking span 5 s (t = 0 to 5), shorter than one "
                  "trajectory period T = 6.28319 s")));
  // Exactly one period (to rounding) is enough.
  EXPECT_NO_THROW(
      compute_tracking_metrics(make_log(1e-3, 5.0, 0.1, 0.1, 0.0), TrackingMetricsOptions{5.0}));
  EXPECT_THROW(compute_tracking_metrics(TelemetryLog(1, "empty")), TelemetryError);
  EXPECT_THROW(compute_tracking_metrics(log, TrackingMetricsOptions{0.0}), TelemetryError);
  EXPECT_THROW(compute_tracking_metrics(log, TrackingMetricsOptions{std::nan("")}), TelemetryError);
}

// A log of 1 s moving (error 0.5), 10 s tracking (error 0.01 · sin t), 1 s faulted (error 2):
// only the tracking rows count, in Ep and in max |e|, and the window ends with them.
TelemetryLog three_phase_log() {
  TelemetryLog log(1, "phases");
  const TickRecordLayout& L = log.layout();
  std::vector<double> r(L.width(), 0.0);
  for (int k = 0; k <= 1200; ++k) {
    const double t = k * 0.01;  // 0 .. 12 s
    const bool moving = t<1.0 - 1e-9, faulted = t> 11.0 + 1e-9;
    r[0] = t;
    r[L.index(Quantity::kQd, 0)] = 1.0;
    r[L.index(Quantity::kQ, 0)] = 1.0 - (moving ? 0.5 : faulted ? 2.0 : 0.01 * std::sin(t));
    r[L.state_index()] = moving ? 2.0 : faulted ? 6.0 : static_cast<double>(kTrackingRowState);
    log.append(r);
  }
  return log;
}

TEST(TrackingMetrics, OnlyTheRowsInStateTrackingCount) {
  const TelemetryLog log = three_phase_log();
  const TrackingMetrics m = compute_tracking_metrics(log, TrackingMetricsOptions{2 * kPi});
  EXPECT_EQ(m.state, "tracking");
  EXPECT_EQ(m.rows_total, 1201u);
  EXPECT_EQ(m.rows_counted, 1001u);  // t = 1.00 … 11.00
  EXPECT_FALSE(m.short_window);
  EXPECT_NEAR(m.window_end_s, 11.0, 1e-12);
  EXPECT_EQ(m.window_samples, static_cast<std::size_t>(std::ceil(2 * kPi / 0.01)));
  // Over (11 − 2π, 11]: mean of (0.01 sin t)² ≈ 0.5e-4 (within the sampling bound, 1/N relative).
  EXPECT_NEAR(m.joints[0].Ep, 0.5e-4, 0.5e-4 / 600.0);
  EXPECT_NEAR(m.joints[0].max_abs_e, 0.01, 1e-6);  // not 0.5 (moving) nor 2 (faulted)

  TrackingMetricsOptions all{2 * kPi};
  all.state.reset();
  const TrackingMetrics every = compute_tracking_metrics(log, all);
  EXPECT_EQ(every.state, "all");
  EXPECT_EQ(every.rows_counted, 1201u);
  EXPECT_NEAR(every.window_end_s, 12.0, 1e-12);
  EXPECT_EQ(every.joints[0].max_abs_e, 2.0);
  EXPECT_GT(every.joints[0].Ep, 0.5);  // the faulted second is in the last period

  TrackingMetricsOptions moving{0.5};
  moving.state = 2;
  const TrackingMetrics m2 = compute_tracking_metrics(log, moving);
  EXPECT_EQ(m2.state, "moving");
  EXPECT_EQ(m2.rows_counted, 100u);
  EXPECT_EQ(m2.window_samples, 50u);  // (0.49, 0.99]
  EXPECT_DOUBLE_EQ(m2.joints[0].Ep, 0.25);
}

TEST(TrackingMetrics, NoRowInTheStateNamesWhatTheLogHolds) {
  TelemetryLog log = three_phase_log();
  TrackingMetricsOptions holding;
  holding.state = 1;
  EXPECT_THAT([&] { compute_tracking_metrics(log, holding); },
              ::testing::ThrowsMessage<TelemetryError>(::testing::StrEq(
                  "phases: no row in state holding (of 1201 rows: 100 moving, 1001 tracking, 100 "
                  "faulted)")));
  holding.state = 10;
  EXPECT_THROW(compute_tracking_metrics(log, holding), TelemetryError);
}

// A post-mortem holds well under a period: with allow_short_window its rows are the window.
TEST(TrackingMetrics, AShortWindowWhenAllowedIsEveryCountedRow) {
  const TelemetryLog log = make_log(1e-3, 0.5, 0.0, 0.0, 0.02);  // e1 = 0.02, 501 rows
  EXPECT_THROW(compute_tracking_metrics(log), TelemetryError);
  TrackingMetricsOptions options;
  options.allow_short_window = true;
  const TrackingMetrics m = compute_tracking_metrics(log, options);
  EXPECT_TRUE(m.short_window);
  EXPECT_EQ(m.window_samples, 501u);
  EXPECT_EQ(m.rows_counted, 501u);
  EXPECT_DOUBLE_EQ(m.window_start_s, 0.0);
  EXPECT_DOUBLE_EQ(m.window_end_s, 0.5);
  EXPECT_NEAR(m.joints[0].Ep, 0.02 * 0.02, 1e-15);
  // A log long enough is not short, allowed or not.
  EXPECT_FALSE(compute_tracking_metrics(make_log(1e-3, 7.0, 0.1, 0.1, 0.0), options).short_window);
}

TEST(TrackingMetrics, NonFiniteErrorShowsInTheResult) {
  TelemetryLog log = make_log(1e-2, 7.0, 0.1, 0.1, 0.0);
  std::vector<double> r(log.row(log.size() - 1).begin(), log.row(log.size() - 1).end());
  r[0] += 0.01;
  r[log.layout().index(Quantity::kQ, 0)] = std::nan("");
  log.append(r);
  const TrackingMetrics m = compute_tracking_metrics(log);
  EXPECT_TRUE(std::isnan(m.joints[0].Ep));
  EXPECT_TRUE(std::isnan(m.joints[0].max_abs_e));
  EXPECT_FALSE(std::isnan(m.joints[1].Ep));
}

}  // namespace
}  // namespace ctracc::telemetry
