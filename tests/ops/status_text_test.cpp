// The renderers of ctraccctl against replies written out by hand from the protocol in
// docs/OPERATIONS.md.

#include "ctracc/app/status_text.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace ctracc::app {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using nlohmann::json;

const json kStatus = json::parse(R"({
  "ok": true, "state": "faulted", "config": "/etc/ctracc/ctracc.yaml", "uptime_s": 3723.4,
  "rate_hz": 1000, "ticks": 3723412, "loop_time_s": 3720.5,
  "fault": {"cause": "position limit", "joint": 2, "value": 1.62, "limit": 1.57, "code": 0,
            "tick": 12345, "time_s": 12.345},
  "latency": {"wake_ns": {"p50": 12100, "p99": 35000, "p999": 48200, "max": 80300,
                          "mean": 13012.5, "count": 3723412},
              "compute_ns": {"p50": 850, "p99": 1500, "p999": 2100, "max": 4200000,
                             "mean": 900.0, "count": 3723412}},
  "overruns": 3, "missed_periods": 1,
  "joints": ["joint1", "joint2"], "q": [0.5, -0.25], "qd": [0.5, -0.2], "tau": [12.5, -3.0],
  "rho": [1.234567, 1.234567],
  "log": {"path": "/var/log/ctracc/telemetry.csv", "rows": 123456, "dropped": 0},
  "bus": {"frames_sent": 7446824, "frames_received": 7446820, "malformed": 0, "errors": 2}
})");

TEST(StatusText, RendersTheWholeSchema) {
  const std::string expected =
      "state:        faulted\n"
      "config:       /etc/ctracc/ctracc.yaml\n"
      "uptime:       1 h 2 min 3 s (3723 s)\n"
      "rate:         1000 Hz\n"
      "ticks:        3723412\n"
      "loop time:    3720.500 s\n"
      "fault:        position limit on joint 2 (joint2): value 1.62, limit 1.57, at tick 12345 "
      "(t = 12.345 s)\n"
      "wake latency: p50 12.1 us  p99 35.0 us  p99.9 48.2 us  max 80.3 us  (mean 13.0 us, "
      "3723412 samples)\n"
      "compute time: p50 850 ns  p99 1.5 us  p99.9 2.1 us  max 4.20 ms  (mean 900 ns, 3723412 "
      "samples)\n"
      "overruns:     3 ticks late, 1 periods missed\n"
      "joints:           joint1     joint2\n"
      "  q:                 0.5      -0.25\n"
      "  qd:                0.5       -0.2\n"
      "  tau:              12.5         -3\n"
      "  rho:           1.23457    1.23457\n"
      "log:          /var/log/ctracc/telemetry.csv, 123456 rows, 0 dropped\n"
      "bus:          frames sent 7446824, received 7446820, malformed 0, errors 2\n";
  EXPECT_EQ(render_status(kStatus), expected);
}

TEST(StatusText, ShowsFieldsItDoesNotKnowAndToleratesMissingOnes) {
  json reply = {{"ok", true},
                {"state", "tracking"},
                {"rho", {0.5, 0.25, 0.125}},
                {"saturated_ticks", {0, 4, 0}},
                {"theta", {{"restored", true}, {"file", "/var/lib/ctracc/theta.json"}}},
                {"version", "0.1.0"},
                {"bus", {{"frames_sent", 3}, {"retries", 1}}},
                {"log", nullptr}};
  const std::string text = render_status(reply);
  EXPECT_THAT(text, HasSubstr("state:             tracking\n"));
  // Without "joints" the columns are numbered; any per-joint vector joins the table.
  EXPECT_THAT(text, HasSubstr("joints:                     1          2          3\n")) << text;
  EXPECT_THAT(text, HasSubstr("  rho:                    0.5       0.25      0.125\n")) << text;
  EXPECT_THAT(text, HasSubstr("  saturated_ticks:          0          4          0\n")) << text;
  EXPECT_THAT(text, HasSubstr("theta.file:        /var/lib/ctracc/theta.json\n")) << text;
  EXPECT_THAT(text, HasSubstr("theta.restored:    yes\n"));
  EXPECT_THAT(text, HasSubstr("version:           0.1.0\n"));
  EXPECT_THAT(text, HasSubstr("bus:               frames sent 3, retries 1\n"));
  EXPECT_THAT(text, HasSubstr("log:               off\n"));
  EXPECT_THAT(text, Not(HasSubstr("ok")));

  EXPECT_EQ(render_status(json{{"ok", true}}), "");
  EXPECT_EQ(render_status(json{{"ok", true}, {"fault", nullptr}}), "fault: none\n");
}

TEST(StatusText, DescribesFaults) {
  EXPECT_EQ(describe_fault(nullptr), "none");
  EXPECT_EQ(describe_fault(json::parse(R"({"cause": "stale feedback", "joint": 1, "value": 12,
                                           "limit": 10, "code": 0, "tick": 99})")),
            "stale feedback on joint 1: value 12, limit 10, at tick 99");
  EXPECT_EQ(describe_fault(json::parse(R"({"cause": "drive fault", "joint": 3, "code": 33296,
                                           "time_s": 1.5})"),
                           json{"a", "b", "c"}),
            "drive fault on joint 3 (c): code 0x8210, at t = 1.500 s");
  EXPECT_EQ(describe_fault(json::parse(R"({"cause": "emergency stop", "joint": null,
                                           "detail": "operator"})")),
            "emergency stop, detail operator");
  // The daemon's estop: value and limit 0 mean "no value".
  EXPECT_EQ(describe_fault(json::parse(R"({"cause": "emergency stop", "joint": null, "value": 0,
                                           "limit": 0, "code": 0, "tick": 5013, "time_s": 5.017})")),
            "emergency stop: at tick 5013 (t = 5.017 s)");
  EXPECT_EQ(describe_fault(json::parse(R"({"cause": "position limit", "value": 0, "limit": 0.5})")),
            "position limit: value 0, limit 0.5");
  // A joint number outside the names is shown without a name.
  EXPECT_EQ(describe_fault(json{{"cause", "x"}, {"joint", 5}}, json{"a"}), "x on joint 5");
}

