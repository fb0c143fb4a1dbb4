// End to end over virtual CAN: ctracc-plantd and ctraccd as separate processes on vcan0, as a
// user runs them. The paper scenario is tracked with CiA 402 drives and with MIT actuators, and
// each fault injected into plantd produces the documented latched fault and reaction in the
// daemon, seen through `ctraccctl status --json`, the daemon's final summary and exit status.
// Registered through ctracc_add_vcan_test (tests/vcan/CMakeLists.txt): natively where vcan
// exists, else in the QEMU VM, one vCPU, where timing is poor: 250 Hz, staleness limits of
// tens of ticks, timeouts everywhere.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "control_request.hpp"
#include "ctracc/config/config.hpp"
#include "ctracc/hal/socketcan_bus.hpp"

namespace ctracc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

const std::string kApp = CTRACC_BINARY_DIR "/src/app/";
const std::string kFixtures = CTRACC_SOURCE_DIR "/tests/fixtures/config/";
const std::string kCia402 = kFixtures + "socketcan_cia402.yaml";
const std::string kMit = kFixtures + "socketcan_mit.yaml";
const std::string kCia402Brakes = kFixtures + "socketcan_cia402_brakes.yaml";
const std::string kCia402Teach = kFixtures + "socketcan_cia402_teach.yaml";

bool have_vcan0() {
  return ChildProcess::read_text("/sys/class/net/vcan0/type").rfind("280", 0) == 0;  // ARPHRD_CAN
}

#define REQUIRE_VCAN()                                                              \
  do {                                                                              \
    if (!have_vcan0()) {                                                            \
      const char* req = std::getenv("CTRACC_REQUIRE_VCAN");                         \
      if (req != nullptr && std::string(req) == "1") FAIL() << "vcan0 is required"; \
      GTEST_SKIP() << "no vcan0 (run through scripts/vcan/run)";                    \
    }                                                                               \
  } while (0)

std::string run(const std::string& command) {
  std::string out;
  if (FILE* p = popen(command.c_str(), "r")) {
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    pclose(p);
  }
  return out;
}

