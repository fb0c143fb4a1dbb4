// The motion interface as an application or an operator uses it, on the sim HAL (the paper's
// arm under gravity, its nominal model off the true one): enable holds, move goes where it is
// told in the time it is given, a move into a running move never makes the reference jump,
// disable comes to rest and then brakes (or drops the torque where configured), SIGTERM while
// moving comes to rest before the process ends, and senseless commands are refused with a
// reason. Checked on the daemon's replies and on its telemetry log.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../app/run_command.hpp"
#include "daemon_process.hpp"
#include "daemon_yaml.hpp"
#include "motion_daemon.hpp"

namespace {

using ::testing::HasSubstr;

using ctracc::test::DaemonProcess;
using ctracc::test::DaemonYaml;
using ctracc::test::Row;
using ctracc::test::run_ctracc;
using Daemon = ctracc::test::MotionDaemon;
using nlohmann::json;

TEST(DaemonMotion, EnableHoldsWhereTheArmIsUnderGravity) {
  // The controller's nominal model is not the plant (masses, friction, a disturbance): the
  // full law holds the position the arm had when enabled, within 1 mrad over 5 s (the arm
  // only under gravity here: no friction, no disturbance).
  DaemonYaml y;
  y.friction_and_disturbance = false;
  Daemon d("hold", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  const json reply = d.process.command("enable");
  ASSERT_EQ(reply["state"], "holding") << reply.dump();
  const double t_enable = d.loop_time();
  std::this_thread::sleep_for(std::chrono::milliseconds(5600));
  EXPECT_EQ(d.process.command("status")["state"], "holding");
  const std::vector<Row> rows = d.stop_and_read_log();
  const Row* first = nullptr;
  double drift = 0.0, reference_moves = 0.0;
  for (const Row& r : rows) {
    if (r.t < t_enable + 0.3 || r.t > t_enable + 5.3) continue;
    if (first == nullptr) first = &r;
    for (int j = 0; j < 2; ++j) {
      drift = std::max(drift, std::abs(r.q[j] - first->q[j]));
      reference_moves = std::max(reference_moves, std::abs(r.qd[j] - first->qd[j]));
    }
  }
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(reference_moves, 0.0);  // the reference stands still
  EXPECT_LT(drift, 1e-3) << "rad over 5 s";
}

TEST(DaemonMotion, AMoveReachesItsTargetInTheRequestedTime) {
  DaemonYaml y;
  y.friction_and_disturbance = false;  // the arm under gravity, the nominal model's mismatch
  Daemon d("move", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  const json target = {0.3, -0.2};
  const json reply = d.move(target, 1.5);
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_EQ(reply["state"], "moving");
  EXPECT_DOUBLE_EQ(reply["duration_s"].get<double>(), 1.5);
  // A status read after the reply shows the move (the reply waits for the loop to publish it).
  EXPECT_EQ(d.process.command("status")["state"], "moving");
  const double t_move = d.loop_time();
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  // It settles at the target within 2 mrad (polled against a deadline of 5 s).
  const json held = d.process.wait_for(
      [&](const json& st) {
        return std::abs(st["q"][0].get<double>() - 0.3) < 2e-3 &&
               std::abs(st["q"][1].get<double>() + 0.2) < 2e-3;
      },
      5);
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(held["q"][j].get<double>(), target[j], 2e-3);
  const std::vector<Row> rows = d.stop_and_read_log();
  // The reference arrives 1.5 s after the move started (the status read that dated it came a
  // little after the move: within 0.1 s), and rests there.
  double arrived = -1.0;
  for (const Row& r : rows) {
    if (r.t < t_move - 0.2) continue;
    const bool there = std::abs(r.qd[0] - 0.3) < 1e-9 && std::abs(r.qd[1] + 0.2) < 1e-9 &&
                       r.dqd[0] == 0.0 && r.dqd[1] == 0.0;
    if (there && arrived < 0.0) arrived = r.t;
  }
  ASSERT_GT(arrived, 0.0);
  EXPECT_NEAR(arrived - t_move, 1.5, 0.1);
  // The state column: disabled, holding, the move, holding again, then SIGTERM's stop (and the
  // loop's last tick, stopped), in that order and each once; the moving rows are the 1.5 s of
  // the move.
  std::vector<std::string> phases;
  double first_moving = -1.0, last_moving = -1.0;
  for (const Row& r : rows) {
    if (phases.empty() || phases.back() != r.state) phases.push_back(r.state);
    if (r.state == "moving") {
      if (first_moving < 0.0) first_moving = r.t;
      last_moving = r.t;
    }
  }
  ASSERT_GE(phases.size(), 4u);
  EXPECT_EQ(std::vector<std::string>(phases.begin(), phases.begin() + 4),
            (std::vector<std::string>{"disabled", "holding", "moving", "holding"}));
  for (std::size_t i = 4; i < phases.size(); ++i)
    EXPECT_TRUE(phases[i] == "stopping" || phases[i] == "disabling" || phases[i] == "stopped")
        << phases[i];
  EXPECT_EQ(std::count(phases.begin(), phases.end(), "moving"), 1);
  EXPECT_NEAR(first_moving, t_move, 0.1);
  EXPECT_NEAR(last_moving - first_moving, 1.5, 0.01);
  EXPECT_NEAR(arrived, last_moving, 0.01);  // the reference arrives as the move ends
  // `ctracc report` counts the move's rows when asked for them.
  const auto report = run_ctracc("report " + d.dir + "/log.csv --state moving --json");
  ASSERT_EQ(report.status, 0) << report.err;
  const json m = json::parse(report.out);
  EXPECT_EQ(m["state"], "moving");
  EXPECT_EQ(m["rows_counted"].get<std::size_t>(),
            static_cast<std::size_t>(std::count_if(
                rows.begin(), rows.end(), [](const Row& r) { return r.state == "moving"; })));
  EXPECT_EQ(m["short_window"], true);  // 1.5 s, less than the default period 2π s
}

TEST(DaemonMotion, AMoveIntoARunningMoveNeverMakesTheReferenceJump) {
  Daemon d("blend", DaemonYaml{});
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  const double t_first_move = d.loop_time();
  ASSERT_TRUE(d.move({0.9, 0.7}).value("ok", false));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  ASSERT_EQ(d.process.command("status")["state"], "moving");
  const json again = d.move({-0.5, 0.1});  // back, while the first move is at speed
  ASSERT_TRUE(again.value("ok", false)) << again.dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(d.process.command("hold").value("ok", false));  // and a stop into that one
  ASSERT_TRUE(d.process.wait_for_state("holding", 10)) << d.process.file("stderr.txt");
  // Up to here; after the stop, disabled, the logged reference is the measured position.
  const double t_end = d.loop_time();
  const std::vector<Row> rows = d.stop_and_read_log();
  // Between logged ticks the reference moves no more than its velocity limit allows (4 rad/s,
  // the URDF's) and its velocity changes no more than the acceleration limit (4 rad/s², the
  // default of motion.max_acceleration_rad_s2) allows:
  // position and velocity are continuous through both switches.
  std::size_t checked = 0;
  double worst_v = 0.0, worst_a = 0.0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    // Disabled before: the reference is the measured position itself.
    if (rows[k - 1].t < t_first_move || rows[k].t > t_end) continue;
    const double dt = rows[k].t - rows[k - 1].t;
    if (dt <= 0.0) continue;
    for (int j = 0; j < 2; ++j) {
      worst_v = std::max(worst_v, std::abs(rows[k].qd[j] - rows[k - 1].qd[j]) / dt);
      worst_a = std::max(worst_a, std::abs(rows[k].dqd[j] - rows[k - 1].dqd[j]) / dt);
    }
    ++checked;
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_LE(worst_v, 4.0 * 1.001);
  EXPECT_LE(worst_a, 4.0 * 1.02);  // the discrete difference of a smooth velocity
  EXPECT_GT(worst_v, 0.3);         // it did move
}

TEST(DaemonMotion, DisableBrakesTheArmAndZeroTorqueDropsIt) {
  // Brakes (the default with the sim drives): at rest, the brakes close; the arm stays put.
  // Zero torque: under gravity, with no friction to hold it, the arm falls.
  for (const std::string action : {"brake", "zero_torque"}) {
    DaemonYaml y;
    y.disable_action = action;
    y.friction_and_disturbance = false;
    Daemon d("disable_" + action, y);
    ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
    d.process.command("enable");
    ASSERT_TRUE(d.move({0.6, 0.5}, 2.0).value("ok", false));  // a quintic: 2 rad/s at most
    ASSERT_TRUE(d.process.wait_for_state("holding", 10)) << d.process.file("stderr.txt");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const json at_rest = d.process.command("status");
    ASSERT_TRUE(d.process.command("disable").value("ok", false));
    const json disabled =
        d.process.wait_for([](const json& s) { return s.value("state", "") == "disabled"; }, 10);
    ASSERT_EQ(disabled.value("state", ""), "disabled") << disabled.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    const json later = d.process.command("status");
    double moved = 0.0;
    for (int j = 0; j < 2; ++j) {
      moved =
          std::max(moved, std::abs(later["q"][j].get<double>() - at_rest["q"][j].get<double>()));
    }
    if (action == "brake") {
      EXPECT_LT(moved, 1e-3) << later.dump();  // where it came to rest, and stays
      EXPECT_EQ(later["tau"][0].get<double>(), 0.0);
    } else {
      EXPECT_GT(moved, 0.05) << later.dump();  // under gravity, without brakes: it falls
    }
    d.stop_and_read_log();
  }
}

TEST(DaemonMotion, SigtermWhileMovingComesToRestBeforeTheProcessEnds) {
  Daemon d("sigterm_moving", DaemonYaml{});
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  d.process.command("enable");
  ASSERT_TRUE(d.move({1.0, -0.8}, 4.0).value("ok", false));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(d.process.command("status")["state"], "moving");
  const std::vector<Row> rows = d.stop_and_read_log();
  ASSERT_GT(rows.size(), 100u);
  EXPECT_THAT(d.process.file("stdout.txt"), HasSubstr("fault: none"))
      << d.process.file("stdout.txt");
  // It was moving, and the log ends at rest: the reference still, the arm still.
  double fastest = 0.0;
  for (const Row& r : rows) fastest = std::max(fastest, std::abs(r.dqd[0]));
  EXPECT_GT(fastest, 0.2);
  for (std::size_t k = rows.size() - 50; k < rows.size(); ++k) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_EQ(rows[k].dqd[j], 0.0) << "t = " << rows[k].t;
      EXPECT_LT(std::abs(rows[k].dq[j]), 1e-2) << "t = " << rows[k].t;
    }
  }
}

TEST(DaemonMotion, CommandsThatMakeNoSenseAreRefusedWithAReason) {
  Daemon d("refusals", DaemonYaml{});
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  EXPECT_EQ(d.move({0.1, 0.1})["error"], "cannot move while disabled (enable first)");
  EXPECT_EQ(d.process.command("track")["error"], "cannot track while disabled (enable first)");
  EXPECT_EQ(d.process.command("hold")["error"], "cannot hold while disabled");
  d.process.command("enable");
  EXPECT_EQ(d.process.command("enable")["error"], "cannot enable while holding");
  EXPECT_EQ(d.move({0.1})["error"], "move: \"to\" must be a number or 2 numbers");
  EXPECT_EQ(d.move({0.1, 4.0})["error"],
            "move: joint 2 target 4 rad is outside the position limits [-3.14, 3.14]");
  EXPECT_EQ(d.request({{"cmd", "move"}, {"to", {0.1, 0.1}}, {"max_velocity_rad_s", 9.0}})["error"],
            "move: max_velocity_rad_s of joint 1 must be in (0, 3.2] (motion.max_velocity_rad_s)");
  const json fast = d.move({1.5, -1.5}, 0.1);
  EXPECT_THAT(fast.value("error", ""), HasSubstr("would exceed motion.max_velocity_rad_s or "
                                                 "motion.max_acceleration_rad_s2"))
      << fast.dump();
  EXPECT_EQ(d.process.command("status")["state"], "holding");  // nothing of that moved it
  ASSERT_TRUE(d.move({0.8, 0.4}).value("ok", false));
  EXPECT_EQ(d.process.command("track")["error"], "cannot track while moving (hold first)");
  // Into the running move, limits lower than its own: where no quintic from its velocity and
  // acceleration now keeps within them at any duration, it stops first as `hold` would, then
  // moves (traj::MoveViaRest). Either way it is taken and arrives.
  const json under_way = d.process.wait_for(
      [](const json& s) {
        return s.value("state", "") == "moving" &&
               std::max(std::abs(s["dq"][0].get<double>()), std::abs(s["dq"][1].get<double>())) >
                   0.1;
      },
      10);
  ASSERT_EQ(under_way.value("state", ""), "moving") << under_way.dump();
  const json slower = d.request({{"cmd", "move"},
                                 {"to", {0.1, 0.1}},
                                 {"max_velocity_rad_s", 0.5},
                                 {"max_acceleration_rad_s2", 0.5}});
  ASSERT_TRUE(slower.value("ok", false)) << slower.dump();
  ASSERT_TRUE(d.process.wait_for_state("holding", 20)) << d.process.file("stderr.txt");
  const json arrived = d.process.command("status");
  EXPECT_NEAR(arrived["qd"][0].get<double>(), 0.1, 1e-9) << arrived.dump();
  EXPECT_NEAR(arrived["qd"][1].get<double>(), 0.1, 1e-9) << arrived.dump();
  EXPECT_TRUE(arrived["fault"].is_null()) << arrived.dump();
  // Through ctraccctl, from rest: move, then its refusal of a malformed target.
  const std::string ctl =
      std::string(CTRACC_BINARY_DIR "/src/app/ctraccctl --socket ") + d.process.socket_path();
  auto r = ctracc::test::run_command(ctl + " move --to 0.2,0.1 --max-velocity 1");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("move: ok, state moving, "));
  r = ctracc::test::run_command(ctl + " move --to 0.2,nan");
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  d.stop_and_read_log();
}

