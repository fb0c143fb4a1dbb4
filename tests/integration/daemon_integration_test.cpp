// ctraccd as a user runs it: a process on the sim HAL, driven through its control socket and
// signals. Timing on this shared machine is loose, so the tests wait for states rather than
// count milliseconds.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "../app/run_command.hpp"
#include "daemon_process.hpp"

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using ctracc::test::DaemonProcess;

const std::string kFixtures = CTRACC_SOURCE_DIR "/tests/fixtures/config/";

std::string temp_dir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/ctraccd_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(Daemon, StartsDisabledThenEnablesTracksAndStopsOnSigterm) {
  const std::string dir = temp_dir("lifecycle");
  DaemonProcess d(kFixtures + "daemon_sim.yaml", dir);
  ASSERT_GT(d.pid(), 0);
  ASSERT_TRUE(d.wait_for_state("disabled", 20)) << d.file("stderr.txt");
  auto status = d.command("status");
  EXPECT_TRUE(status["ok"].get<bool>());
  EXPECT_TRUE(status["fault"].is_null());
  EXPECT_EQ(status["joints"], nlohmann::json::array({"joint1", "joint2"}));

  auto reply = d.command("enable");
  ASSERT_TRUE(reply["ok"].get<bool>()) << reply.dump();
  EXPECT_EQ(reply["state"], "holding");
  reply = d.command("track");
  ASSERT_TRUE(reply["ok"].get<bool>()) << reply.dump();
  EXPECT_GT(reply["approach_s"].get<double>(), 0.0);
  ASSERT_TRUE(d.wait_for_state("tracking", 20))
      << d.command("status").dump() << d.file("stderr.txt");
  // Tracking the paper trajectory: the error stays inside the guard's 0.5 rad.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  status = d.command("status");
  EXPECT_EQ(status["state"], "tracking") << status.dump();
  // Ticks advance (how many depends on the machine: overruns skip whole periods, and the
  // sanitizer build is several times slower).
  EXPECT_GT(status["ticks"].get<std::uint64_t>(), 200u);
  EXPECT_EQ(status["latency"]["wake_ns"]["count"].get<std::uint64_t>(),
            status["ticks"].get<std::uint64_t>());
  EXPECT_EQ(status["log"]["dropped"].get<std::uint64_t>(), 0u);

  // A second enable is refused with the reason; the daemon runs on.
  reply = d.command("enable");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_EQ(reply["error"], "cannot enable while tracking");
  // Malformed requests get an error reply.
  EXPECT_FALSE(d.command("fly")["ok"].get<bool>());
  EXPECT_FALSE(d.request(nlohmann::json::array({1, 2}))["ok"].get<bool>());

  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0) << d.file("stderr.txt");
  const std::string out = d.file("stdout.txt");
  EXPECT_THAT(out, HasSubstr("ctraccd stopped after"));
  EXPECT_THAT(out, HasSubstr("0 dropped"));
  // The log is complete: one row per tick, every row whole.
  const std::string log = d.file("log.csv");
  const auto rows = std::count(log.begin(), log.end(), '\n') - 1;
  EXPECT_GT(rows, 200);
  EXPECT_EQ(log.back(), '\n');
  EXPECT_THAT(out, HasSubstr(std::to_string(rows) + " rows written"));
  // Θ was saved to the state directory, and a second start with the same controller takes it.
  EXPECT_THAT(out, HasSubstr("Θ saved to "));
  EXPECT_TRUE(std::filesystem::exists(dir + "/theta.json"));
  DaemonProcess again(kFixtures + "daemon_sim.yaml", dir);
  ASSERT_TRUE(again.wait_for_state("disabled", 20)) << again.file("stderr.txt");
  EXPECT_THAT(again.file("stderr.txt"), HasSubstr("Θ restored from " + dir + "/theta.json"))
      << again.file("stderr.txt");
  again.signal(SIGTERM);
  EXPECT_EQ(again.wait_exit(30), 0);
}