// ctracc-plantd and ctraccd in one scratch directory.
class Pair {
 public:
  explicit Pair(const std::string& name) {
    dir_ = ::testing::TempDir() + "/plantd_vcan_" + name + "_" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~Pair() {
    // Both always end here, whatever the test did (a failed ASSERT returns early).
    if (daemon_) daemon_->terminate(5.0);
    if (plantd_) plantd_->terminate(5.0);
    if (::testing::Test::HasFailure()) dump();
  }

  ChildProcess& start_plantd(const std::string& config, std::vector<std::string> extra = {}) {
    // SCHED_FIFO 50 where permitted (root in the VM; refused with a warning elsewhere): below the
    // daemon's loop thread (60, the fixtures' loop.fifo_priority), above the daemon's other
    // threads and this test. In the one-vCPU VM the plant's integration alone takes ~0.8 ms of
    // each 4 ms tick (QEMU TCG runs it ~40 times slower than the host).
    std::vector<std::string> args = {kApp + "ctracc-plantd", "--config", config, "--fifo-priority",
                                     "50"};
    args.insert(args.end(), extra.begin(), extra.end());
    plantd_ = std::make_unique<ChildProcess>(args, dir_ + "/plantd.out", dir_ + "/plantd.err");
    EXPECT_TRUE(plantd_->wait_for_err("ctracc-plantd: ready", 30.0)) << plantd_->err();
    return *plantd_;
  }
  ChildProcess& start_daemon(const std::string& config, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {kApp + "ctraccd",  "--config",    config,
                                     "--socket",        socket(),      "--log",
                                     dir_ + "/log.csv", "--state-dir", dir_};
    args.insert(args.end(), extra.begin(), extra.end());
    daemon_ = std::make_unique<ChildProcess>(args, dir_ + "/daemon.out",
                                             dir_ + "/daemon.err." + std::to_string(++runs_));
    return *daemon_;
  }
  ChildProcess& plantd() { return *plantd_; }
  ChildProcess& daemon() { return *daemon_; }
  std::string socket() const { return dir_ + "/ctracc.sock"; }
  std::string dir() const { return dir_; }

  /// `ctraccctl --socket S status --json` (what an operator runs); null when the daemon does not
  /// answer.
  nlohmann::json status() const {
    const std::string out =
        run(kApp + "ctraccctl --socket " + socket() + " --timeout 5 status --json 2>/dev/null");
    try {
      return nlohmann::json::parse(out);
    } catch (const std::exception&) {
      return nullptr;
    }
  }
  /// `ctraccctl --socket S CMD` (enable, reset, ...): its exit status.
  int ctl(const std::string& cmd) const {
    const int raw = std::system(
        (kApp + "ctraccctl --socket " + socket() + " --timeout 5 " + cmd + " >/dev/null 2>&1")
            .c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  }
  /// `ctraccctl --socket S CMD`: what it prints, stdout and stderr.
  std::string ctl_text(const std::string& cmd) const {
    return run(kApp + "ctraccctl --socket " + socket() + " --timeout 10 " + cmd + " 2>&1");
  }
  /// The same request straight over the socket: cheap enough to poll (starting ctraccctl costs
  /// tens of ms of CPU in the VM, which the daemon and plantd share).
  nlohmann::json poll_status() const { return control_request(socket(), {{"cmd", "status"}}, 2); }
  /// Polls the status over the socket until `pred` holds, then reads it with ctraccctl into
  /// `last` and returns whether `pred` holds for that; false after `timeout_s`.
  template <class Pred>
  bool wait_status(Pred pred, double timeout_s, nlohmann::json* last = nullptr) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    nlohmann::json s;
    do {
      s = poll_status();
      if (!s.is_null() && pred(s)) {
        s = status();
        if (last) *last = s;
        return !s.is_null() && pred(s);
      }
      if (daemon_ && !daemon_->running()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    } while (std::chrono::steady_clock::now() < deadline);
    if (last) *last = s;
    return false;
  }
  bool wait_state(const std::string& state, double timeout_s, nlohmann::json* last = nullptr) {
    return wait_status([&](const nlohmann::json& s) { return s.value("state", "") == state; },
                       timeout_s, last);
  }
  // The drives powered and the loop commanding them: holding, moving (a move or the approach to
  // a trajectory's start, which `--enable` plans first) or tracking.
  bool wait_enabled(double timeout_s, nlohmann::json* last = nullptr) {
    return wait_status(
        [](const nlohmann::json& s) {
          const std::string st = s.value("state", "");
          return st == "holding" || st == "moving" || st == "tracking";
        },
        timeout_s, last);
  }

  void dump() {
    std::cout << "---- " << dir_ << "\n";
    if (plantd_)
      std::cout << "plantd stderr:\n" << plantd_->err() << "plantd stdout:\n" << plantd_->out();
    if (daemon_)
      std::cout << "daemon stderr:\n" << daemon_->err() << "daemon stdout:\n" << daemon_->out();
  }

 private:
  std::string dir_;
  std::unique_ptr<ChildProcess> plantd_, daemon_;
  int runs_ = 0;
};

// Largest |qd - q| in the daemon's telemetry log from `from_s` on, per joint.
std::vector<double> max_tracking_error(const std::string& log, double from_s, std::size_t* rows) {
  std::istringstream in(ChildProcess::read_text(log));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  std::stringstream header(line);
  for (std::string c; std::getline(header, c, ',');) cols.push_back(c);
  const auto col = [&](const std::string& name) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int t = col("t"), qd1 = col("qd1"), q1 = col("q1"), qd2 = col("qd2"), q2 = col("q2");
  std::vector<double> worst(2, 0.0);
  *rows = 0;
  if (t < 0 || qd1 < 0 || q1 < 0 || qd2 < 0 || q2 < 0) return {1e9, 1e9};
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream row(line);
    for (std::string c; std::getline(row, c, ',');) v.push_back(std::atof(c.c_str()));
    if (v.size() < cols.size() || v[t] < from_s) continue;
    ++*rows;
    worst[0] = std::max(worst[0], std::abs(v[qd1] - v[q1]));
    worst[1] = std::max(worst[1], std::abs(v[qd2] - v[q2]));
  }
  return worst;
}

// Tracks the paper trajectory for `seconds` after the approach, then stops by itself.
void tracks(const std::string& config, const std::string& name, double seconds) {
  Pair pair(name);
  pair.start_plantd(config);
  ASSERT_TRUE(pair.plantd().running());
  ChildProcess& d = pair.start_daemon(config, {"--enable", "--duration", std::to_string(seconds)});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("tracking", 30.0, &s)) << s.dump();
  EXPECT_TRUE(s["fault"].is_null()) << s.dump();
  EXPECT_EQ(s["bus"]["malformed"], 0) << s.dump();
  // The daemon stops by itself after the duration: exit 0, no fault, the log complete.
  const int code = d.wait_exit(seconds + 30.0);
  EXPECT_EQ(code, 0) << d.err();
  const std::string summary = d.out();
  EXPECT_THAT(summary, HasSubstr("fault: none"));
  std::size_t rows = 0;
  const std::vector<double> worst = max_tracking_error(pair.dir() + "/log.csv", 0.0, &rows);
  EXPECT_GT(rows, static_cast<std::size_t>(250 * seconds * 0.8)) << "rows of the log";
  // The in-process plant with the same gains at 250 Hz (`ctracc sim`, docs/PAPER.md for why the
  // friction makes it this large) stays within 0.18 / 0.72 rad; the guard's limit is 1.5 rad.
  // Here the loop shares one emulated CPU with plantd, and when the host is busy the VM stalls
  // for several ticks (a loaded run: 51 overrun ticks, joint 1 at 0.59 rad), so the bound is
  // looser than the in-process figure; the exact agreement of the loop over CAN with the
  // in-process plant is test_closed_loop_over_can's (in memory, no timing).
  EXPECT_LT(worst[0], 0.8) << "joint 1 tracking error, rad";
  EXPECT_LT(worst[1], 1.0) << "joint 2 tracking error, rad";
  std::cout << name << ": max |qd - q| = " << worst[0] << ", " << worst[1] << " rad over " << rows
            << " rows\n"
            << summary;
  // The drives were disabled by the daemon's stop, then saw its heartbeat end.
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  const std::string plantd_out = pair.plantd().out();
  std::cout << plantd_out;
  EXPECT_THAT(plantd_out, HasSubstr("ctracc-plantd stopped (SIGTERM)"));
  EXPECT_THAT(plantd_out, HasSubstr("replies dropped 0, delayed 0"));
}

