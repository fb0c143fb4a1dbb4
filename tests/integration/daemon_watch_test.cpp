// `ctraccctl watch` as an operator sees it: in a real terminal (a tmux pane of 110 × 30, read
// back with capture-pane) against a running ctraccd on the sim HAL. The screen follows the
// daemon from disabled to tracking to an estop's fault banner, says when the daemon is gone,
// and Ctrl-C ends watch and gives the terminal back (tmux's session then ends with it).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <regex>
#include <string>
#include <thread>

#include "../app/run_command.hpp"
#include "daemon_process.hpp"

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using ctracc::test::DaemonProcess;
using ctracc::test::run_command;

const std::string kFixtures = CTRACC_SOURCE_DIR "/tests/fixtures/config/";
const std::string kCtl = CTRACC_BINARY_DIR "/src/app/ctraccctl";

std::string temp_dir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/ctracc_watch_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A tmux server of its own (-L: its own socket), so that the test touches no other session.
class TmuxPane {
 public:
  TmuxPane(const std::string& command, const std::string& name)
      : tmux_("tmux -L ctracc_watch_" + name + "_" + std::to_string(::getpid()) + " ") {
    run_command(tmux_ + "kill-server");
    const auto r = run_command(tmux_ + "new-session -d -s watch -x 110 -y 30 '" + command + "'");
    started_ = r.status == 0;
    start_error_ = r.err;
  }
  ~TmuxPane() { run_command(tmux_ + "kill-server"); }
  TmuxPane(const TmuxPane&) = delete;
  TmuxPane& operator=(const TmuxPane&) = delete;

  bool started() const { return started_; }
  const std::string& start_error() const { return start_error_; }
  std::string capture() const { return run_command(tmux_ + "capture-pane -p -t watch").out; }
  // Polls the pane until it matches `pattern` or `timeout_s` passes; returns the last capture.
  std::string wait_for(const std::regex& pattern, double timeout_s) const {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::string screen;
    do {
      screen = capture();
      if (std::regex_search(screen, pattern)) return screen;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    } while (std::chrono::steady_clock::now() < deadline);
    return screen;
  }
  void keys(const std::string& keys) const { run_command(tmux_ + "send-keys -t watch " + keys); }
  bool alive() const { return run_command(tmux_ + "has-session -t watch").status == 0; }

 private:
  std::string tmux_;
  bool started_ = false;
  std::string start_error_;
};

TEST(DaemonWatch, FollowsTheDaemonInATerminalAndEndsOnCtrlC) {
  ASSERT_EQ(run_command("command -v tmux").status, 0) << "tmux is missing (scripts/bootstrap)";
  const std::string dir = temp_dir("follow");
  DaemonProcess d(kFixtures + "daemon_sim.yaml", dir);
  ASSERT_TRUE(d.wait_for_state("disabled", 30)) << d.file("stderr.txt");
  TmuxPane pane(kCtl + " --socket " + d.socket_path() + " watch", "follow");
  ASSERT_TRUE(pane.started()) << pane.start_error();

  // Disabled: the banner, the header, one row per joint with zero torque (an empty bar).
  std::string screen = pane.wait_for(std::regex("ctraccd  DISABLED"), 10);
  ASSERT_THAT(screen, HasSubstr("ctraccd  DISABLED   t = "));
  EXPECT_THAT(screen, HasSubstr("fault: none"));
  EXPECT_THAT(screen, HasSubstr("joint       q rad     qd rad"));
  EXPECT_TRUE(std::regex_search(screen, std::regex(R"(\njoint1 +-?\d+\.\d{6} .*\[ {10}\| {10}\])")))
      << screen;

  // Tracking: the state, and torque in the bars (the arm under gravity needs some).
  ASSERT_EQ(run_command(kCtl + " --socket " + d.socket_path() + " enable").status, 0);
  ASSERT_EQ(run_command(kCtl + " --socket " + d.socket_path() + " track").status, 0);
  ASSERT_TRUE(d.wait_for_state("tracking", 20));
  screen = pane.wait_for(std::regex("ctraccd  TRACKING"), 10);
  ASSERT_THAT(screen, HasSubstr("ctraccd  TRACKING"));
  EXPECT_TRUE(std::regex_search(screen, std::regex(R"(\njoint\d .*\[ *#*\|#* *\] +-?\d+ )")))
      << screen;
  EXPECT_TRUE(std::regex_search(screen, std::regex(R"(#+\|| \|#+)"))) << screen;
  EXPECT_TRUE(std::regex_search(screen, std::regex(R"(latency: wake p99 \d)"))) << screen;
  // The screen is redrawn: the loop time moves on between two captures.
  const std::regex time_pattern(R"(t = (\d+\.\d{3}) s)");
  std::smatch first, second;
  ASSERT_TRUE(std::regex_search(screen, first, time_pattern)) << screen;
  const double t1 = std::stod(first[1]);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::string later = pane.capture();
  ASSERT_TRUE(std::regex_search(later, second, time_pattern)) << later;
  EXPECT_GT(std::stod(second[1]), t1 + 0.2) << later;

  // An estop: the fault banner.
  ASSERT_EQ(run_command(kCtl + " --socket " + d.socket_path() + " estop").status, 0);
  screen = pane.wait_for(std::regex("FAULT: emergency stop"), 10);
  EXPECT_THAT(screen, HasSubstr("ctraccd  FAULTED"));
  EXPECT_THAT(screen, HasSubstr("FAULT: emergency stop"));

  // The daemon ends: watch says so and keeps trying.
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(60), 0) << d.file("stderr.txt");
  // (The open connection's end may show first: "closed the connection"; then the socket is gone.)
  screen = pane.wait_for(std::regex("ctraccd is not running"), 10);
  EXPECT_THAT(screen, HasSubstr("ctraccd  NOT REACHABLE"));
  EXPECT_THAT(screen, HasSubstr("ctraccd is not running"));
  EXPECT_TRUE(pane.alive());

  // Ctrl-C ends watch (and with it the pane's only program, so the session).
  pane.keys("C-c");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (pane.alive() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(pane.alive()) << pane.capture();
}

// --once prints one screen without any escape sequence (for scripts and logs), and without a
// daemon exits 3 with the reason, as status does.
TEST(DaemonWatch, OncePrintsOnePlainScreen) {
  const std::string dir = temp_dir("once");
  auto r = run_command(kCtl + " --socket " + dir + "/none.sock watch --once");
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.err,
            "ctraccctl: ctraccd is not running: no control socket at " + dir + "/none.sock\n");
  DaemonProcess d(kFixtures + "daemon_sim.yaml", dir);
  ASSERT_TRUE(d.wait_for_state("disabled", 30)) << d.file("stderr.txt");
  r = run_command(kCtl + " --socket " + d.socket_path() + " watch --once");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("ctraccd  DISABLED   t = ", 0), 0u) << r.out;
  EXPECT_THAT(r.out, Not(HasSubstr("\x1b")));
  EXPECT_THAT(r.out, HasSubstr("\njoint2 "));
  r = run_command(kCtl + " --socket " + d.socket_path() + " watch --interval 0.001");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--interval"));
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(60), 0);
}

}  // namespace
