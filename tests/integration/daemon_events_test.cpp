// Events as an operator finds them (docs/OPERATIONS.md, "Events"): ctraccd on the sim HAL,
// commands through the control socket and through ctraccctl; then `events` lists the state
// changes, the latched fault with its cause, the commands with the uid and pid the kernel gave
// the socket (not what a client claims), and the reloads, in order; stderr carries the same
// lines as they happen; `ctraccctl events --follow` prints new ones until the daemon ends.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <sstream>
#include <string>
#include <thread>

#include "../app/run_command.hpp"
#include "daemon_process.hpp"
#include "daemon_yaml.hpp"
#include "motion_daemon.hpp"

namespace {

using ::testing::HasSubstr;

using Daemon = ctracc::test::MotionDaemon;
using ctracc::test::DaemonYaml;
using nlohmann::json;

std::string ctraccctl(const Daemon& d, const std::string& args) {
  return ctracc::test::run_command(std::string(CTRACC_BINARY_DIR "/src/app/ctraccctl --socket ") +
                                   d.process.socket_path() + " " + args)
      .out;
}

// The events' messages, one a line, "event: message".
std::vector<json> events_of(const Daemon& d) {
  const json reply = d.request({{"cmd", "events"}, {"max", 1000}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_EQ(reply["lost"], 0);
  return reply["events"].get<std::vector<json>>();
}

std::size_t find_event(const std::vector<json>& events, const std::string& event,
                       const std::string& text, std::size_t from = 0) {
  for (std::size_t k = from; k < events.size(); ++k) {
    if (events[k]["event"] == event &&
        events[k]["message"].get<std::string>().find(text) != std::string::npos)
      return k;
  }
  return events.size();
}

TEST(DaemonEvents, StateChangesFaultsCommandsAndReloadsAreLoggedInOrder) {
  DaemonYaml y;
  y.friction_and_disturbance = false;
  Daemon d("events", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  // A client that claims to be someone else: the kernel's credentials win.
  ASSERT_EQ(d.request({{"cmd", "enable"}, {"peer", {{"uid", 4242}, {"pid", 1}}}})["state"],
            "holding");
  ASSERT_EQ(d.process.command("estop")["state"], "faulted");
  ASSERT_EQ(d.move({0.1, 0.1})["ok"], false);  // refused: faulted
  ASSERT_EQ(d.process.command("reset")["state"], "disabled");
  // A reload that changes a key needing a restart: refused, and said so.
  DaemonYaml changed = y;
  changed.stop_ramp_s = 0.3;
  ctracc::test::write_daemon_yaml(d.dir + "/ctracc.yaml", changed);
  EXPECT_EQ(d.process.command("reload")["ok"], false);  // recording it drains the loop's ring

  const std::vector<json> ev = events_of(d);
  const std::string uid = std::to_string(::getuid());
  const std::string pid = std::to_string(::getpid());
  const std::size_t enabled = find_event(ev, "state", "state disabled -> holding");
  const std::size_t enable_cmd =
      find_event(ev, "command", "enable from uid " + uid + " (pid " + pid + "): ok, state holding");
  const std::size_t fault = find_event(ev, "fault", "fault latched: emergency stop");
  const std::size_t faulted = find_event(ev, "state", "state holding -> faulted");
  const std::size_t move = find_event(ev, "command", "move from uid " + uid);
  const std::size_t reset = find_event(ev, "state", "state faulted -> disabled");
  const std::size_t reload =
      find_event(ev, "reload", "reload refused, the running configuration stays");
  ASSERT_LT(enabled, ev.size()) << json(ev).dump(1);
  ASSERT_LT(enable_cmd, ev.size()) << json(ev).dump(1);
  ASSERT_LT(fault, ev.size()) << json(ev).dump(1);
  ASSERT_LT(faulted, ev.size());
  ASSERT_LT(move, ev.size());
  ASSERT_LT(reset, ev.size());
  ASSERT_LT(reload, ev.size()) << json(ev).dump(1);
  // The loop's change is logged before the command's reply comes back; the fault before the
  // state it leads to; and so on, in the order they happened.
  EXPECT_LT(enabled, enable_cmd);
  EXPECT_LT(enable_cmd, fault);
  EXPECT_LT(fault, faulted);
  EXPECT_LT(faulted, move);
  EXPECT_LT(move, reset);
  EXPECT_LT(reset, reload);
  for (std::size_t k = 1; k < ev.size(); ++k)
    EXPECT_EQ(ev[k]["sequence"].get<std::uint64_t>(),
              ev[k - 1]["sequence"].get<std::uint64_t>() + 1);
  // Structured fields, as the journal gets them (CTRACC_ prefixed there).
  EXPECT_EQ(ev[fault]["fields"]["CAUSE"], "emergency stop");
  EXPECT_EQ(ev[fault]["priority"], 3);
  EXPECT_EQ(ev[faulted]["fields"]["FROM_STATE"], "holding");
  EXPECT_EQ(ev[faulted]["fields"]["STATE"], "faulted");
  EXPECT_EQ(ev[enable_cmd]["fields"]["UID"], uid);
  EXPECT_EQ(ev[enable_cmd]["fields"]["PID"], pid);
  EXPECT_EQ(ev[move]["fields"]["OK"], "false");
  EXPECT_EQ(ev[move]["fields"]["ERROR"], "cannot move while faulted (reset first)");
  EXPECT_THAT(ev[reload]["fields"]["ERROR"].get<std::string>(), HasSubstr("loop.stop_ramp_s"));
  // Statuses are no events.
  EXPECT_EQ(find_event(ev, "command", "status from"), ev.size());

  // ctraccctl: the last N, one a line, with the time first.
  const std::string last2 = ctraccctl(d, "events --last 2");
  EXPECT_EQ(std::count(last2.begin(), last2.end(), '\n'), 2) << last2;
  EXPECT_EQ(last2.substr(4, 1), "-") << last2;  // 2026-12-18T...
  const std::string all = ctraccctl(d, "events --last 1000");
  EXPECT_THAT(all, HasSubstr("Z reload: reload refused"));
  EXPECT_THAT(all, HasSubstr("Z fault: fault latched: emergency stop"));

  // --follow prints what happens next, and ends when the daemon does.
  const std::string follow_out = d.dir + "/follow.txt";
  const std::string follow = std::string(CTRACC_BINARY_DIR "/src/app/ctraccctl --socket ") +
                             d.process.socket_path() + " events --last 1 --follow > " + follow_out +
                             " 2>&1 &";
  ASSERT_EQ(std::system(follow.c_str()), 0);
  // Polls the follower's output against a deadline until it holds `text`.
  const auto followed_has = [&](const std::string& text) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (ctracc::test::read_whole_file(follow_out).find(text) == std::string::npos) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  };
  ASSERT_TRUE(followed_has("Z "));  // its --last 1 is printed: it is following
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  ASSERT_EQ(d.process.command("disable")["ok"], true);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 10));
  EXPECT_TRUE(followed_has("state: state disabling -> disabled"));
  d.process.signal(SIGTERM);
  ASSERT_EQ(d.process.wait_exit(60), 0);
  const std::string followed = ctracc::test::read_whole_file(follow_out);
  EXPECT_THAT(followed, HasSubstr("state: state disabled -> holding"));
  EXPECT_THAT(followed, HasSubstr("command: enable from uid"));
  EXPECT_THAT(followed, HasSubstr("state: state holding -> disabling"));
  EXPECT_THAT(followed, HasSubstr("state: state disabling -> disabled"));
  EXPECT_THAT(followed, HasSubstr("command: disable from uid"));
  // And the daemon's stderr had every event as it happened.
  const std::string err = d.process.file("stderr.txt");
  EXPECT_THAT(err, HasSubstr("fault: fault latched: emergency stop"));
  EXPECT_THAT(err, HasSubstr("command: estop from uid " + uid));
}

}  // namespace