// A fault injected `fault_args` makes the daemon latch `cause` on `joint` (1-based, 0 = any)
// with drive code `code` (-1 = any); the reaction keeps it running, faulted, until SIGTERM.
void latches(const std::string& config, const std::string& name,
             std::vector<std::string> fault_args, const std::string& cause, int joint, long code) {
  Pair pair(name);
  pair.start_plantd(config, std::move(fault_args));
  ChildProcess& d = pair.start_daemon(config, {"--enable"});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("faulted", 30.0, &s)) << s.dump();
  ASSERT_TRUE(s["fault"].is_object()) << s.dump();
  EXPECT_EQ(s["fault"]["cause"], cause) << s.dump();
  if (joint > 0) {
    EXPECT_EQ(s["fault"]["joint"], joint) << s.dump();
  }
  if (code >= 0) {
    EXPECT_EQ(s["fault"]["code"], code) << s.dump();
  }
  // Latched: still faulted a moment later, the loop running (the reaction is applied).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const nlohmann::json later = pair.status();
  EXPECT_EQ(later.value("state", ""), "faulted") << later.dump();
  EXPECT_GT(later.value("ticks", 0), s.value("ticks", 0)) << later.dump();
  // SIGTERM: a clean stop with exit 0, and the summary names the fault.
  EXPECT_EQ(d.terminate(15.0), 0) << d.err();
  EXPECT_THAT(d.out(), HasSubstr("fault: " + cause));
  std::cout << name << ": " << s["fault"].dump() << "\n" << d.out();
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  std::cout << pair.plantd().err();
}

TEST(PlantdVcan, Cia402TracksThePaperScenario) {
  REQUIRE_VCAN();
  tracks(kCia402, "cia402", 5.0);
}

TEST(PlantdVcan, MitTracksThePaperScenario) {
  REQUIRE_VCAN();
  tracks(kMit, "mit", 5.0);
}

// Documented reactions (docs/CONFIG.md, hal.plantd): a drive fault latches "drive fault" with
// the EMCY code on that joint; silence and stop latch "stale feedback" on the first silent
// joint; a reply delay longer than safety.stale_feedback_ticks (0.4 s here) latches "stale
// feedback".
TEST(PlantdVcan, Cia402DriveFaultLatchesDriveFaultWithItsEmcyCode) {
  REQUIRE_VCAN();
  latches(kCia402, "drive_fault", {"--drive-fault", "2:0x3210@1.5"}, "drive fault", 2, 0x3210);
}

// `ctraccctl reset` after a drive fault: the daemon resets the drive through the RPDO (fault
// reset, then the power state machine), the guard stays clear, `enable` holds the arm where it
// is and `track` follows the trajectory again.
TEST(PlantdVcan, Cia402DriveFaultLatchesThenResetBringsTheDriveBack) {
  REQUIRE_VCAN();
  Pair pair("fault_reset");
  pair.start_plantd(kCia402, {"--drive-fault", "2:0x3210@1.5"});
  ChildProcess& d = pair.start_daemon(kCia402, {"--enable"});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("faulted", 30.0, &s)) << s.dump();
  EXPECT_EQ(s["fault"]["code"], 0x3210) << s.dump();
  EXPECT_EQ(s["fault"].value("code_text", ""),
            "EMCY 3210h DC link over-voltage (voltage inside the device)")
      << s.dump();
  // The drive's EMCY in its history (bus.emcy), once the event log has taken it (every 10 ms).
  const auto emcys = [](std::size_t n) {
    return [n](const nlohmann::json& st) {
      return st.contains("bus") && st["bus"].contains("emcy") && st["bus"]["emcy"].size() >= n;
    };
  };
  ASSERT_TRUE(pair.wait_status(emcys(1), 5.0, &s)) << s.dump();
  const nlohmann::json first = s["bus"]["emcy"][0];
  EXPECT_EQ(first.value("joint", ""), s["joints"][1]) << s.dump();
  EXPECT_EQ(first.value("code", ""), "3210") << s.dump();
  EXPECT_EQ(first.value("text", ""), "DC link over-voltage (voltage inside the device)");
  EXPECT_EQ(first.value("error_register", ""), "01");  // the emulator's generic error bit
  EXPECT_EQ(first.value("manufacturer", ""), "0000000000");
  const std::string status_text = pair.ctl_text("status");
  EXPECT_THAT(status_text,
              HasSubstr(": 3210h DC link over-voltage (voltage inside the device); error "
                        "register 01h"))
      << status_text;
  EXPECT_EQ(pair.ctl("reset"), 0);
  ASSERT_TRUE(pair.wait_state("disabled", 10.0, &s)) << s.dump();
  // Longer than the drive's way back (a few ticks) and than the enable timeout it has for it.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  s = pair.status();
  EXPECT_EQ(s.value("state", ""), "disabled") << s.dump();
  EXPECT_TRUE(s["fault"].is_null()) << s.dump();
  // The reset's EMCY 0000h ("error reset", CiA 301) follows the fault's.
  ASSERT_EQ(s["bus"]["emcy"].size(), 2u) << s.dump();
  EXPECT_EQ(s["bus"]["emcy"][1].value("code", ""), "0000") << s.dump();
  EXPECT_EQ(s["bus"]["emcy"][1].value("text", ""), "error reset or no error");
  EXPECT_EQ(pair.ctl("enable"), 0);
  ASSERT_TRUE(pair.wait_state("holding", 30.0, &s)) << s.dump();
  EXPECT_EQ(pair.ctl("track"), 0);
  // The approach to the trajectory's start (moving), then the trajectory.
  ASSERT_TRUE(pair.wait_state("tracking", 30.0, &s)) << s.dump();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  s = pair.status();
  EXPECT_EQ(s.value("state", ""), "tracking") << s.dump();
  EXPECT_TRUE(s["fault"].is_null()) << s.dump();
  EXPECT_EQ(d.terminate(15.0), 0) << d.err();
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  const std::string events = pair.plantd().err() + pair.plantd().out();
  std::cout << d.out() << events;
  EXPECT_THAT(events, HasSubstr("(node 2 on vcan0): fault reset"));
  // The daemon logged the EMCY as it came, in words (an event "drive").
  EXPECT_THAT(d.err(),
              HasSubstr("drive: EMCY from '" + s["joints"][1].get<std::string>() +
                        "' (joint 2): 3210h DC link over-voltage (voltage inside the device); "
                        "error register 01h (generic); manufacturer bytes 00 00 00 00 00"))
      << d.err();
}