TEST(Daemon, ReloadsAGoodConfigAndRejectsABadOne) {
  const std::string dir = temp_dir("reload");
  std::filesystem::create_directories(dir);
  const std::string config = dir + "/ctracc.yaml";
  const auto install = [&](const std::string& fixture) {
    std::string text = DaemonProcess::read_text(kFixtures + fixture);
    // Paths in the fixtures are relative to tests/fixtures/config.
    const std::string rel = "../../../config/urdf/";
    for (std::size_t at; (at = text.find(rel)) != std::string::npos;)
      text.replace(at, rel.size(), CTRACC_SOURCE_DIR "/config/urdf/");
    std::ofstream(config) << text;
  };
  install("daemon_sim.yaml");
  DaemonProcess d(config, dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 20)) << d.file("stderr.txt");

  install("daemon_sim_reload_good.yaml");
  auto reply = d.command("reload");
  EXPECT_TRUE(reply["ok"].get<bool>()) << reply.dump();
  EXPECT_EQ(reply["theta"], "kept");  // only Kp changed: the rule bases and their Θ stay

  install("daemon_sim_reload_bad.yaml");
  reply = d.command("reload");
  ASSERT_FALSE(reply["ok"].get<bool>());
  EXPECT_THAT(reply["error"].get<std::string>(), HasSubstr("controller")) << reply.dump();
  EXPECT_EQ(d.command("status")["state"], "tracking");  // the old configuration keeps running

  // SIGHUP with the bad file: rejected, logged once as ctraccctl's reload was (its event, the
  // same words), still tracking.
  const auto refusals = [&] {
    const std::string text = d.file("stderr.txt");
    std::size_t n = 0;
    for (std::size_t at = 0; (at = text.find("reload refused", at)) != std::string::npos; ++at) ++n;
    return n;
  };
  const auto refused_before = d.command("status")["reloads"]["refused"].get<int>();
  ASSERT_EQ(refused_before, 1);
  d.signal(SIGHUP);
  const auto after = d.wait_for(
      [](const nlohmann::json& st) { return st["reloads"]["refused"].get<int>() == 2; }, 10);
  ASSERT_EQ(after["reloads"]["refused"], 2) << "SIGHUP's reload was not counted: " << after.dump();
  EXPECT_EQ(after["state"], "tracking");
  // The event reaches stderr through the event log's thread (it polls every few ms).
  for (int i = 0; i < 200 && refusals() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // a second line would be here now
  EXPECT_EQ(refusals(), 2u) << "one line per refused reload, whatever asked for it:\n"
                            << d.file("stderr.txt");

  d.signal(SIGINT);
  EXPECT_EQ(d.wait_exit(30), 0);
}

TEST(Daemon, StaleFeedbackLatchesAFaultWithItsReactionAndPostMortem) {
  DaemonProcess d(kFixtures + "daemon_feedback_stops.yaml", temp_dir("stale"), {"--enable"});
  const auto status =
      d.wait_for([](const nlohmann::json& s) { return s.value("state", "") == "faulted"; }, 30);
  ASSERT_EQ(status.value("state", ""), "faulted") << status.dump() << d.file("stderr.txt");
  EXPECT_EQ(status["fault"]["cause"], "stale feedback");
  EXPECT_EQ(status["fault"]["joint"], 1);
  EXPECT_GE(status["fault"]["value"].get<double>(), 20.0);  // ticks old, the configured limit

  // Latched: enable is refused until reset.
  EXPECT_EQ(d.command("enable")["error"], "cannot enable while faulted (reset first)");
  const auto dump = d.command("dump");
  ASSERT_TRUE(dump["ok"].get<bool>()) << dump.dump();
  EXPECT_EQ(dump["columns"][0], "t");
  // The telemetry log's columns (t, then qd q dqd dq tau rho per joint, state), then tau_req.
  EXPECT_EQ(dump["columns"].size(), 16u);
  EXPECT_EQ(dump["columns"][4], "dq1");
  EXPECT_EQ(dump["columns"][5], "tau1");
  EXPECT_GT(dump["rows"].size(), 100u);
  // The reaction (damping, on a velocity that no longer updates) is in the last rows.
  const auto& last = dump["rows"].back();
  EXPECT_DOUBLE_EQ(last[5].get<double>(), std::clamp(-5.0 * last[4].get<double>(), -250.0, 250.0));

  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
  EXPECT_THAT(d.file("stdout.txt"), HasSubstr("fault: stale feedback (joint 1"))
      << d.file("stdout.txt");
}

