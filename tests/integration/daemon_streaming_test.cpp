// Setpoint streaming as an application uses it (docs/STREAMING.md), on the sim HAL: ctraccd as
// a process, the C++ client library and the Python client as the applications. A circle-like
// motion streamed at 1 kHz and at 100 Hz is tracked; a stalled stream decelerates to hold with
// a logged event and no fault; setpoints that jump, leave the limits or start away from the
// hold are refused with their reason and the arm holds; a second client is refused; a move
// takes over from a stream; a stream cannot start unless holding.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <regex>
#include <thread>
#include <utility>
#include <vector>

#include "../app/run_command.hpp"
#include "circle_motion.hpp"
#include "ctracc/client/stream_client.hpp"
#include "daemon_process.hpp"
#include "daemon_yaml.hpp"

namespace {

using ctracc::client::ArmState;
using ctracc::client::StateMessage;
using ctracc::client::StreamClient;
using ctracc::client::StreamStatus;
using ctracc::test::DaemonProcess;
using ctracc::test::DaemonYaml;
using nlohmann::json;
using testing::HasSubstr;

std::string temp_dir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/ctraccd_stream_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The streams below run under the sanitizers too, on a loaded machine, where a reply can take
// a few ms: a 50 ms delay (timeout 50 ms + 3 intervals) keeps a lock-step client at 1 kHz on
// time; the default 15 ms is for a real-time client.
constexpr double kDelay = 0.05;
constexpr double kLoopPeriod_s = 0.001;  // loop.rate_hz 1000 (DaemonYaml)
const std::string kStreamingSection = "streaming:\n  delay_s: 0.05\n";
// The continuous streams (the circle, the Python client) ride out the test process being
// descheduled on a loaded machine: under ctest -j4 beside a fuzzer it sent nothing for 145 ms,
// and the 50 ms delay's 53 ms timeout ended the stream. 250 ms of delay, and the queue that
// holds 250 ms of 1 kHz setpoints twice over (streaming.queue_records).
constexpr double kContinuousDelay = 0.25;
const std::string kContinuousStreamingSection =
    "streaming:\n  delay_s: 0.25\n  queue_records: 512\n";

struct Daemon {
  explicit Daemon(const std::string& name, const DaemonYaml& y = {})
      : dir(temp_dir(name)),
        process((ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", y), dir + "/ctracc.yaml"),
                dir) {
    EXPECT_TRUE(process.wait_for_state("disabled", 30)) << process.file("stderr.txt");
  }
  std::string stream_path() const { return process.socket_path() + ".stream"; }
  void enable() const { ASSERT_EQ(process.command("enable")["state"], "holding"); }
  std::string dir;
  DaemonProcess process;
};

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t t_ns) {
  const timespec ts{static_cast<time_t>(t_ns / 1'000'000'000),
                    static_cast<long>(t_ns % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

struct StreamResult {
  std::size_t sent = 0;
  std::string refusal;        // empty: none
  double max_q_error = 0.0;   // |q measured - q sent|, rad, over the replies
  double max_qd_lag = 0.0;    // |q_d of the reply - q sent|, rad
  double max_tracking = 0.0;  // |q - q_d| within one reply, rad
  // How far the loop's clock fell behind the client's, s: the setpoint's time since the first
  // less the loop time of the tick that took it since the first's tick (overruns on a loaded
  // machine).
  double max_clock_slip_s = 0.0;
  // max over the replies of max_qd_lag less the lag the reply's own tick explains (below), rad.
  double max_lag_beyond_expected = -1.0;
  bool streaming_seen = false;
};

// Streams the example's circle (radius r, period T) for `duration_s` at `rate_hz`, each
// setpoint stamped with its deadline (the client's own clock), from the hold position q_d.
// It sends ahead of the replies (a lock-step client at the loop's rate waits a tick for each)
// and takes the replies as they come; each reply is compared with the setpoint it answers.
StreamResult stream_circle(StreamClient& client, double rate_hz, double duration_s,
                           double radius = 0.2, double period = 2.0, double delay_s = kDelay) {
  StreamResult r;
  const std::vector<double> start = client.initial_state().qd;
  std::vector<double> q(start.size()), dq(start.size());
  std::vector<std::vector<double>> sent;  // by sequence - 1
  const auto step_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  const std::int64_t t0 = now_ns();
  const auto samples = static_cast<std::size_t>(duration_s * rate_hz);
  std::uint64_t answered = 0;
  double first_loop_time_s = 0.0;  // of the tick that took the first setpoint
  // The circle's speed is at most 6.6 r / T per joint (rad/s).
  const double max_speed = 6.6 * radius / period;
  const auto take = [&](const StateMessage& s) {
    if (s.status == StreamStatus::kRefused) {
      r.refusal = s.reason;
      return false;
    }
    EXPECT_EQ(s.applied_sequence, answered + 1);  // in order, one reply per setpoint
    answered = s.applied_sequence;
    r.streaming_seen = r.streaming_seen || s.state == ArmState::kStreaming;
    if (answered == 1) first_loop_time_s = s.loop_time_s;
    // The reference runs on the loop's clock, delay_s behind the setpoints: the reply's q_d is
    // the circle at (loop time since the first setpoint's tick) − delay_s, and the setpoint it
    // answers is the circle at its own time, `slip` + delay_s later (and one tick, which of two
    // ticks took the first setpoint).
    const double setpoint_time_s = static_cast<double>(answered - 1) / rate_hz;
    const double slip_s = setpoint_time_s - (s.loop_time_s - first_loop_time_s);
    r.max_clock_slip_s = std::max(r.max_clock_slip_s, slip_s);
    const double explained = max_speed * (delay_s + std::max(slip_s, 0.0) + kLoopPeriod_s);
    const std::vector<double>& setpoint = sent.at(answered - 1);
    for (std::size_t j = 0; j < setpoint.size(); ++j) {
      const double lag = std::abs(s.qd[j] - setpoint[j]);
      r.max_q_error = std::max(r.max_q_error, std::abs(s.q[j] - setpoint[j]));
      r.max_qd_lag = std::max(r.max_qd_lag, lag);
      r.max_lag_beyond_expected = std::max(r.max_lag_beyond_expected, lag - explained);
      r.max_tracking = std::max(r.max_tracking, std::abs(s.q[j] - s.qd[j]));
    }
    return true;
  };
  for (std::size_t k = 0; k < samples; ++k) {
    const std::int64_t t = t0 + static_cast<std::int64_t>(k) * step_ns;
    sleep_until_ns(t);
    ctracc::client::examples::circle_motion(static_cast<double>(k) / rate_hz, start, radius, period,
                                            q, dq);
    sent.push_back(q);
    client.send(t, q, dq);
    ++r.sent;
    while (const std::optional<StateMessage> s = client.receive_ready())
      if (!take(*s)) return r;
  }
  while (answered < client.last_sequence())
    if (!take(client.receive(std::chrono::milliseconds(1000)))) return r;
  return r;
}

TEST(DaemonStreaming, ACircleStreamedAt1kHzAnd100HzIsTracked) {
  DaemonYaml y;
  y.friction_and_disturbance = false;  // the arm under gravity, the nominal model off the plant
  y.extra_sections = kContinuousStreamingSection;
  // The subject is the stream's tracking, not the guard: an ASan daemon beside two other
  // sanitized tests on 2 cores missed periods mid-circle (the simulated arm ran on held
  // torques) and latched the guard's 4 rad/s velocity limit at 4.04, where the circle moves at
  // 0.66 rad/s at most. The tracking bounds below still hold the arm to the circle.
  y.velocity_limit_rad_s = "[20, 20]";
  Daemon d("circle", y);
  d.enable();
  for (const double rate : {1000.0, 100.0}) {
    StreamClient client(d.stream_path());
    EXPECT_EQ(client.initial_state().status, StreamStatus::kWaiting);
    EXPECT_EQ(client.initial_state().state, ArmState::kHolding);
    const StreamResult r = stream_circle(client, rate, 3.0, 0.2, 2.0, kContinuousDelay);
    EXPECT_EQ(r.refusal, "") << rate << " Hz";
    EXPECT_EQ(r.sent, static_cast<std::size_t>(3 * rate));
    EXPECT_TRUE(r.streaming_seen);
    // The circle's speed is at most 6.6 r / T = 0.66 rad/s, and the reference follows the
    // setpoints kContinuousDelay behind their time stamps on the loop's clock (streaming.delay_s;
    // docs/STREAMING.md): the reply's q_d, from the tick that took the setpoint, lags it by at
    // most 0.66 rad/s × 250 ms, and by 0.66 rad/s times what the loop's clock slipped by then
    // (overruns on a loaded machine; 8.7 ms seen under ctest -j4), which each reply's loop time
    // tells (stream_circle). The arm follows the reference within the law's tracking error (a
    // fraction of a mrad idle at kp 40000 with the nominal model off the plant; 16 mrad seen
    // beside a build).
    EXPECT_LE(r.max_lag_beyond_expected, 0.0) << rate << " Hz";
    // It does lag by the delay (the chord of a quarter of a second of the circle, 0.15 rad).
    EXPECT_GT(r.max_qd_lag, 0.66 * kContinuousDelay * 0.5) << rate << " Hz";
    EXPECT_LT(r.max_tracking, 0.03) << rate << " Hz";
    EXPECT_LT(r.max_q_error, r.max_qd_lag + r.max_tracking + 1e-9) << rate << " Hz";
    std::printf(
        "[ streaming %4.0f Hz ] %zu setpoints: max |qd - q_sent| %.5f rad, max |q - qd| "
        "%.5f rad, max |q - q_sent| %.5f rad, loop clock slipped %.1f ms at most\n",
        rate, r.sent, r.max_qd_lag, r.max_tracking, r.max_q_error, 1e3 * r.max_clock_slip_s);
    const StateMessage ended = client.end();
    EXPECT_EQ(ended.status, StreamStatus::kRefused);
    EXPECT_EQ(ended.reason, "the client ended the stream");
    ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  }
  EXPECT_TRUE(d.process.command("status")["fault"].is_null());
}

TEST(DaemonStreaming, APythonClientStreamsTheCircle) {
  DaemonYaml y;
  y.extra_sections = kContinuousStreamingSection;
  Daemon d("python", y);
  d.enable();
  const std::string example = "python3 " CTRACC_SOURCE_DIR "/src/client/python/stream_circle.py";
  // The samples sent and the deadlines skipped because the client woke more than a period late
  // (it then sends the next deadline's sample; the daemon interpolates over the longer interval):
  // together every deadline of the schedule, t = 0 .. duration.
  const auto sent_and_skipped = [](const std::string& out) {
    std::smatch m;
    EXPECT_TRUE(std::regex_search(
        out, m, std::regex("([0-9]+) samples sent.*deadlines skipped \\(late\\): ([0-9]+)")))
        << out;
    return m.empty() ? std::pair{-1, -1} : std::pair{std::stoi(m[1]), std::stoi(m[2])};
  };
  // Lock-step at 100 Hz: 2 s, 201 deadlines with both ends. Under TSan beside other sanitized
  // daemons a reply has come more than 10 ms late (197 sent, 4 skipped).
  ctracc::test::CommandResult r = ctracc::test::run_command(
      example + " --socket " + d.stream_path() +
      " --rate-hz 100 --duration-s 2 --radius-rad 0.1 --period-s 2 --lock-step");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("refusals: 0"));
  {
    const auto [sent, skipped] = sent_and_skipped(r.out);
    EXPECT_EQ(sent + skipped, 201) << r.out;
    EXPECT_GE(sent, 180) << r.out;
  }
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  // Sending ahead at the loop's 1 kHz: 2001 deadlines; one more than a period late is skipped
  // (the daemon interpolates over the longer interval), so under load a few may be.
  r = ctracc::test::run_command(example + " --socket " + d.stream_path() +
                                " --rate-hz 1000 --duration-s 2 --radius-rad 0.1 --period-s 2");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("refusals: 0"));
  {
    const auto [sent, skipped] = sent_and_skipped(r.out);
    EXPECT_EQ(sent + skipped, 2001) << r.out;
    EXPECT_GE(sent, 1000) << r.out;
  }
  std::printf("[ python 1 kHz, send-ahead ] %s", r.out.c_str());
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  EXPECT_TRUE(d.process.command("status")["fault"].is_null());
}

TEST(DaemonStreaming, AStalledStreamDeceleratesToHoldWithAnEventAndNoFault) {
  DaemonYaml y;
  y.extra_sections = kStreamingSection;
  Daemon d("stall", y);
  d.enable();
  StreamClient client(d.stream_path());
  const StreamResult r = stream_circle(client, 100.0, 1.0, 0.1, 2.0);
  ASSERT_EQ(r.refusal, "");
  // The client stops sending, mid-motion. The timeout is the 50 ms delay plus 3 intervals
  // (80 ms): the daemon's refusal arrives then, plus scheduling, not at the end of a longer wait.
  const auto before = std::chrono::steady_clock::now();
  const StateMessage s = client.receive(std::chrono::milliseconds(2000));
  const double waited_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - before).count();
  EXPECT_EQ(s.status, StreamStatus::kRefused);
  EXPECT_THAT(s.reason, HasSubstr("no setpoint for"));
  EXPECT_THAT(s.reason, HasSubstr("timeout 80.0 ms"));
  EXPECT_LT(waited_ms, 1000.0);
  EXPECT_GT(waited_ms, 65.0);  // not before the timeout (the last reply came right after a tick)
  EXPECT_TRUE(s.state == ArmState::kStopping || s.state == ArmState::kHolding);
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  const json status = d.process.command("status");
  EXPECT_TRUE(status["fault"].is_null()) << status.dump();
  // The event is in the daemon's log.
  const std::string log = d.process.file("stderr.txt");
  EXPECT_THAT(log, HasSubstr("refused: no setpoint for"));
}

TEST(DaemonStreaming, SetpointsThatJumpOrLeaveTheLimitsAreRefusedAndTheArmHolds) {
  Daemon d("limits");
  d.enable();
  {
    // A jump of 0.1 rad in 10 ms is 10 rad/s, beyond the 3.2 rad/s of motion (by default 80 %
    // of the URDF's 4 rad/s).
    StreamClient client(d.stream_path());
    std::vector<double> q = client.initial_state().qd;
    const std::int64_t t0 = now_ns();
    client.send(t0, q);
    ASSERT_EQ(client.receive(std::chrono::milliseconds(500)).status, StreamStatus::kActive);
    sleep_until_ns(t0 + 10'000'000);
    q[1] += 0.1;
    client.send(t0 + 10'000'000, q);
    const StateMessage s = client.receive(std::chrono::milliseconds(500));
    EXPECT_EQ(s.status, StreamStatus::kRefused);
    EXPECT_THAT(s.reason, HasSubstr("setpoint 2: joint2: velocity 10 rad/s (from the position "
                                    "step) beyond motion.max_velocity_rad_s 3.2"))
        << s.reason;
    EXPECT_THROW(client.receive(std::chrono::milliseconds(500)),
                 ctracc::client::StreamClosedError);  // and the socket closes
  }
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  {
    // A first setpoint 0.05 rad away from the hold.
    StreamClient client(d.stream_path());
    std::vector<double> q = client.initial_state().qd;
    q[0] += 0.05;
    const StateMessage s = client.exchange(q);
    EXPECT_EQ(s.status, StreamStatus::kRefused);
    EXPECT_THAT(s.reason, HasSubstr("the first setpoint is 0.05 rad from the held position on "
                                    "joint1 (streaming.start_tolerance_rad: 0.001)"));
  }
  {
    // Not a number, and a time stamp that goes back.
    StreamClient client(d.stream_path());
    std::vector<double> q = client.initial_state().qd;
    q[1] = std::nan("");
    EXPECT_THAT(client.exchange(q).reason, HasSubstr("joint2: q is not finite"));
  }
  {
    StreamClient client(d.stream_path());
    const std::vector<double> q = client.initial_state().qd;
    const std::int64_t t0 = now_ns();
    client.send(t0, q);
    ASSERT_EQ(client.receive(std::chrono::milliseconds(500)).status, StreamStatus::kActive);
    client.send(t0 - 1, q);
    EXPECT_THAT(client.receive(std::chrono::milliseconds(500)).reason, HasSubstr("must increase"));
  }
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  EXPECT_TRUE(d.process.command("status")["fault"].is_null());
}

TEST(DaemonStreaming, OneClientAtATimeAndOnlyFromHolding) {
  // Intervals up to 10 s: the one-setpoint stream below does not time out while the test
  // connects a second client and moves (on a loaded machine, that can take more than 0.1 s).
  DaemonYaml y;
  y.extra_sections = "streaming:\n  max_interval_s: 10\n";
  // The subject is who owns the stream, not the guard: under TSan beside other sanitized
  // daemons, the loop missed periods during the 0.1 rad move below (the simulated arm ran on
  // held torques) and latched the guard's 4 rad/s velocity limit at 4.15. The move is planned
  // under the acceleration limit (4 rad/s^2: at most 0.63 rad/s over 0.1 rad), so a guard
  // limit of 20 leaves it as it was.
  y.velocity_limit_rad_s = "[20, 20]";
  Daemon d("owner", y);
  {
    // Disabled: the first setpoint is refused, saying why.
    StreamClient client(d.stream_path());
    EXPECT_EQ(client.initial_state().state, ArmState::kDisabled);
    const StateMessage s = client.exchange(client.initial_state().qd);
    EXPECT_EQ(s.status, StreamStatus::kRefused);
    EXPECT_THAT(s.reason, HasSubstr("a stream starts from holding; the daemon is disabled"));
  }
  d.enable();
  StreamClient first(d.stream_path());
  ASSERT_EQ(first.exchange(first.initial_state().qd).status, StreamStatus::kActive);
  EXPECT_THAT([&] { StreamClient second(d.stream_path()); },
              ::testing::Throws<ctracc::client::StreamRefusedError>(
                  ::testing::Property("reason", &ctracc::client::StreamRefusedError::reason,
                                      HasSubstr("another client owns the stream"))))
      << "a second client was accepted";
  // A move takes over from the stream: the stream's client is told.
  const json moved = d.process.request({{"cmd", "move"}, {"to", {0.1, 0.1}}});
  ASSERT_TRUE(moved.value("ok", false)) << moved.dump();
  const StateMessage s = first.receive(std::chrono::milliseconds(1000));
  EXPECT_EQ(s.status, StreamStatus::kRefused);
  EXPECT_THAT(s.reason, HasSubstr("ended by the daemon: now moving"));
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
}

}  // namespace