TEST(PlantdVcan, Cia402SilentNodeLatchesStaleFeedback) {
  REQUIRE_VCAN();
  latches(kCia402, "silence", {"--silence", "2@1.5"}, "stale feedback", 2, 0);
}

TEST(PlantdVcan, Cia402StopLatchesStaleFeedback) {
  REQUIRE_VCAN();
  latches(kCia402, "stop", {"--stop-after", "1.5"}, "stale feedback", 1, 0);
}

TEST(PlantdVcan, Cia402LongReplyDelayLatchesStaleFeedback) {
  REQUIRE_VCAN();
  latches(kCia402, "delay", {"--delay-replies", "1.0@1.5"}, "stale feedback", 0, 0);
}

TEST(PlantdVcan, MitDriveFaultLatchesStaleFeedback) {
  REQUIRE_VCAN();
  latches(kMit, "mit_fault", {"--drive-fault", "1@1.5"}, "stale feedback", 1, 0);
}

TEST(PlantdVcan, Cia402DroppedRepliesAreRiddenThrough) {
  REQUIRE_VCAN();
  Pair pair("drop");
  // From 0.5 s: a reply lost at the start-up SYNC would (rightly) fail the daemon's start.
  pair.start_plantd(kCia402, {"--drop-replies", "0.2@0.5", "--seed", "3"});
  ChildProcess& d = pair.start_daemon(kCia402, {"--enable", "--duration", "3"});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_enabled(30.0, &s)) << s.dump();
  EXPECT_EQ(d.wait_exit(40.0), 0) << d.err();
  EXPECT_THAT(d.out(), HasSubstr("fault: none"));
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  const std::string out = pair.plantd().out();
  std::cout << d.out() << out;
  EXPECT_THAT(out, Not(HasSubstr("replies dropped 0,")));
}

// A drive that fails the host's start-up from power-on (an injection of hal.plantd.faults, here
// through plantd's command line): ctraccd does not start (exit status 1, kExitRuntime) and its
// standard error names the joint, its node and what was wrong. plantd's start-up log names the
// injection; it goes on running for the next host.
void start_fails(const std::string& name, std::vector<std::string> fault_args,
                 const std::string& injected, const std::string& error) {
  Pair pair(name);
  ChildProcess& p = pair.start_plantd(kCia402, std::move(fault_args));
  EXPECT_THAT(p.err(), HasSubstr(injected));
  ChildProcess& d = pair.start_daemon(kCia402, {"--enable"});
  EXPECT_EQ(d.wait_exit(30.0), 1) << d.err();
  EXPECT_THAT(d.err(), HasSubstr(error));
  std::cout << name << ": " << d.err();
  EXPECT_TRUE(p.running());
  EXPECT_EQ(p.terminate(5.0), 0);
}

// The host writes 6060h = 10 (cyclic synchronous torque) at start, before any other download;
// the drive's abort reaches the daemon's error with its CiA 301 text.
TEST(PlantdVcan, Cia402SdoAbortFailsTheStart) {
  REQUIRE_VCAN();
  start_fails("sdo_abort", {"--sdo-abort", "2:0x6060"},
              "SDO abort: joint 2 (joint2) from power-on aborts every download to 6060h with "
              "08000000h (general error)",
              "ctraccd: joint 'joint2' (node 2 on vcan0): SDO write 6060h:00 = 10 (modes of "
              "operation: cyclic synchronous torque): aborted by the drive with 08000000h "
              "(general error)");
}

// A drive that takes 6060h but never switches: the host's check of 6061h after the power state
// machine fails the start (0 "no mode", not 10).
TEST(PlantdVcan, Cia402ModeStuckFailsTheStart) {
  REQUIRE_VCAN();
  start_fails("mode_stuck", {"--mode-stuck", "1"},
              "mode stuck: joint 1 (joint1) from power-on (6061h stays 0 \"no mode\" whatever "
              "6060h says)",
              "ctraccd: joint 'joint1' (node 1 on vcan0): modes of operation display 6061h is 0, "
              "not 10 (cyclic synchronous torque)");
}

// The drives' heartbeat consumer: ctraccd killed with SIGKILL (no stop) -> both drives fault
// with EMCY 8130h; a new ctraccd (cia402.fault_reset: true) resets them and tracks again.
TEST(PlantdVcan, Cia402DrivesStopWhenTheDaemonDiesAndARestartResetsThem) {
  REQUIRE_VCAN();
  Pair pair("heartbeat");
  ChildProcess& p = pair.start_plantd(kCia402);
  pair.start_daemon(kCia402, {"--enable"});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("tracking", 30.0, &s)) << s.dump();
  pair.daemon().signal(SIGKILL);
  EXPECT_NE(pair.daemon().wait_exit(5.0), 0);
  EXPECT_TRUE(p.wait_for_err("heartbeat of the host (node 127) lost: EMCY 8130h", 10.0)) << p.err();
  EXPECT_TRUE(p.wait_for_err("joint2 (node 2 on vcan0): Fault", 5.0)) << p.err();
  EXPECT_TRUE(p.wait_for_err("joint1 (node 1 on vcan0): Fault", 5.0)) << p.err();
  std::filesystem::remove(pair.socket());
  // A new daemon resets the drives at its start (cia402.fault_reset) and runs. The arm was
  // unpowered meanwhile (the last torque held until the consumers fired, then none): it may have
  // swung beyond a position or velocity limit, which the new daemon latches at once. What must
  // not come back is a drive fault or missing feedback.
  ChildProcess& d2 = pair.start_daemon(kCia402, {"--enable", "--duration", "1"});
  ASSERT_TRUE(pair.wait_status(
      [](const nlohmann::json& j) {
        const std::string st = j.value("state", "");
        return st == "holding" || st == "moving" || st == "tracking" || st == "faulted";
      },
      30.0, &s))
      << s.dump() << d2.err();
  if (s["fault"].is_object()) {
    const std::string cause = s["fault"].value("cause", "");
    EXPECT_TRUE(cause == "position limit" || cause == "velocity limit" ||
                cause == "tracking error limit")
        << s.dump();
  }
  EXPECT_EQ(d2.terminate(30.0), 0) << d2.err();
  const std::string log = p.err();
  for (const char* joint : {"joint1 (node 1 on vcan0)", "joint2 (node 2 on vcan0)"}) {
    const auto reset = log.find(std::string(joint) + ": fault reset");
    ASSERT_NE(reset, std::string::npos) << log;
    EXPECT_NE(log.find(std::string(joint) + ": Operation enabled", reset), std::string::npos)
        << log;
  }
  std::cout << log;
}

