// ctracc-scope's /metrics text against literal lines of the Prometheus text format (0.0.4): a
// histogram's buckets in seconds, cumulative, +Inf equal to _count; one series per state;
// label values escaped; a daemon that did not answer is ctracc_up 0 and nothing else of it.

#include "ctracc/scope/prometheus_text.hpp"

#include <gmock/gmock.h>

namespace ctracc::scope {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

nlohmann::json metrics_reply() {
  return nlohmann::json::parse(R"({
    "ok": true, "state": "holding", "uptime_s": 12.5, "ticks": 12500, "overruns": 3,
    "missed_periods": 7, "fault": null, "joints": ["shoulder", "el\"bow"],
    "reloads": {"applied": 2, "refused": 1},
    "bus": {"frames_sent": 100, "frames_received": 98, "malformed": 1, "errors": 4},
    "events_lost": 0,
    "log": {"rows": 12000, "dropped": 5},
    "faults_by_cause": {"velocity limit": 2, "emergency stop": 1},
    "histograms": {
      "wake": {"le_ns": [10000, 20000, 2000000], "cumulative": [3, 12000, 12490],
               "count": 12500, "sum_ns": 250000000.0},
      "compute": {"le_ns": [10000], "cumulative": [12500], "count": 12500, "sum_ns": 62500000.0}}
  })");
}

TEST(PrometheusText, HistogramsAreCumulativeBucketsInSeconds) {
  const nlohmann::json m = metrics_reply();
  const std::string t = prometheus_text(&m, {});
  EXPECT_THAT(t, HasSubstr("# TYPE ctracc_loop_wake_latency_seconds histogram\n"
                           "ctracc_loop_wake_latency_seconds_bucket{le=\"1e-05\"} 3\n"
                           "ctracc_loop_wake_latency_seconds_bucket{le=\"2e-05\"} 12000\n"
                           "ctracc_loop_wake_latency_seconds_bucket{le=\"0.002\"} 12490\n"
                           "ctracc_loop_wake_latency_seconds_bucket{le=\"+Inf\"} 12500\n"
                           "ctracc_loop_wake_latency_seconds_sum 0.25\n"
                           "ctracc_loop_wake_latency_seconds_count 12500\n"));
  EXPECT_THAT(t, HasSubstr("ctracc_loop_compute_seconds_sum 0.0625\n"));
}

TEST(PrometheusText, CountersGaugesAndOneSeriesPerStateAndCause) {
  const nlohmann::json m = metrics_reply();
  ScopeFigures f;
  f.tracking_error_rms_rad = {0.001, 0.25};
  f.window_s = 10;
  f.samples = 100;
  f.poll_failures = 2;
  const std::string t = prometheus_text(&m, f);
  EXPECT_THAT(t, HasSubstr("# HELP ctracc_up "));
  EXPECT_THAT(t, HasSubstr("# TYPE ctracc_up gauge\nctracc_up 1\n"));
  EXPECT_THAT(t,
              HasSubstr("# TYPE ctracc_loop_ticks_total counter\nctracc_loop_ticks_total 12500\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_loop_overruns_total 3\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_loop_missed_periods_total 7\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_uptime_seconds 12.5\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_scope_poll_failures_total 2\n"));
  EXPECT_THAT(t, HasSubstr("ctracc_state{state=\"disabled\"} 0\nctracc_state{state=\"holding\"} 1\n"
                           "ctracc_state{state=\"moving\"} 0\n"));
  EXPECT_THAT(t, HasSubstr("ctracc_state{state=\"teach\"} 0\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_fault_latched 0\n"));
  EXPECT_THAT(t, HasSubstr("ctracc_faults_total{cause=\"emergency stop\"} 1\n"
                           "ctracc_faults_total{cause=\"velocity limit\"} 2\n"));
  EXPECT_THAT(t, HasSubstr("ctracc_reloads_total{result=\"applied\"} 2\n"
                           "ctracc_reloads_total{result=\"refused\"} 1\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_bus_frames_sent_total 100\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_bus_frames_received_total 98\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_bus_malformed_frames_total 1\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_bus_errors_total 4\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_telemetry_rows_total 12000\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_telemetry_dropped_total 5\n"));
  // A joint name with a quote, escaped in the label value.
  EXPECT_THAT(t, HasSubstr("ctracc_joint_tracking_error_rms_radians{joint=\"shoulder\"} 0.001\n"
                           "ctracc_joint_tracking_error_rms_radians{joint=\"el\\\"bow\"} 0.25\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_scope_window_samples 100\n"));
  // Every line is a comment or `name{labels} value`, and the text ends with a line feed.
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.back(), '\n');
  std::size_t begin = 0;
  while (begin < t.size()) {
    const std::size_t end = t.find('\n', begin);
    const std::string line = t.substr(begin, end - begin);
    EXPECT_THAT(line,
                ::testing::MatchesRegex(
                    "# (HELP|TYPE) ctracc_[a-z_]+ .*|ctracc_[a-z_]+(\\{.*\\})? [-+0-9.eInfNa]+"))
        << line;
    begin = end + 1;
  }
}

TEST(PrometheusText, AFaultLatchedAndAnUnansweredDaemon) {
  nlohmann::json m = metrics_reply();
  m["state"] = "faulted";
  m["fault"] = {{"cause", "velocity limit"}};
  m["log"] = nullptr;
  std::string t = prometheus_text(&m, {});
  EXPECT_THAT(t, HasSubstr("ctracc_state{state=\"faulted\"} 1\n"));
  EXPECT_THAT(t, HasSubstr("ctracc_state{state=\"holding\"} 0\n"));
  EXPECT_THAT(t, HasSubstr("\nctracc_fault_latched 1\n"));
  EXPECT_THAT(t, Not(HasSubstr("ctracc_telemetry_rows_total")));  // no log file
  ScopeFigures f;
  f.poll_failures = 9;
  t = prometheus_text(nullptr, f);
  EXPECT_EQ(t,
            "# HELP ctracc_up 1 when ctracc-scope's last request to ctraccd was answered, else 0\n"
            "# TYPE ctracc_up gauge\n"
            "ctracc_up 0\n"
            "# HELP ctracc_scope_poll_failures_total requests of ctracc-scope to ctraccd's control "
            "socket that failed\n"
            "# TYPE ctracc_scope_poll_failures_total counter\n"
            "ctracc_scope_poll_failures_total 9\n");
}

TEST(PrometheusText, LabelValuesAreEscaped) {
  EXPECT_EQ(escape_label_value("a\\b\"c\nd"), "a\\\\b\\\"c\\nd");
  EXPECT_EQ(escape_label_value("joint1"), "joint1");
}

TEST(PrometheusText, AReplyWithoutItsFieldsIsAnError) {
  const nlohmann::json m = {{"ok", true}, {"state", "holding"}};
  EXPECT_THROW(prometheus_text(&m, {}), nlohmann::json::exception);
}

}  // namespace
}  // namespace ctracc::scope
