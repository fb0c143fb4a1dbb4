// The screen of `ctraccctl watch`, line by line, from status replies written out here: the
// effort bar's direction, scale and saturation mark, the fault banner, the cut to the terminal's
// width, and replies that lack fields.

#include "ctracc/app/watch_view.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace {

using ctracc::app::effort_bar;
using ctracc::app::render_watch;
using ctracc::app::render_watch_unreachable;
using ctracc::app::WatchViewOptions;
using nlohmann::json;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(EffortBar, FillsFromTheCentreTowardsTheSignOfTheTorque) {
  EXPECT_EQ(effort_bar(0.0, 100.0, 5), "[     |     ]");
  EXPECT_EQ(effort_bar(40.0, 100.0, 5), "[     |##   ]");
  EXPECT_EQ(effort_bar(-40.0, 100.0, 5), "[   ##|     ]");
  EXPECT_EQ(effort_bar(-100.0, 100.0, 5), "[!####|     ]");  // at the limit: saturated
  EXPECT_EQ(effort_bar(250.0, 100.0, 5), "[     |####!]");   // beyond it (a reaction's torque)
  EXPECT_EQ(effort_bar(99.0, 100.0, 5), "[     |#####]");    // nearly there, not at it
  EXPECT_EQ(effort_bar(0.5, 100.0, 5), "[     |#    ]");     // any torque shows
  EXPECT_EQ(effort_bar(-30.0, 100.0, 5), "[   ##|     ]");   // 1.5 cells round to 2
  EXPECT_EQ(effort_bar(5.0, 0.0, 3), "[   ?   ]");           // no limit known
  EXPECT_EQ(effort_bar(std::nan(""), 10.0, 3), "[   ?   ]");
  EXPECT_EQ(effort_bar(1.0, std::nan(""), 3), "[   ?   ]");
}

json tracking_status() {
  return json::parse(R"({
    "ok": true, "state": "tracking", "stopping": false, "config": "/etc/ctracc/ctracc.yaml",
    "uptime_s": 12.34, "rate_hz": 1000, "ticks": 12301, "loop_time_s": 12.301,
    "fault": null,
    "latency": {"wake_ns": {"p50": 37000, "p99": 80000, "p999": 133000, "max": 4550000,
                            "mean": 39700.0, "count": 12301},
                "compute_ns": {"p50": 20000, "p99": 34500, "p999": 90000, "max": 120000,
                               "mean": 21000.0, "count": 12301}},
    "limits": {"effort_limit_Nm": [250, 150]},
    "overruns": 1, "missed_periods": 4,
    "joints": ["joint1", "joint2"],
    "q": [0.400978, -0.2539], "dq": [0.1, 0.2],
    "qd": [0.401, -0.255], "tau": [-80.0, 150.0], "rho": [9.39, 9.39],
    "log": {"path": "/var/log/ctracc/telemetry.csv", "rows": 5004, "dropped": 0},
    "stream": null,
    "bus": {"frames_sent": 10020, "frames_received": 10022, "malformed": 0, "errors": 0,
            "drives": ["joint1: node 1, operation enabled", "joint2: node 2, operation enabled"]}
  })");
}

TEST(WatchView, TrackingScreenLineByLine) {
  WatchViewOptions options;
  options.width = 200;
  options.bar_cells = 5;
  const std::vector<std::string> lines = lines_of(render_watch(tracking_status(), options));
  ASSERT_EQ(lines.size(), 11u) << render_watch(tracking_status(), options);
  EXPECT_EQ(lines[0],
            "ctraccd  TRACKING   t = 12.301 s, 1000 Hz, up 12.3 s, config /etc/ctracc/ctracc.yaml");
  EXPECT_EQ(lines[1], "fault: none");
  EXPECT_EQ(lines[2],
            "joint       q rad     qd rad      e rad   tau N·m  -- effort ---     %        rho");
  // e = qd − q; τ1 = −80 of 250 N·m is −32 %: 1.6 cells of 5 round to 2, to the left;
  // τ2 = 150 of 150 is at the limit: the full right half, ending in '!'.
  EXPECT_EQ(lines[3],
            "joint1   0.400978   0.401000    2.2e-05    -80.00  [   ##|     ]   -32       9.39");
  EXPECT_EQ(lines[4],
            "joint2  -0.253900  -0.255000    -0.0011    150.00  [     |####!]   100       9.39");
  EXPECT_EQ(lines[5],
            "latency: wake p99 80.0 us (max 4.55 ms), compute p99 34.5 us (max 120.0 us)");
  EXPECT_EQ(lines[6], "overruns: 1 late tick, 4 periods missed");
  EXPECT_EQ(lines[7], "bus: 10020 frames sent, 10022 received, 0 malformed, 0 errors");
  EXPECT_EQ(lines[8], "  joint1: node 1, operation enabled");
  EXPECT_EQ(lines[9], "  joint2: node 2, operation enabled");
  EXPECT_EQ(lines[10], "log: /var/log/ctracc/telemetry.csv, 5004 rows, 0 dropped");
  // A stream shows once there has been one.
  json streaming = tracking_status();
  streaming["stream"] =
      json::parse(R"({"session": 3, "active": true, "applied_sequence": 1200, "ended": "none"})");
  const std::vector<std::string> with_stream = lines_of(render_watch(streaming, options));
  ASSERT_EQ(with_stream.size(), 12u);
  EXPECT_EQ(with_stream[11], "stream: session 3, active, setpoint 1200, last end none");
  streaming["stream"]["session"] = 0;
  EXPECT_EQ(lines_of(render_watch(streaming, options)).size(), 11u);
}