// The motion interface over CiA 402 with holding brakes: the daemon starts disabled with the
// drives in Switched on and their brakes closed; `enable` brings them to Operation enabled
// (brakes open) and holds; `move` goes to the target; `disable` comes to rest, holds while the
// drives leave operation ("disable operation", 605Ch) and their brakes close, and the arm then
// stays where it was under gravity, unpowered.
TEST(PlantdVcan, Cia402EnableMoveDisableWithBrakes) {
  REQUIRE_VCAN();
  Pair pair("motion");
  ChildProcess& p = pair.start_plantd(kCia402Brakes);
  ChildProcess& d = pair.start_daemon(kCia402Brakes, {});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("disabled", 30.0, &s)) << s.dump();
  EXPECT_TRUE(p.wait_for_err("joint1 (node 1 on vcan0): brake closed", 10.0)) << p.err();
  EXPECT_TRUE(p.wait_for_err("joint2 (node 2 on vcan0): brake closed", 10.0)) << p.err();
  EXPECT_EQ(pair.ctl("enable"), 0);
  ASSERT_TRUE(pair.wait_state("holding", 10.0, &s)) << s.dump();
  EXPECT_TRUE(p.wait_for_err("joint1 (node 1 on vcan0): brake opened", 10.0)) << p.err();
  EXPECT_EQ(pair.ctl("move --to 0.3,-0.2 --duration 2"), 0);
  ASSERT_TRUE(pair.wait_state("moving", 10.0, &s)) << s.dump();
  ASSERT_TRUE(pair.wait_state("holding", 30.0, &s)) << s.dump();
  // Settled at the target (polled against a deadline; the VM stalls now and then).
  pair.wait_status(
      [](const nlohmann::json& st) {
        return std::abs(st["q"][0].get<double>() - 0.3) < 0.05 &&
               std::abs(st["q"][1].get<double>() + 0.2) < 0.05;
      },
      10.0, &s);
  // The law at 250 Hz on the VM: within 0.05 rad.
  EXPECT_NEAR(s["q"][0].get<double>(), 0.3, 0.05) << s.dump();
  EXPECT_NEAR(s["q"][1].get<double>(), -0.2, 0.05) << s.dump();
  EXPECT_TRUE(s["fault"].is_null()) << s.dump();
  const nlohmann::json held = s;  // where the law holds the arm
  const std::size_t before_disable = p.err().size();
  EXPECT_EQ(pair.ctl("disable"), 0);
  ASSERT_TRUE(pair.wait_state("disabled", 30.0, &s)) << s.dump();
  EXPECT_TRUE(s["fault"].is_null()) << s.dump();
  EXPECT_TRUE(p.wait_for_err("joint1 (node 1 on vcan0): brake closed", 10.0, before_disable))
      << p.err();
  EXPECT_TRUE(p.wait_for_err("joint2 (node 2 on vcan0): brake closed", 10.0, before_disable))
      << p.err();
  const std::string after = p.err().substr(before_disable);
  EXPECT_THAT(after, HasSubstr("joint1 (node 1 on vcan0): Switched on"));
  // The drives held their torque until the brakes were closed: the brakes hold the arm near
  // where the law held it (plantd logs where each closed). Measured in the VM: within 12 mrad
  // (the drives keep the last torque of the tick before "disable operation" for the 50 ms the
  // brakes take, while the VM's stalls shift when they see it).
  for (int j = 0; j < 2; ++j) {
    const std::string tag = j == 0 ? "joint1 (node 1 on vcan0): brake closed at q = "
                                   : "joint2 (node 2 on vcan0): brake closed at q = ";
    const std::size_t at = after.find(tag);
    ASSERT_NE(at, std::string::npos) << after;
    const double closed_at = std::atof(after.c_str() + at + tag.size());
    EXPECT_NEAR(closed_at, held["q"][j].get<double>(), 0.03) << after;
  }
  // Unpowered under gravity, held by the brakes: still there a second later.
  const nlohmann::json braked = pair.status();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const nlohmann::json later = pair.status();
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(later["q"][j].get<double>(), braked["q"][j].get<double>(), 1e-3) << later.dump();
  }
  EXPECT_EQ(d.terminate(15.0), 0) << d.err();
  EXPECT_THAT(d.out(), HasSubstr("fault: none"));
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  std::cout << d.out() << p.err();
}