TEST(Daemon, EstopAndReset) {
  DaemonProcess d(kFixtures + "daemon_sim.yaml", temp_dir("estop"), {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 20)) << d.file("stderr.txt");
  auto reply = d.command("estop");
  EXPECT_TRUE(reply["ok"].get<bool>());
  EXPECT_EQ(reply["state"], "faulted");
  EXPECT_EQ(d.command("status")["fault"]["cause"], "emergency stop");
  reply = d.command("reset");
  EXPECT_EQ(reply["state"], "disabled") << reply.dump();
  EXPECT_TRUE(d.command("enable")["ok"].get<bool>());
  EXPECT_TRUE(d.command("track")["ok"].get<bool>());
  EXPECT_TRUE(d.wait_for_state("tracking", 20));
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
}

// The operator's tool against the running daemon.
ctracc::test::CommandResult ctraccctl(const DaemonProcess& d, const std::string& args) {
  return ctracc::test::run_command(std::string(CTRACC_BINARY_DIR "/src/app/ctraccctl --socket ") +
                                   d.socket_path() + " " + args);
}

TEST(Daemon, DrivenThroughCtraccctl) {
  const std::string dir = temp_dir("ctraccctl");
  DaemonProcess d(kFixtures + "daemon_sim.yaml", dir);
  ASSERT_TRUE(d.wait_for_state("disabled", 20)) << d.file("stderr.txt");
  auto r = ctraccctl(d, "status");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("disabled"));
  r = ctraccctl(d, "enable");
  EXPECT_EQ(r.status, 0) << r.err;
  r = ctraccctl(d, "track");
  EXPECT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(d.wait_for_state("tracking", 20));
  r = ctraccctl(d, "stats --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto stats = nlohmann::json::parse(r.out);
  EXPECT_EQ(stats["state"], "tracking");
  EXPECT_GT(stats["latency"]["wake_ns"]["count"].get<std::uint64_t>(), 0u);
  r = ctraccctl(d, "enable");  // refused: already tracking
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("cannot enable while tracking"));
  r = ctraccctl(d, "estop");
  EXPECT_EQ(r.status, 0) << r.err;
  r = ctraccctl(d, "dump --out " + dir + "/postmortem.csv");
  EXPECT_EQ(r.status, 0) << r.err;
  const std::string csv = DaemonProcess::read_text(dir + "/postmortem.csv");
  // The telemetry log's columns, then the torque asked for.
  EXPECT_EQ(csv.rfind("t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state,tau_req1,"
                      "tau_req2\n",
                      0),
            0u)
      << csv.substr(0, 200);
  const auto rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_GT(rows, 100);
  // Up to the estop the daemon approached the trajectory's start and tracked it.
  const std::string last_row = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
  EXPECT_THAT(last_row, HasSubstr(",tracking,"));
  EXPECT_THAT(csv, Not(HasSubstr(",faulted,")));
  // `ctracc report` reads the dump as it reads a log.
  const auto report =
      ctracc::test::run_ctracc("report " + dir + "/postmortem.csv --state all --json");
  ASSERT_EQ(report.status, 0) << report.err;
  const auto metrics = nlohmann::json::parse(report.out);
  EXPECT_EQ(metrics["rows_counted"].get<long>(), rows);
  EXPECT_EQ(metrics["short_window"], true);
  EXPECT_TRUE(metrics["warnings"].empty()) << metrics.dump();
  r = ctraccctl(d, "reset");
  EXPECT_EQ(r.status, 0) << r.err;
  r = ctraccctl(d, "disable");
  EXPECT_EQ(r.status, 0) << r.err;
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
  r = ctraccctl(d, "status");  // no daemon any more
  EXPECT_EQ(r.status, 3);
}

TEST(Daemon, RunsForAConfiguredDurationAndExitsByItself) {
  DaemonProcess d(kFixtures + "daemon_sim.yaml", temp_dir("duration"),
                  {"--enable", "--duration", "1"});
  EXPECT_EQ(d.wait_exit(60), 0) << d.file("stderr.txt");
  EXPECT_THAT(d.file("stdout.txt"), HasSubstr("fault: none"));
}

