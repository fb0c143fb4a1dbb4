// ctraccd's core under the conditions that used to hurt: a fault during the stop ramp, a second
// SIGTERM, reload storms against a tracking arm, reloads racing a fault and hiding stale
// feedback, half-applied and silently ignored reloads. Each runs the daemon as a process, as an
// operator does, on the sim HAL.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../app/run_command.hpp"
#include "daemon_process.hpp"
#include "daemon_yaml.hpp"
#include "sanitizer_stack_scale.hpp"

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using ctracc::test::DaemonProcess;
using ctracc::test::DaemonYaml;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string temp_dir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/ctraccd_safety_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

TEST(DaemonSafety, AFaultDuringTheStopRampStillEndsTheProcess) {
  // SIGTERM: to rest, then the holding torque ramped down over 2 s; an estop latches during the
  // ramp. The stop must still end: the fault reaction for at most one ramp length, then exit.
  const std::string dir = temp_dir("fault_in_ramp");
  DaemonYaml y;
  y.disable_action = "ramp";
  y.stop_ramp_s = 2.0;
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", y);
  DaemonProcess d(dir + "/ctracc.yaml", dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");
  d.signal(SIGTERM);
  // While it stops, the socket still answers, and says so.
  const json ramping =
      d.wait_for([](const json& s) { return s.value("state", "") == "disabling"; }, 10);
  ASSERT_EQ(ramping.value("state", ""), "disabling") << ramping.dump();
  EXPECT_TRUE(ramping["stopping"].get<bool>());
  const json estop = d.command("estop");
  EXPECT_EQ(estop["state"], "faulted") << estop.dump();
  const auto t0 = Clock::now();
  const json status = d.command("status");
  EXPECT_TRUE(status.value("stopping", false)) << status.dump();  // the stop goes on
  // An emergency stop belongs to no joint: its record says so (null), not "joint 0".
  ASSERT_TRUE(status.contains("fault") && status["fault"].is_object()) << status.dump();
  EXPECT_EQ(status["fault"].value("cause", ""), "emergency stop") << status.dump();
  EXPECT_TRUE(status["fault"]["joint"].is_null()) << status.dump();
  const int code = d.wait_exit(30);
  EXPECT_EQ(code, 0) << d.file("stderr.txt");
  // Bounded: one ramp length (2 s) of the reaction, then the process exits.
  EXPECT_LT(seconds_since(t0), 4.0);
  const std::string out = d.file("stdout.txt");
  EXPECT_THAT(out, HasSubstr("fault: emergency stop"));
  EXPECT_THAT(out, HasSubstr("Θ saved to "));
}

TEST(DaemonSafety, StaleFeedbackDuringTheStopRampStillEndsTheProcess) {
  // The plant advances one period per tick (its time is ticks x 1 ms, behind the loop's clock
  // when the machine makes the loop miss periods): feedback stops after 3000 ticks, inside a
  // 10 s ramp that starts between tick 1000 and 2900.
  const std::string dir = temp_dir("stale_in_ramp");
  DaemonYaml y;
  y.disable_action = "ramp";
  y.stop_ramp_s = 10.0;
  y.feedback_stops_after_s = "3.0";
  y.tracking_error_limit_rad = 3.0;  // so that the ramp's growing error does not latch first
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", y);
  DaemonProcess d(dir + "/ctracc.yaml", dir, {"--enable"});
  const json before = d.wait_for([](const json& s) { return s.value("ticks", 0) >= 1000; }, 30);
  ASSERT_LT(before.value("ticks", 9999), 2900) << "too late to stop before tick 3000";
  const auto t0 = Clock::now();
  d.signal(SIGTERM);
  const json faulted =
      d.wait_for([](const json& s) { return s.value("state", "") == "faulted"; }, 20);
  ASSERT_EQ(faulted.value("state", ""), "faulted") << faulted.dump();
  EXPECT_EQ(faulted["fault"]["cause"], "stale feedback");
  EXPECT_TRUE(faulted["stopping"].get<bool>());  // the stop goes on through the fault
  EXPECT_EQ(d.wait_exit(40), 0) << d.file("stderr.txt");
  // The ramp, cut short by the fault, and one ramp length (10 s) of the reaction at most.
  EXPECT_LT(seconds_since(t0), 2 * 10.0 + 3.0);
  EXPECT_THAT(d.file("stdout.txt"), HasSubstr("fault: stale feedback")) << d.file("stdout.txt");
}

TEST(DaemonSafety, ASecondStopSignalEndsTheStopAtOnce) {
  for (const int second : {SIGTERM, SIGINT}) {
    const std::string name = second == SIGTERM ? "SIGTERM" : "SIGINT";
    const std::string dir = temp_dir("second_" + name);
    DaemonYaml y;
    y.disable_action = "ramp";
    y.stop_ramp_s = 30.0;
    ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", y);
    DaemonProcess d(dir + "/ctracc.yaml", dir, {"--enable"});
    ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");
    d.signal(SIGTERM);
    // To rest, then a 30 s ramp: the stop is still under way a while later.
    const json stopping =
        d.wait_for([](const json& s) { return s.value("state", "") == "disabling"; }, 10);
    ASSERT_EQ(stopping.value("state", ""), "disabling") << stopping.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const json still = d.command("status");
    EXPECT_EQ(still["state"], "disabling");
    EXPECT_TRUE(still["stopping"].get<bool>());
    const auto t0 = Clock::now();
    d.signal(second);
    EXPECT_EQ(d.wait_exit(10), 0) << d.file("stderr.txt");
    EXPECT_LT(seconds_since(t0), 3.0) << name;
    EXPECT_THAT(d.file("stderr.txt"), HasSubstr("second " + name + ": ending the loop now"))
        << d.file("stderr.txt");
    EXPECT_THAT(d.file("stdout.txt"), HasSubstr("Θ saved to "));
  }
}

TEST(DaemonSafety, ReloadStormAgainstATrackingArm) {
  // Each reload changes the controller (same rule bases: Θ is carried over at the swap) and the
  // limits. Under ASan this used to read the freed old controller after some hundreds.
  const std::string dir = temp_dir("reload_storm");
  const std::string config = dir + "/ctracc.yaml";
  DaemonYaml a, b;
  b.kv = 390;
  b.tracking_error_limit_rad = 0.45;
  ctracc::test::write_daemon_yaml(config, a);
  DaemonProcess d(config, dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");
  int applied = 0;
  for (int k = 0; k < 600; ++k) {
    ctracc::test::write_daemon_yaml(config, k % 2 ? a : b);
    const json reply = d.command("reload");
    ASSERT_TRUE(reply.value("ok", false)) << k << ": " << reply.dump() << d.file("stderr.txt");
    EXPECT_EQ(reply["theta"], "kept");
    EXPECT_EQ(reply["applied"], json({"controller.kv", "safety.tracking_error_limit_rad"}));
    ++applied;
  }
  const json status = d.command("status");
  EXPECT_EQ(status["state"], "tracking") << status.dump();
  EXPECT_EQ(status["reloads"]["applied"], applied);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0) << d.file("stderr.txt");
}

TEST(DaemonSafety, AReloadRacingAFaultKeepsTheLatch) {
  // A shove on joint 1 (2000 N m from outside, against the 250 N m the drive has) at 0.5 s of
  // plant time drives it past the guard's 4 rad/s; reloads keep arriving around that moment.
  const std::string dir = temp_dir("reload_vs_fault");
  const std::string config = dir + "/ctracc.yaml";
  DaemonYaml a, b;
  a.extra_sim =
      "    external_torque:\n      - {joint: 1, torque_Nm: 2000, start_s: 0.5, end_s: 1}\n";
  b = a;
  b.kv = 390;
  ctracc::test::write_daemon_yaml(config, a);
  DaemonProcess d(config, dir, {"--enable"});
  ASSERT_TRUE(d.wait_for([](const json& s) { return s.contains("state"); }, 30).is_object());
  bool faulted = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (int k = 0; !faulted && std::chrono::steady_clock::now() < give_up; ++k) {
    ctracc::test::write_daemon_yaml(config, k % 2 ? a : b);
    d.command("reload");
    const json s = d.command("status");
    if (s.value("state", "") == "faulted") {
      faulted = true;
      ASSERT_FALSE(s["fault"].is_null()) << s.dump();
      EXPECT_EQ(s["fault"]["cause"], "velocity limit");
    }
  }
  ASSERT_TRUE(faulted);
  // More reloads while faulted: the latch, its post-mortem and its reaction stay.
  for (int k = 0; k < 50; ++k) {
    ctracc::test::write_daemon_yaml(config, k % 2 ? a : b);
    EXPECT_TRUE(d.command("reload").value("ok", false));
    const json s = d.command("status");
    ASSERT_EQ(s["state"], "faulted") << s.dump();
    ASSERT_FALSE(s["fault"].is_null()) << s.dump();
    // The damping reaction τ = −5 q̇ (within the effort limits), not zero torque, in the
    // same published tick.
    for (int j = 0; j < 2; ++j) {
      const double dq = s["dq"][j].get<double>();
      const double limit = j == 0 ? 250.0 : 150.0;  // the URDF's effort limits
      EXPECT_DOUBLE_EQ(s["tau"][j].get<double>(), std::clamp(-5.0 * dq, -limit, limit));
    }
  }
  const json dump = d.command("dump");
  ASSERT_TRUE(dump.value("ok", false)) << dump.dump();
  EXPECT_EQ(dump["fault"]["cause"], "velocity limit");
  const auto& last = dump["rows"].back();
  for (int j = 0; j < 2; ++j) {  // t, then qd q dqd dq tau rho per joint (dq at 4, τ at 5)
    const double dq = last[4 + 6 * j].get<double>();
    const double limit = j == 0 ? 250.0 : 150.0;
    EXPECT_DOUBLE_EQ(last[5 + 6 * j].get<double>(), std::clamp(-5.0 * dq, -limit, limit));
  }
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0) << d.file("stderr.txt");
}