namespace {

// `ctraccctl subscribe`: the loop's state every interval and the events as they happen, as JSON
// lines, on one connection, while the daemon is commanded from another.
TEST(DaemonEvents, ASubscriptionStreamsSamplesAndEventsAsTheyHappen) {
  DaemonYaml y;
  y.friction_and_disturbance = false;
  Daemon d("subscribe", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  const std::string out = d.dir + "/subscription.jsonl";
  ctracc::test::ChildProcess subscriber(
      {CTRACC_BINARY_DIR "/src/app/ctraccctl", "--socket", d.process.socket_path(), "subscribe",
       "--interval", "0.05", "--count", "30"},
      out, d.dir + "/subscription_err.txt");
  // Once the subscription's first sample is there, enable and estop.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (ctracc::test::ChildProcess::read_text(out).find("\"sample\"") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  ASSERT_EQ(d.process.command("estop")["state"], "faulted");
  ASSERT_EQ(subscriber.wait_exit(30), 0) << subscriber.err();
  std::vector<json> samples, events;
  std::istringstream lines(ctracc::test::ChildProcess::read_text(out));
  for (std::string line; std::getline(lines, line);) {
    const json m = json::parse(line);
    if (m.contains("sample")) samples.push_back(m["sample"]);
    if (m.contains("event")) events.push_back(m["event"]);
    EXPECT_FALSE(m.contains("ok")) << line;  // pushes are never replies
  }
  ASSERT_EQ(samples.size(), 30u);
  // Ticks increase; consecutive samples about an interval apart on the loop's clock (50 ticks
  // at 1 kHz, give or take the server's scheduling).
  for (std::size_t k = 1; k < samples.size(); ++k) {
    EXPECT_GT(samples[k]["tick"].get<std::uint64_t>(), samples[k - 1]["tick"].get<std::uint64_t>());
    const double dt =
        samples[k]["loop_time_s"].get<double>() - samples[k - 1]["loop_time_s"].get<double>();
    EXPECT_GT(dt, 0.02) << k;
    EXPECT_LT(dt, 0.5) << k;
    EXPECT_EQ(samples[k]["q"].size(), 2u);
  }
  EXPECT_EQ(samples.front()["state"], "disabled");
  EXPECT_EQ(samples.back()["state"], "faulted");
  EXPECT_EQ(samples.back()["fault"], "emergency stop");
  // The events after the subscription began, in order: holding, the enable, the fault...
  ASSERT_FALSE(events.empty());
  for (std::size_t k = 1; k < events.size(); ++k)
    EXPECT_EQ(events[k]["sequence"].get<int>(), events[k - 1]["sequence"].get<int>() + 1);
  const auto has = [&](const std::string& event, const std::string& text) {
    return std::any_of(events.begin(), events.end(), [&](const json& e) {
      return e["event"] == event && e["message"].get<std::string>().find(text) != std::string::npos;
    });
  };
  EXPECT_TRUE(has("state", "state disabled -> holding"));
  EXPECT_TRUE(has("command", "enable from uid"));
  EXPECT_TRUE(has("fault", "fault latched: emergency stop"));
  // Nothing from before the subscription (a loop event still in the loop's ring when it began,
  // such as the first overruns report, counts as before): every loop event is at most an
  // interval before the first sample.
  for (const json& e : events) {
    if (!e["fields"].contains("LOOP_TIME_S")) continue;
    EXPECT_GE(std::stod(e["fields"]["LOOP_TIME_S"].get<std::string>()),
              samples.front()["loop_time_s"].get<double>() - 0.06)
        << e.dump();
  }
  // A bad interval is refused with the reason.
  const auto bad = d.request({{"cmd", "subscribe"}, {"interval_s", 0.001}});
  EXPECT_EQ(bad["error"], "subscribe: interval_s must be a number in [0.01, 10] (s)");
}

}  // namespace