// Teach over CiA 402 (docs/OPERATIONS.md, "Teach"): the loop's torque is gravity from the
// nominal model (here the plant's own) plus the damping, sent as target torque through the
// drives' per-mille steps. A hand (hal.sim.external_torque: -6 N·m on joint 1 over [10 s, 11 s)
// of plantd's plant time) moves the arm down; let go, it stays where it is; `hold` holds
// there, and `disable` brakes it there.
TEST(PlantdVcan, Cia402TeachAPushMovesTheArmAndItStaysWhereItIsLeft) {
  REQUIRE_VCAN();
  Pair pair("teach");
  const auto plantd_start = std::chrono::steady_clock::now();
  ChildProcess& p = pair.start_plantd(kCia402Teach);
  ChildProcess& d = pair.start_daemon(kCia402Teach, {});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("disabled", 30.0, &s)) << s.dump();
  EXPECT_EQ(pair.ctl("teach"), 1) << "refused while disabled";
  EXPECT_EQ(pair.ctl("enable"), 0);
  ASSERT_TRUE(pair.wait_state("holding", 10.0, &s)) << s.dump();
  EXPECT_EQ(pair.ctl("teach"), 0);
  ASSERT_TRUE(pair.wait_state("teach", 10.0, &s)) << s.dump();
  // Plant time never runs ahead of the wall clock since plantd started (it is clipped over
  // stalls), so teach came before the push when this is below its start.
  const double teach_at_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - plantd_start).count();
  ASSERT_LT(teach_at_s, 9.0) << "teach must begin before the push at plant time 10 s";
  // Still before the push (past the 0.2 s blend into teach).
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const nlohmann::json before = pair.poll_status();
  ASSERT_FALSE(before.is_null());
  // Where the brakes held it: no drop at `enable` (the drives get the law's torque with the
  // controlword that enables them; a tick of 0 N·m dropped joint 1 by 11 mrad, then it rang).
  EXPECT_NEAR(before["q"][0].get<double>(), 0.5, 5e-3) << before.dump();
  EXPECT_NEAR(before["q"][1].get<double>(), -0.5, 5e-3) << before.dump();
  // The push moves joint 1 down (polled against a deadline: the VM stalls now and then).
  ASSERT_TRUE(pair.wait_status(
      [&](const nlohmann::json& st) {
        return st["q"][0].get<double>() < before["q"][0].get<double>() - 0.1;
      },
      30.0, &s))
      << s.dump();
  // Let go: the damping brings it to rest, and it stays there: two readings 1.5 s apart agree
  // once it has settled.
  nlohmann::json rest, later;
  bool settled = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!settled && std::chrono::steady_clock::now() < deadline) {
    rest = pair.poll_status();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    later = pair.poll_status();
    ASSERT_FALSE(rest.is_null() || later.is_null());
    settled = std::abs(later["q"][0].get<double>() - rest["q"][0].get<double>()) < 2e-3 &&
              std::abs(later["q"][1].get<double>() - rest["q"][1].get<double>()) < 2e-3;
  }
  ASSERT_TRUE(settled) << rest.dump() << "\n" << later.dump();
  EXPECT_EQ(later["state"], "teach") << later.dump();
  EXPECT_TRUE(later["fault"].is_null()) << later.dump();
  // The push moved it well down, and it came to rest where it was let go, not back.
  const double moved = later["q"][0].get<double>() - before["q"][0].get<double>();
  EXPECT_LT(moved, -0.1) << later.dump();
  EXPECT_GT(moved, -1.0) << later.dump();
  // `hold`: holds where teach left it.
  EXPECT_EQ(pair.ctl("hold"), 0);
  ASSERT_TRUE(pair.wait_state("holding", 10.0, &s)) << s.dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const nlohmann::json held = pair.status();
  ASSERT_FALSE(held.is_null());
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(held["q"][j].get<double>(), later["q"][j].get<double>(), 0.01) << held.dump();
  }
  // `disable`: the brakes close there.
  const std::size_t before_disable = p.err().size();
  EXPECT_EQ(pair.ctl("disable"), 0);
  ASSERT_TRUE(pair.wait_state("disabled", 30.0, &s)) << s.dump();
  EXPECT_TRUE(p.wait_for_err("joint1 (node 1 on vcan0): brake closed", 10.0, before_disable))
      << p.err();
  EXPECT_EQ(d.terminate(15.0), 0) << d.err();
  EXPECT_THAT(d.out(), HasSubstr("fault: none"));
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  std::cout << "teach over CiA 402: at enable q = (" << before["q"][0].get<double>() << ", "
            << before["q"][1].get<double>() << "); joint 1 moved " << moved
            << " rad by the push, then " << later["q"][0].get<double>() - rest["q"][0].get<double>()
            << " rad in 1.5 s let go; held at " << held["q"][0].get<double>() << "\n";
}