TEST(DaemonSafety, FrequentReloadsDoNotHideStaleFeedback) {
  // Feedback stops at 2 s; 200 ticks (0.2 s) later the guard must latch, whatever reloads do.
  const std::string dir = temp_dir("reload_vs_stale");
  const std::string config = dir + "/ctracc.yaml";
  DaemonYaml a;
  a.feedback_stops_after_s = "2.0";
  a.stale_feedback_ticks = 200;
  DaemonYaml b = a;
  b.kv = 390;
  b.tracking_error_limit_rad = 0.45;
  ctracc::test::write_daemon_yaml(config, a);
  DaemonProcess d(config, dir, {"--enable"});
  ASSERT_TRUE(d.wait_for([](const json& s) { return s.contains("state"); }, 30).is_object());
  json s;
  for (int k = 0; k < 200; ++k) {
    ctracc::test::write_daemon_yaml(config, k % 2 ? a : b);
    d.command("reload");
    s = d.command("status");
    if (s.value("state", "") == "faulted") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(s.value("state", ""), "faulted") << s.dump();
  EXPECT_EQ(s["fault"]["cause"], "stale feedback");
  // The plant stops answering at its 2.0 s, i.e. after 2000 ticks (one period per tick); the
  // fault latches once 200 periods of wall time have passed since, that is within 200 ticks
  // (fewer when the loop misses periods), not later: reloads do not restart the count.
  EXPECT_GE(s["fault"]["tick"].get<int>(), 2000) << s.dump();
  EXPECT_LE(s["fault"]["tick"].get<int>(), 2000 + 200 + 5) << s.dump();
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
}

TEST(DaemonSafety, AReloadIsAllOrNothingAndSaysWhatChanged) {
  const std::string dir = temp_dir("reload_keys");
  const std::string config = dir + "/ctracc.yaml";
  DaemonYaml a;
  ctracc::test::write_daemon_yaml(config, a);
  DaemonProcess d(config, dir);
  ASSERT_TRUE(d.wait_for_state("disabled", 30)) << d.file("stderr.txt");

  // Nothing changed.
  json reply = d.command("reload");
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_EQ(reply["applied"], json::array());
  EXPECT_EQ(reply["theta"], "unchanged");

  // A live key together with keys that need a restart: refused, naming them; nothing applied.
  DaemonYaml b = a;
  b.kp = 30000;
  b.gravity_m_s2 = "[0, 0, -9.7]";
  b.stop_ramp_s = 1.0;
  b.telemetry_decimation = 2;
  b.extra_loop = "  fifo_priority: 10\n";
  ctracc::test::write_daemon_yaml(config, b);
  reply = d.command("reload");
  ASSERT_FALSE(reply.value("ok", true)) << reply.dump();
  EXPECT_EQ(reply["refused"], json({"loop.fifo_priority", "loop.stop_ramp_s", "robot.gravity_m_s2",
                                    "telemetry.decimation"}))
      << reply.dump();
  EXPECT_EQ(reply["error"], config +
                                ": loop.fifo_priority, loop.stop_ramp_s, robot.gravity_m_s2, "
                                "telemetry.decimation: changed; needs a restart (nothing applied)");
  // The running configuration is still `a`: reloading `a` changes nothing.
  ctracc::test::write_daemon_yaml(config, a);
  reply = d.command("reload");
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_EQ(reply["applied"], json::array()) << reply.dump();

  // Live keys only: applied, listed; the limits in force show in status.
  DaemonYaml c = a;
  c.kp = 30000;
  c.velocity_limit_rad_s = "[3, 4]";
  ctracc::test::write_daemon_yaml(config, c);
  reply = d.command("reload");
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  // The moves' limit follows the guard's down (80 % of it by default).
  EXPECT_EQ(reply["applied"],
            json({"controller.kp", "motion.max_velocity_rad_s", "safety.velocity_limit_rad_s"}));
  EXPECT_EQ(reply["theta"], "kept");
  const json s = d.command("status");
  EXPECT_EQ(s["limits"]["velocity_limit_rad_s"], json({3.0, 4.0})) << s.dump();
  EXPECT_EQ(s["motion"]["max_velocity_rad_s"], json({0.8 * 3.0, 0.8 * 4.0})) << s.dump();
  EXPECT_EQ(s["reloads"]["applied"], 3);
  EXPECT_EQ(s["reloads"]["refused"], 1);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
}

TEST(DaemonSafety, ASecondDaemonOnTheSameStateDirectoryExits1NamingTheFirst) {
  const std::string dir = temp_dir("state_lock");
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", DaemonYaml{});
  DaemonProcess first(dir + "/ctracc.yaml", dir);
  ASSERT_TRUE(first.wait_for_state("disabled", 30)) << first.file("stderr.txt");
  // Its own socket and log, the same state directory.
  DaemonProcess second(dir + "/ctracc.yaml", dir + "/second", {}, dir);
  EXPECT_EQ(second.wait_exit(30), 1);
  EXPECT_THAT(second.file("stderr.txt"), HasSubstr(dir + ": held by another ctraccd (pid " +
                                                   std::to_string(first.pid()) + ")"))
      << second.file("stderr.txt");
  EXPECT_EQ(first.command("status")["state"], "disabled");  // the first runs on, untouched
  first.signal(SIGTERM);
  EXPECT_EQ(first.wait_exit(30), 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/theta.json"));
}

TEST(DaemonSafety, CheckConfigRefusesWhatStartWouldRefuse) {
  // A --socket path longer than sun_path holds: refused by the check as by the start, status 2.
  const std::string dir = temp_dir("check_socket");
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", DaemonYaml{});
  const std::string long_path = dir + "/" + std::string(120, 's') + ".sock";
  const auto r =
      ctracc::test::run_command(std::string(CTRACC_BINARY_DIR "/src/app/ctraccd") +
                                " --check-config " + dir + "/ctracc.yaml --socket " + long_path);
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("--socket: '" + long_path + "' has "));
  EXPECT_THAT(r.err, HasSubstr("a Unix socket path has at most 107"));
}

TEST(DaemonSafety, ABrokenPipeOnItsOutputDoesNotKillTheDaemon) {
  // `ctraccd ... 2>&1 | head -1` once head has gone: every later log line writes to a pipe
  // without a reader. Started with SIGPIPE at its default (whatever this test inherited), the
  // daemon must run its configured second of tracking and exit 0, not die of SIGPIPE.
  const std::string dir = temp_dir("broken_pipe");
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", DaemonYaml{});
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGPIPE, SIG_DFL);
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    const std::string config = dir + "/ctracc.yaml", socket = dir + "/ctracc.sock",
                      log = dir + "/log.csv";
    ::execl(CTRACC_BINARY_DIR "/src/app/ctraccd", "ctraccd", "--config", config.c_str(), "--socket",
            socket.c_str(), "--log", log.c_str(), "--state-dir", dir.c_str(), "--enable",
            "--duration", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  ::close(fds[0]);  // no reader from here on
  int status = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  pid_t done = 0;
  while ((done = ::waitpid(pid, &status, WNOHANG)) == 0 && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (done == 0) ::kill(pid, SIGKILL), ::waitpid(pid, &status, 0);
  ASSERT_EQ(done, pid) << "ctraccd did not end";
  EXPECT_FALSE(WIFSIGNALED(status)) << "killed by signal " << WTERMSIG(status);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/theta.json"));  // it stopped cleanly
}

TEST(DaemonSafety, ATelemetryLogThatIsAFifoIsRefusedAtStartNotWrittenOrWaitedOn) {
  // `--log` a FIFO: once its reader left, every telemetry write would meet a pipe without a
  // reader (EPIPE; SIGPIPE used to kill the tracking daemon), and without a reader the open
  // used to block the start for ever. The telemetry log is a regular file (it is rotated, and
  // a crashed run's log is kept): a FIFO is refused at once, with or without a reader, before
  // the drives are enabled, naming the path.
  const std::string dir = temp_dir("log_fifo");
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", DaemonYaml{});
  const std::string fifo = dir + "/log.csv";  // the --log path DaemonProcess passes
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const bool with_reader : {true, false}) {
    const int reader = with_reader ? ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC) : -1;
    if (with_reader) {
      ASSERT_GE(reader, 0);
    }
    const auto t0 = Clock::now();
    DaemonProcess d(dir + "/ctracc.yaml", dir, {"--enable"});
    EXPECT_EQ(d.wait_exit(10), 1) << d.file("stderr.txt");
    EXPECT_LT(seconds_since(t0), 5.0);
    EXPECT_THAT(d.file("stderr.txt"), HasSubstr(fifo + ": is a FIFO, not a regular file"));
    EXPECT_THAT(d.file("stdout.txt"), Not(HasSubstr("tracking")));
    if (with_reader) {
      char byte = 0;
      EXPECT_LE(::read(reader, &byte, 1), 0) << "the daemon wrote to the FIFO";
      ::close(reader);
    }
  }
}