// A trajectory shorter than the duration (here a hold, which ends at once): the run still
// ends by itself, the duration after tracking began, holding meanwhile.
TEST(Daemon, ADurationLongerThanTheTrajectoryStillEndsTheRun) {
  const std::string config_dir = temp_dir("duration_hold_config");
  std::filesystem::create_directories(config_dir);
  const std::string config = config_dir + "/hold.yaml";
  {
    std::ifstream in(kFixtures + "daemon_sim.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const std::string sinusoids = "  type: sinusoids\n  period_s: 6.283185307179586\n";
    const auto at = yaml.find(sinusoids);
    ASSERT_NE(at, std::string::npos);
    yaml.replace(at, sinusoids.size(), "  type: hold\n  hold_position_rad: [0.5, -0.5]\n");
    // Absolute paths: the copy lives elsewhere.
    for (std::string::size_type p = 0; (p = yaml.find("../../../", p)) != std::string::npos;)
      yaml.replace(p, 9, std::string(CTRACC_SOURCE_DIR) + "/");
    std::ofstream out(config);
    out << yaml;
    ASSERT_TRUE(out.flush()) << config;
  }
  DaemonProcess d(config, temp_dir("duration_hold"), {"--enable", "--duration", "1.5"});
  ASSERT_EQ(d.wait_exit(30), 0) << d.file("stderr.txt");
  const std::string out = d.file("stdout.txt");
  EXPECT_THAT(out, HasSubstr("fault: none"));
  // Approach, 1.5 s from the start of tracking, and the stop: under 4 s of loop time.
  const auto at = out.find("ticks (");
  ASSERT_NE(at, std::string::npos) << out;
  const double loop_s = std::atof(out.c_str() + at + 7);
  EXPECT_GE(loop_s, 1.5) << out;
  EXPECT_LT(loop_s, 4.0) << out;
}

TEST(Daemon, BadConfigIsOneLineAndStatus2) {
  DaemonProcess d(kFixtures + "bad_unknown_key.yaml", temp_dir("badconfig"));
  EXPECT_EQ(d.wait_exit(30), 2);
  EXPECT_EQ(d.file("stderr.txt"),
            kFixtures + "bad_unknown_key.yaml: controller.kd: unknown key (line 5)\n");
}

TEST(Daemon, CheckConfig) {
  DaemonProcess ok(kFixtures + "daemon_sim.yaml", temp_dir("check_ok"), {"--check-config"});
  EXPECT_EQ(ok.wait_exit(30), 0);
  EXPECT_THAT(ok.file("stdout.txt"), HasSubstr(": OK (2 joints, case ctracc, 1000 Hz)"));
  DaemonProcess bad(kFixtures + "bad_riccati.yaml", temp_dir("check_bad"), {"--check-config"});
  EXPECT_EQ(bad.wait_exit(30), 2);
  EXPECT_THAT(bad.file("stderr.txt"), HasSubstr("bad_riccati.yaml: controller: "))
      << bad.file("stderr.txt");
}

TEST(Daemon, CheckConfigTakesTheFileAsItsValue) {
  // The documented form `ctraccd --check-config FILE` (no --config).
  const std::string out =
      ctracc::test::run_command(CTRACC_BINARY_DIR "/src/app/ctraccd --check-config " + kFixtures +
                                "socketcan_cia402.yaml")
          .out;
  EXPECT_THAT(out, HasSubstr("socketcan_cia402.yaml: OK (2 joints, case ctracc, 250 Hz)")) << out;
  // The bus-load estimate of hal.socketcan is part of the check.
  EXPECT_THAT(out, HasSubstr("bus load: vcan0: "));
}

TEST(Daemon, ADriveBusThatCannotStartIsAClearErrorAndStatus1) {
  // The CiA 402 test configuration on an interface no machine has: start() fails before the
  // loop runs (no PF_CAN here, or no such interface where there is), and the daemon says why
  // and exits 1 instead of crashing on the way out.
  const std::string dir = temp_dir("nobus");
  std::filesystem::create_directories(dir);
  std::ifstream in(kFixtures + "socketcan_cia402.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto replace_all = [&yaml](const std::string& from, const std::string& to) {
    for (std::size_t at = yaml.find(from); at != std::string::npos;
         at = yaml.find(from, at + to.size()))
      yaml.replace(at, from.size(), to);
  };
  replace_all("../../../config/urdf/", CTRACC_SOURCE_DIR "/config/urdf/");
  replace_all("name: vcan0", "name: nocan9");
  const std::string config = dir + "/nobus.yaml";
  std::ofstream(config) << yaml;
  DaemonProcess d(config, dir + "/run");
  EXPECT_EQ(d.wait_exit(30), 1) << d.file("stderr.txt");
  const std::string err = d.file("stderr.txt");
  EXPECT_THAT(err, HasSubstr("ctraccd: CAN interface 'nocan9'"));
}

}  // namespace