// candump beside the pair (docs/PROTOCOLS.md, "Annotated capture"): one capture per protocol
// in $CTRACC_CAPTURE_DIR, with kernel receive stamps; each must hold whole ticks in the order
// the host sends and the drives answer.
std::vector<std::string> capture_lines(const std::string& file) {
  std::vector<std::string> lines;
  std::istringstream in(ChildProcess::read_text(file));
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// Index of the first line at or after `from` holding `id` as candump prints it ("  080  [0]").
std::size_t find_id(const std::vector<std::string>& lines, std::size_t from,
                    const std::string& id) {
  for (std::size_t i = from; i < lines.size(); ++i)
    if (lines[i].find("  " + id + "   [") != std::string::npos) return i;
  return lines.size();
}

void capture(const std::string& config, const std::string& name) {
  const char* candump = std::getenv("CTRACC_CANDUMP");
  const char* dir = std::getenv("CTRACC_CAPTURE_DIR");
  ASSERT_TRUE(candump != nullptr && dir != nullptr) << "CTRACC_CANDUMP and CTRACC_CAPTURE_DIR";
  std::filesystem::create_directories(dir);
  const std::string file = std::string(dir) + "/candump_" + name + ".log";
  Pair pair("capture_" + name);
  ChildProcess dump({candump, "-ta", "-x", "vcan0"}, file, pair.dir() + "/candump.err");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // its socket is bound
  pair.start_plantd(config);
  ChildProcess& d = pair.start_daemon(config, {"--enable", "--duration", "3"});
  nlohmann::json s;
  // The daemon enabled (holding, the approach to the trajectory's start, or tracking): whole
  // ticks on the bus.
  EXPECT_TRUE(pair.wait_enabled(30.0, &s)) << s.dump();
  EXPECT_EQ(d.wait_exit(40.0), 0) << d.err();
  EXPECT_THAT(d.out(), HasSubstr("fault: none"));
  EXPECT_EQ(pair.plantd().terminate(5.0), 0);
  dump.signal(SIGINT);
  EXPECT_EQ(dump.wait_exit(5.0), 0) << dump.err();
  const std::vector<std::string> lines = capture_lines(file);
  std::cout << name << ": " << lines.size() << " frames in " << file << "\n";
  EXPECT_GT(lines.size(), 500u);
  // The middle half of the capture, away from the start-up and the stop.
  const std::size_t from = lines.size() / 4, to = 3 * lines.size() / 4;
  const auto count = [&](const std::string& id, const std::string& data_prefix) {
    std::size_t n = 0;
    for (std::size_t i = find_id(lines, from, id); i < to; i = find_id(lines, i + 1, id))
      if (lines[i].find(data_prefix) != std::string::npos) ++n;
    return n;
  };
  // The drives answer cyclically: most requests of the window have their answer in it. Not
  // all: how far behind its request an answer comes, and whether the VM's candump keeps up, is
  // timing (plantd, ctraccd and candump share the VM's CPU; a late wake-up puts an answer after
  // the next request, docs/TESTING.md), so the exact ordering is checked on the ticks that came
  // out whole, of which there must be some.
  const auto agrees = [](std::size_t requests, std::size_t replies) {
    return 2 * replies >= requests && replies <= requests + 2;
  };
  std::size_t ticks = 0, whole = 0;
  if (name == "cia402") {
    // In a tick the host writes both RPDOs (201h, 202h), then the SYNC (080h): the host's own
    // order, in every tick. The drives answer the SYNC with TPDO1 and TPDO2 (181h, 281h, 182h,
    // 282h).
    for (std::size_t sync = find_id(lines, from, "080"); sync < to;
         sync = find_id(lines, sync + 1, "080")) {
      ++ticks;
      const std::size_t before = sync >= 4 ? sync - 4 : 0;
      EXPECT_LT(find_id(lines, before, "201"), sync)
          << "RPDO of node 1 before the SYNC, line " << sync;
      EXPECT_LT(find_id(lines, before, "202"), sync)
          << "RPDO of node 2 before the SYNC, line " << sync;
      const std::size_t next = find_id(lines, sync + 1, "080");
      bool all = true;
      for (const char* id : {"181", "281", "182", "282"})
        all = all && find_id(lines, sync, id) < next;
      if (all) ++whole;
    }
    for (const char* id : {"181", "281", "182", "282"})
      EXPECT_PRED2(agrees, ticks, count(id, "]")) << id << " answers of " << ticks << " SYNCs";
    EXPECT_LT(find_id(lines, 0, "77F"), lines.size()) << "host heartbeat";
    EXPECT_LT(find_id(lines, 0, "701"), lines.size()) << "drive heartbeat";
  } else {
    // MIT: the host commands motor 1 (001h) and motor 2 (002h); each answers on 000h with its
    // id in the first of six bytes.
    for (std::size_t cmd = find_id(lines, from, "001"); cmd < to;
         cmd = find_id(lines, cmd + 1, "001")) {
      ++ticks;
      const std::size_t next = find_id(lines, cmd + 1, "001");
      std::size_t answers = 0;
      for (std::size_t r = find_id(lines, cmd, "000"); r < next; r = find_id(lines, r + 1, "000"))
        if (lines[r].find("[6]  01 ") != std::string::npos) ++answers;
      if (find_id(lines, cmd, "002") < next && answers == 1) ++whole;
    }
    EXPECT_PRED2(agrees, ticks, count("002", "[8]")) << "commands to motor 2";
    EXPECT_PRED2(agrees, ticks, count("000", "[6]  01 ")) << "answers of motor 1";
    EXPECT_PRED2(agrees, ticks, count("000", "[6]  02 ")) << "answers of motor 2";
  }
  std::cout << name << ": " << whole << " of " << ticks
            << " ticks of the middle half answered before the next request\n";
  EXPECT_GT(ticks, 100u);
  EXPECT_GT(whole, 0u) << "no tick with its answers before the next request";
}

// `ctraccctl sdo` against the emulated drives while the loop runs: the device name comes in
// segments through the kernel's CAN stack, a write changes the drive (read back), a missing
// object is the drive's abort with its CiA 301 text, the status shows each drive's identity,
// and nothing is written while the arm is powered.
TEST(PlantdVcan, Cia402SdoReadsAndWritesWhileDisabled) {
  REQUIRE_VCAN();
  Pair pair("sdo");
  pair.start_plantd(kCia402Brakes);
  pair.start_daemon(kCia402Brakes, {});
  nlohmann::json s;
  ASSERT_TRUE(pair.wait_state("disabled", 30.0, &s)) << s.dump();
  const nlohmann::json& drives = s["bus"]["drives"];
  ASSERT_TRUE(drives.is_array()) << s.dump();
  ASSERT_EQ(drives.size(), 4u) << drives.dump();  // bus load, the interface, two drives
  EXPECT_EQ(drives[1], "vcan0: no bit timing (a virtual interface, e.g. vcan, has none)");
  EXPECT_THAT(drives[2].get<std::string>(), HasSubstr("serial 1; 'ctracc-plantd CiA 402 drive'"))
      << drives.dump();
  // What the kernel says of vcan0 (rtnetlink): a virtual interface, no bit timing.
  const nlohmann::json& links = s["bus"]["interfaces"];
  ASSERT_EQ(links.size(), 1u) << s.dump();
  EXPECT_EQ(links[0].get<std::string>().rfind("vcan0: no bit timing", 0), 0u) << links.dump();

  std::string out = pair.ctl_text("sdo read 1 1008");
  EXPECT_NE(out.find("1008h:00h = 'ctracc-plantd CiA 402 drive' (27 bytes: 63 74 72"),
            std::string::npos)
      << out;
  out = pair.ctl_text("sdo read joint2 1018:4");
  EXPECT_THAT(out, HasSubstr("(node 2 on vcan0) 1018h:04h = 2 (2h) (4 bytes: 02 00 00 00)")) << out;
  EXPECT_EQ(pair.ctl("sdo write 2 1017 250 --type u16"), 0);
  out = pair.ctl_text("sdo read 2 1017:0 --type u16");
  EXPECT_THAT(out, HasSubstr("1017h:00h = 250"));
  out = pair.ctl_text("sdo read 1 2345");
  EXPECT_THAT(out,
              HasSubstr("aborted by the drive with 06020000h (object does not exist in the object "
                        "dictionary)"))
      << out;
  EXPECT_EQ(pair.ctl("sdo read 1 2345"), 1);
  EXPECT_EQ(pair.ctl("sdo write 1 1017 70000 --type u16"), 2) << "out of range: usage error";
  // Powered: no writes.
  EXPECT_EQ(pair.ctl("enable"), 0);
  ASSERT_TRUE(pair.wait_state("holding", 10.0, &s)) << s.dump();
  out = pair.ctl_text("sdo write 2 1017 100 --type u16");
  EXPECT_THAT(out, HasSubstr("cannot sdo write while holding (disable first"));
  out = pair.ctl_text("sdo read 2 1017 --type u16");
  EXPECT_THAT(out, HasSubstr("cannot sdo read while holding"));
  // The cyclic exchange was not disturbed: no fault at any point.
  s = pair.status();
  EXPECT_TRUE(s["fault"].is_null()) << s.dump();
}

TEST(PlantdVcan, CandumpCapturesTicksOfBothProtocols) {
  REQUIRE_VCAN();
  capture(kCia402, "cia402");
  capture(kMit, "mit");
}

// Per tick over vcan: the host's write() (RPDOs + SYNC, or the MIT commands) to the moment its
// read() has drained a fresh reply of every joint, against ctracc-plantd; the host polls read()
// every 20 us and ticks at 250 Hz for 5 s. Prints p50/p99/max; in the VM these numbers are
// QEMU TCG's, not a machine's (docs/TESTING.md).
std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void tick_latency(const std::string& config_file, const std::string& name) {
  Pair pair("latency_" + name);
  pair.start_plantd(config_file);
  const config::Config c = config::load_config_file(config_file);
  hal::SocketCanBusOptions o = c.hal.socketcan;
  hal::SocketCanBus bus(o);
  bus.start();
  hal::JointState state(o.joints.size());
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(o.joints.size()));
  std::vector<double> drained_us, wire_us;
  const int ticks = 1250;
  int complete = 0;
  std::int64_t next = mono_ns();
  for (int k = 0; k < ticks; ++k) {
    next += 4'000'000;
    const std::int64_t sent = mono_ns();
    bus.write(tau);
    const std::int64_t deadline = sent + 3'500'000;
    bool all = false;
    std::int64_t now = sent;
    while (!all && now < deadline) {
      bus.read(state);
      now = mono_ns();
      all = true;
      for (std::int64_t stamp : state.stamp_ns) all = all && stamp > sent;
      if (!all) {
        const timespec pause{0, 20'000};
        nanosleep(&pause, nullptr);
      }
    }
    if (all) {
      ++complete;
      drained_us.push_back(static_cast<double>(now - sent) * 1e-3);
      std::int64_t last = 0;
      for (std::int64_t stamp : state.stamp_ns) last = std::max(last, stamp);
      wire_us.push_back(static_cast<double>(last - sent) * 1e-3);  // kernel receive stamp
    }
    const timespec until{static_cast<time_t>(next / 1'000'000'000),
                         static_cast<long>(next % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, nullptr);
  }
  bus.stop();
  const auto stats = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    if (v.empty()) return std::string("none");
    char buf[128];
    std::snprintf(buf, sizeof buf, "p50 %.0f us, p99 %.0f us, max %.0f us", v[v.size() / 2],
                  v[v.size() * 99 / 100], v.back());
    return std::string(buf);
  };
  const hal::BusPlan plan = hal::plan_bus(o);
  std::cout << name << ": " << complete << " of " << ticks
            << " ticks with a fresh reply of every joint (polled until 3.5 ms after the write; "
               "a VM stall inside a poll shows as a longer time)\n"
            << "  send -> last reply received (kernel stamp): " << stats(wire_us) << "\n"
            << "  send -> last reply drained by read():        " << stats(drained_us) << "\n"
            << "  bus at 1 Mbit/s: " << plan.interfaces[0].load.message << "\n";
  EXPECT_GE(complete, ticks * 95 / 100);
}

TEST(PlantdVcan, TickLatencyFromSyncToLastReplyDrained) {
  REQUIRE_VCAN();
  tick_latency(kCia402, "cia402");
  tick_latency(kMit, "mit");
}

}  // namespace
}  // namespace ctracc::test