TEST(WatchView, AFaultIsABannerAndAStopIsSaid) {
  json status = tracking_status();
  status["state"] = "faulted";
  status["stopping"] = true;
  status["fault"] = json::parse(
      R"({"cause": "velocity limit", "joint": 2, "value": 11.0, "limit": 10.0,
          "tick": 5013, "time_s": 5.017})");
  WatchViewOptions plain;
  plain.width = 200;
  const std::vector<std::string> lines = lines_of(render_watch(status, plain));
  EXPECT_EQ(lines[0].rfind("ctraccd  FAULTED (STOP)   t = 12.301 s", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("FAULT: velocity limit on joint 2 (joint2)", 0), 0u) << lines[1];
  // In colour: the state in bold, the banner white on red, each reset after.
  WatchViewOptions color = plain;
  color.color = true;
  const std::vector<std::string> colored = lines_of(render_watch(status, color));
  EXPECT_EQ(colored[0].rfind("ctraccd  \x1b[1mFAULTED (STOP)\x1b[0m   t = ", 0), 0u) << colored[0];
  EXPECT_EQ(colored[1].rfind("\x1b[1;37;41mFAULT: velocity limit", 0), 0u) << colored[1];
  EXPECT_EQ(colored[1].substr(colored[1].size() - 4), "\x1b[0m");
}

// Lines are cut to the width (counting a UTF-8 character once and an escape sequence not at all),
// so that a terminal never wraps them and the screen keeps its shape.
TEST(WatchView, LinesAreCutToTheWidth) {
  WatchViewOptions narrow;
  narrow.width = 40;
  for (const std::string& line : lines_of(render_watch(tracking_status(), narrow))) {
    std::size_t columns = 0;
    for (const char c : line) columns += (static_cast<unsigned char>(c) & 0xc0) != 0x80 ? 1 : 0;
    EXPECT_LE(columns, 40u) << line;
  }
  const std::vector<std::string> lines = lines_of(render_watch(tracking_status(), narrow));
  EXPECT_EQ(lines[2], "joint       q rad     qd rad      e rad ");
  EXPECT_EQ(lines[3], "joint1   0.400978   0.401000    2.2e-05 ");
  WatchViewOptions color = narrow;
  color.color = true;
  {  // a banner cut short keeps its colour reset
    json status = tracking_status();
    status["fault"] = json::parse(R"({"cause": "emergency stop", "tick": 5013, "time_s": 5.017})");
    const std::vector<std::string> c = lines_of(render_watch(status, color));
    EXPECT_EQ(c[1].rfind("\x1b[1;37;41m", 0), 0u);
    EXPECT_EQ(c[1].substr(c[1].size() - 4), "\x1b[0m") << c[1];
  }
}

// A reply with fields missing or of another type (an older or newer daemon) shows "-", never
// throws.
TEST(WatchView, MissingOrOddFieldsShowAsADash) {
  WatchViewOptions options;
  options.width = 200;
  options.bar_cells = 3;
  const std::vector<std::string> lines =
      lines_of(render_watch(json::parse(R"({"ok": true, "joints": ["a"], "q": ["x"]})"), options));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "ctraccd  -   t = - s");
  EXPECT_EQ(lines[3],
            "a               -          -          -         -  [   ?   ]     -          -");
  EXPECT_EQ(lines[4], "latency: wake -, compute -");
  for (const json& odd : {json(), json(3), json::array(), json("text"),
                          json::parse(R"({"state": 3, "q": {"a": 1}, "bus": [], "log": 5})")}) {
    EXPECT_NO_THROW(render_watch(odd, options)) << odd.dump();
  }
}

TEST(WatchView, UnreachableSaysWhyAndThatItKeepsTrying) {
  WatchViewOptions options;
  const std::vector<std::string> lines = lines_of(render_watch_unreachable(
      "ctraccd is not running: no control socket at /run/x.sock", options));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "ctraccd  NOT REACHABLE");
  EXPECT_EQ(lines[1], "ctraccd is not running: no control socket at /run/x.sock");
  EXPECT_EQ(lines[2], "watch keeps trying (Ctrl-C to quit)");
}

}  // namespace