// A file of t,q1,q2: a smooth excursion of 2 s from (0.2, -0.1) to (0.5, 0.1). play approaches
// its first row from the held position, follows it (the reference is the file's spline, at
// rest at the first and last rows), then holds at the last row.
std::string write_excursion(const std::string& path, double speed_factor) {
  std::ofstream out(path);
  out << "t,q1,q2\n";
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.05 * k / speed_factor;
    const double s = 0.5 * (1.0 - std::cos(M_PI * k / 40.0));  // 0 -> 1, at rest at both ends
    out << t << ',' << 0.2 + 0.3 * s << ',' << -0.1 + 0.2 * s << '\n';
  }
  return path;
}

TEST(DaemonMotion, PlayFollowsAFileThenHoldsAtItsLastRow) {
  DaemonYaml y;
  y.friction_and_disturbance = false;
  Daemon d("play", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  const std::string file = write_excursion(d.dir + "/excursion.csv", 1.0);
  EXPECT_EQ(d.request({{"cmd", "play"}, {"file", file}})["error"],
            "cannot play while disabled (enable first)");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  const json reply = d.request({{"cmd", "play"}, {"file", file}});
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_EQ(reply["state"], "moving");  // the approach to the first row
  EXPECT_DOUBLE_EQ(reply["trajectory_s"].get<double>(), 2.0);
  EXPECT_EQ(reply["file"], file);
  const double approach_s = reply["approach_s"].get<double>();
  EXPECT_GT(approach_s, 0.0);
  ASSERT_TRUE(d.process.wait_for_state("tracking", 10 + approach_s));
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  // The arm settles within 2 mrad of the last row (polled against a deadline of 5 s).
  const json held = d.process.wait_for(
      [](const json& st) {
        return std::abs(st["q"][0].get<double>() - 0.5) < 2e-3 &&
               std::abs(st["q"][1].get<double>() - 0.1) < 2e-3;
      },
      5);
  // The reference rests at the last row exactly; the arm within 2 mrad of it.
  EXPECT_NEAR(held["qd"][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(held["qd"][1].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(held["q"][0].get<double>(), 0.5, 2e-3);
  EXPECT_NEAR(held["q"][1].get<double>(), 0.1, 2e-3);
  const std::vector<Row> rows = d.stop_and_read_log();
  // On the telemetry: the reference passed through the middle row (t = 1 s of the file:
  // s = 0.5, q = (0.35, 0)) with the spline's velocity there, and never jumped.
  bool through_middle = false;
  double largest_step = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (std::abs(rows[i].qd[0] - 0.35) < 2e-3 && std::abs(rows[i].qd[1]) < 2e-3) {
      through_middle = true;
      // dq/dt of q1 = 0.3 s(t) at the middle: 0.3 * (π / 4) rad/s (s = (1 - cos(πt/2)) / 2).
      EXPECT_NEAR(rows[i].dqd[0], 0.3 * M_PI / 4.0, 0.01);
    }
    for (int j = 0; j < 2; ++j)
      largest_step = std::max(largest_step, std::abs(rows[i].qd[j] - rows[i - 1].qd[j]));
  }
  EXPECT_TRUE(through_middle);
  // At most |dqd| · (a tick and the missed periods a loaded machine adds): the approach runs at
  // up to 2 rad/s, so 20 mrad allows a 10 ms stall (ASan builds saw 5.5 mrad); a jump to the
  // file's start would be 0.2 rad or more.
  EXPECT_LT(largest_step, 0.02);
}

// One period (1 s, 20 rows and the first again) of q1 = 0.3 + 0.05 sin(2π t), q2 = 0.05 cos(2π t).
std::string write_loop(const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  out << "t,q1,q2\n";
  for (int k = 0; k <= 20; ++k) {
    const double phase = 2.0 * M_PI * (k % 20) / 20.0;
    out << 0.05 * k << ',' << 0.3 + 0.05 * std::sin(phase) << ',' << 0.05 * std::cos(phase) << '\n';
  }
  return path;
}

TEST(DaemonMotion, PlayLoopRepeatsAFileUntilHold) {
  DaemonYaml y;
  y.friction_and_disturbance = false;
  Daemon d("play_loop", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  const std::string file = write_loop(d.dir + "/loop.csv");
  EXPECT_EQ(d.request({{"cmd", "play"}, {"file", file}, {"loop", "yes"}})["error"],
            "play: \"loop\" must be true or false");
  const std::string open = write_excursion(d.dir + "/open.csv", 1.0);
  EXPECT_THAT(d.request({{"cmd", "play"}, {"file", open}, {"loop", true}}).value("error", ""),
              HasSubstr(open + ":42: a looped trajectory must end where it starts: joint 1"));
  const json reply = d.request({{"cmd", "play"}, {"file", file}, {"loop", true}});
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_TRUE(reply["trajectory_s"].is_null()) << reply.dump();  // no end: until hold
  EXPECT_EQ(reply["loop"], true);
  ASSERT_TRUE(d.process.wait_for_state("tracking", 10 + reply["approach_s"].get<double>()));
  const double tracking_from = d.loop_time();
  // Three periods on, the file has been played three times and the daemon still tracks it (it
  // would hold after one period without the loop).
  const json later = d.process.wait_for(
      [&](const json& st) { return st["loop_time_s"].get<double>() > tracking_from + 3.0; }, 10);
  EXPECT_EQ(later["state"], "tracking") << later.dump();
  EXPECT_EQ(d.process.command("hold")["ok"], true);
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  const std::vector<Row> rows = d.stop_and_read_log();
  // On the telemetry: q1's reference went up through 0.3 once per period (at every wrap), stayed
  // within the file's range, and neither it nor its velocity jumped at a wrap (a clamped, not
  // periodic, end would step the velocity by 0.05 · 2π = 0.31 rad/s there).
  std::vector<std::size_t> upward;  // rows where q1's reference went up through 0.3
  double largest_step = 0.0, largest_velocity_step = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i - 1].qd[0] < 0.3 - 1e-4 && rows[i].qd[0] >= 0.3 - 1e-4) upward.push_back(i);
    for (int j = 0; j < 2; ++j) {
      largest_step = std::max(largest_step, std::abs(rows[i].qd[j] - rows[i - 1].qd[j]));
      largest_velocity_step =
          std::max(largest_velocity_step, std::abs(rows[i].dqd[j] - rows[i - 1].dqd[j]));
    }
  }
  ASSERT_GE(upward.size(), 3u) << "upward crossings of q1 = 0.3";
  // Between the first and the last crossing, whole periods of the file: never above its 0.35 (the
  // approach before and the deceleration of hold after may be).
  double highest = 0.0;
  for (std::size_t i = upward.front(); i < upward.back(); ++i)
    highest = std::max(highest, rows[i].qd[0]);
  EXPECT_LT(highest, 0.35 + 1e-3);
  EXPECT_GT(highest, 0.35 - 1e-3);
  EXPECT_LT(largest_step, 0.02);  // as in PlayFollowsAFileThenHoldsAtItsLastRow
  // At most 4 rad/s^2 (the approach's limit): 4 mrad/s per 1 ms tick, 40 mrad/s over a 10 ms
  // stall; the wrap of a clamped spline would step by 310 mrad/s.
  EXPECT_LT(largest_velocity_step, 0.1);
}

TEST(DaemonMotion, PlayRefusesABadFileAndAFileBeyondTheLimits) {
  Daemon d("play_refusals", DaemonYaml{});
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  const auto play = [&](const std::string& file) {
    return d.request({{"cmd", "play"}, {"file", file}}).value("error", "");
  };
  EXPECT_EQ(d.request({{"cmd", "play"}})["error"],
            "play: \"file\" (the path of a CSV file of t,q1,...,qn) is required");
  EXPECT_EQ(play("relative.csv"), "play: 'relative.csv': the path must be absolute");
  const std::string missing = d.dir + "/missing.csv";
  EXPECT_THAT(play(missing), HasSubstr(missing));
  const std::string three = d.dir + "/three_joints.csv";
  std::ofstream(three) << "0,0,0,0\n1,0.1,0.1,0.1\n";
  EXPECT_THAT(play(three), HasSubstr(three));
  const std::string back = d.dir + "/time_back.csv";
  std::ofstream(back) << "0,0,0\n1,0.1,0.1\n0.5,0.2,0.2\n";
  EXPECT_THAT(play(back), HasSubstr(back + ":3"));
  // The same excursion 20 times faster: 0.3 rad in 0.1 s, 148 rad/s^2 at its start (the
  // spline's), far beyond motion.max_acceleration_rad_s2 (4): refused before anything moves,
  // naming the joint, the time, the quantity and the key. (Velocity and each bound have their
  // closed-form tests in test_traj_reference_limits.)
  const std::string fast = write_excursion(d.dir + "/fast.csv", 20.0);
  EXPECT_EQ(play(fast),
            "play: the trajectory breaks a limit: joint1 at t = 0 s: acceleration 147.727 "
            "rad/s^2 beyond the limit 4 rad/s^2 (motion.max_acceleration_rad_s2)");
  // Slow, but to 3.3 rad: beyond the position limit 3.14 near its end.
  const std::string far = d.dir + "/far.csv";
  std::ofstream(far) << "0,0,0\n10,0,3.3\n";
  const std::string beyond = play(far);
  EXPECT_EQ(beyond.rfind("play: the trajectory breaks a limit: joint2 at t = ", 0), 0u) << beyond;
  EXPECT_THAT(beyond, HasSubstr(" s: position 3.14"));
  EXPECT_THAT(beyond, HasSubstr("rad beyond the limit 3.14 rad (safety.position_lower_rad/"
                                "position_upper_rad)"))
      << beyond;
  const json status = d.process.command("status");
  EXPECT_EQ(status["state"], "holding");  // nothing of that moved it
  // Through ctraccctl, with a path relative to its own working directory.
  const std::string file = write_excursion(d.dir + "/ok.csv", 1.0);
  const std::string ctl = std::string("cd ") + d.dir + " && " +
                          CTRACC_BINARY_DIR "/src/app/ctraccctl --socket " +
                          d.process.socket_path();
  const auto r = ctracc::test::run_command(ctl + " play ok.csv");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("play: ok, state moving, approach move "));
  EXPECT_THAT(r.out, HasSubstr("then the trajectory 2.00 s, file " +
                               std::filesystem::path(file).lexically_normal().string()))
      << r.out;
  d.stop_and_read_log();
}

}  // namespace