TEST(StatusText, DurationsInTheirUnit) {
  EXPECT_EQ(format_duration_ns(0), "0 ns");
  EXPECT_EQ(format_duration_ns(999), "999 ns");
  EXPECT_EQ(format_duration_ns(1000), "1.0 us");
  EXPECT_EQ(format_duration_ns(12345), "12.3 us");
  EXPECT_EQ(format_duration_ns(999949), "999.9 us");
  EXPECT_EQ(format_duration_ns(1e6), "1.00 ms");
  EXPECT_EQ(format_duration_ns(2.5e9), "2.50 s");
  EXPECT_EQ(format_duration_ns(std::numeric_limits<double>::infinity()), "inf ns");
}

TEST(StatusText, CommandReplies) {
  EXPECT_EQ(render_command_reply("enable", json::parse(R"({"ok":true,"state":"approach",
                                                          "approach_s":2.5})")),
            "enable: ok, state approach, approach move 2.50 s");
  EXPECT_EQ(render_command_reply("play", json::parse(R"({"ok":true,"state":"moving",
                                  "approach_s":1.25,"trajectory_s":4.0,"file":"/tmp/a.csv"})")),
            "play: ok, state moving, approach move 1.25 s, then the trajectory 4.00 s, "
            "file /tmp/a.csv");
  EXPECT_EQ(render_command_reply("track", json::parse(R"({"ok":true,"state":"moving",
                                  "approach_s":0.5,"trajectory_s":null})")),
            "track: ok, state moving, approach move 0.50 s, then the trajectory until hold, "
            "disable or a stop");
  EXPECT_EQ(render_command_reply("reload", json::parse(R"({"ok":true,"command":"reload",
                                                          "config":"/etc/ctracc/ctracc.yaml"})")),
            "reload: ok, config /etc/ctracc/ctracc.yaml");
  EXPECT_EQ(render_command_reply("reset", json::parse(R"({"ok":true,"state":"disabled",
                                                         "cleared":"position limit"})")),
            "reset: ok, state disabled, cleared position limit");
}

TEST(StatusText, DumpAsCsv) {
  const json reply = json::parse(R"({"ok": true,
      "fault": {"cause": "position limit", "joint": 1},
      "columns": ["t", "qd1", "q1", "dqd1", "dq1", "tau1", "rho1", "state", "tau_req1"],
      "rows": [[0.001, 0.1, 0.1, 0, -0.2, 5, 0.5, "tracking", 5],
               [0.002, null, 0.30000000000000004, 0, 1e-300, 0, 0.5, "moving", -1.5e10]]})");
  std::ostringstream out;
  EXPECT_EQ(write_dump_csv(reply, out), 2u);
  EXPECT_EQ(out.str(),
            "t,qd1,q1,dqd1,dq1,tau1,rho1,state,tau_req1\n"
            "0.001,0.1,0.1,0,-0.2,5,0.5,tracking,5\n"
            "0.002,nan,0.30000000000000004,0,1e-300,0,0.5,moving,-15000000000\n");
  // Every value reads back exactly.
  std::istringstream back(out.str());
  std::string header, line;
  std::getline(back, header);
  std::getline(back, line);
  std::getline(back, line);
  EXPECT_EQ(std::stod(line.substr(10, 19)), 0.30000000000000004);

  std::ostringstream empty;
  EXPECT_EQ(write_dump_csv(json{{"ok", true}, {"columns", {"t"}}, {"rows", json::array()}}, empty),
            0u);
  EXPECT_EQ(empty.str(), "t\n");
}

TEST(StatusText, MisshapenDumpsAreRefusedBeforeWritingAnything) {
  const json cases[] = {
      json{{"ok", true}},
      json{{"ok", true}, {"columns", json::array()}},
      json{{"ok", true}, {"columns", {"t", 3}}},
      json{{"ok", true}, {"columns", {"t", "q1"}}, {"rows", {{0.0}}}},
      json{{"ok", true}, {"columns", {"t"}}, {"rows", {{"x,y"}}}},
      json{{"ok", true}, {"columns", {"t"}}, {"rows", {{"Tracking"}}}},
      json{{"ok", true}, {"columns", {"t"}}, {"rows", {{""}}}},
      json{{"ok", true}, {"columns", {"t"}}, {"rows", {{"holding\n"}}}},
      json{{"ok", true}, {"columns", {"t"}}, {"rows", 3}},
  };
  for (const json& reply : cases) {
    std::ostringstream out;
    EXPECT_THROW(write_dump_csv(reply, out), ReplyFormatError) << reply.dump();
    EXPECT_EQ(out.str(), "") << reply.dump();
  }
}

}  // namespace
}  // namespace ctracc::app