TEST(DaemonSafety, HostileFilesOnReloadAreRefusedWhileTheArmTracksOn) {
  // What used to crash or hang a running daemon, reloaded from ctraccctl and by SIGHUP, with the
  // threads other than the loop on 64 KiB stacks: YAML nested 200 deep (a crash), a URDF whose
  // joints form a cycle (the control thread spun holding the control mutex: status timed out
  // and SIGTERM was ignored), and a URDF of 3000 nested elements (a segfault on the control
  // thread's small stack). Each must be refused quickly, naming the file and the defect, and
  // the arm must go on tracking under the running configuration.
  const std::string dir = temp_dir("hostile_reload");
  DaemonYaml y;
  // The smallest stack the configuration allows (4x under the sanitizers, whose frames are
  // larger: sanitizer_stack_scale.hpp).
  y.extra_loop =
      "  other_thread_stack_kib: " + std::to_string(64 * ctracc::test::kStackScale) + "\n";
  const std::string config = dir + "/ctracc.yaml";
  const std::string good = ctracc::test::daemon_yaml_text(y);
  { std::ofstream(config) << good; }
  DaemonProcess d(config, dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");

  const std::string nominal = CTRACC_SOURCE_DIR "/config/urdf/two_link_paper_nominal.urdf";
  const auto with_robot_urdf = [&](const std::string& urdf_path, const std::string& more) {
    std::string t = good;
    const std::size_t at = t.find(nominal);
    EXPECT_NE(at, std::string::npos);
    t.replace(at, nominal.size(), urdf_path);
    return t.replace(t.find("\n", at) + 1, 0, more);
  };
  const std::string limit = R"(<limit effort="1" velocity="1" lower="-1" upper="1"/>)";
  {
    std::ofstream(dir + "/cycle.urdf")
        << "<robot name=\"cycle\"><link name=\"A\"/><link name=\"B\"/>"
        << "<joint name=\"joint1\" type=\"revolute\"><parent link=\"A\"/><child link=\"B\"/>"
        << "<axis xyz=\"0 0 1\"/>" << limit << "</joint>"
        << "<joint name=\"joint2\" type=\"revolute\"><parent link=\"B\"/><child link=\"A\"/>"
        << "<axis xyz=\"0 0 1\"/>" << limit << "</joint></robot>\n";
    std::string deep = "<robot name=\"deep\"><link name=\"A\">";
    for (int i = 0; i < 3000; ++i) deep += "<visual>";
    for (int i = 0; i < 3000; ++i) deep += "</visual>";
    std::ofstream(dir + "/deep.urdf") << deep << "</link></robot>\n";
  }
  struct Hostile {
    std::string name, text, reason;
  };
  const std::vector<Hostile> hostile{
      {"YAML nested 200 deep",
       good + "extra: " + std::string(200, '[') + std::string(200, ']') + "\n",
       "nested deeper than"},
      {"a kinematic cycle", with_robot_urdf(dir + "/cycle.urdf", "  base_link: A\n"),
       "kinematic cycle"},
      {"3000 nested URDF elements", with_robot_urdf(dir + "/deep.urdf", ""),
       "XML nested deeper than"},
  };
  int refused = 0;
  for (const Hostile& h : hostile) {
    for (const bool by_signal : {false, true}) {
      SCOPED_TRACE(h.name + (by_signal ? ", by SIGHUP" : ", by the reload command"));
      { std::ofstream(config + ".tmp") << h.text; }
      std::filesystem::rename(config + ".tmp", config);
      const auto t0 = Clock::now();
      if (by_signal) {
        d.signal(SIGHUP);
      } else {
        const json reply = d.command("reload");
        EXPECT_FALSE(reply.value("ok", true)) << reply.dump();
        EXPECT_THAT(reply.value("error", ""), HasSubstr(h.reason)) << reply.dump();
      }
      ++refused;
      const json status = d.wait_for(
          [&](const json& s) {
            return s.contains("reloads") && s["reloads"].value("refused", 0) >= refused;
          },
          10);
      EXPECT_LT(seconds_since(t0), 5.0);
      ASSERT_TRUE(status.contains("reloads")) << "no status: " << d.file("stderr.txt");
      EXPECT_EQ(status["reloads"].value("refused", 0), refused) << status.dump();
      EXPECT_EQ(status["reloads"].value("applied", -1), 0) << status.dump();
      EXPECT_EQ(status.value("state", ""), "tracking") << status.dump();
      EXPECT_TRUE(status["fault"].is_null()) << status.dump();
    }
  }
  EXPECT_THAT(d.file("stdout.txt") + d.file("stderr.txt"), HasSubstr("kinematic cycle"));
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0) << d.file("stderr.txt");
}

}  // namespace
