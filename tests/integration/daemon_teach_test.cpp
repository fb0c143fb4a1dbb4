// Teach (hand guiding) as an operator uses it, on the sim HAL with a hand simulated as an
// external torque on joint 1 (hal.sim.external_torque, plant time): the arm goes where it is
// pushed and stays where it is let go; pushed into a soft limit it stops at the depth where the
// wall's spring balances the push, without a fault; let go there, the wall pushes it back to its
// edge; `hold` then holds where it is. The controller's nominal model is the plant's here, so
// that gravity compensation is exact (docs/OPERATIONS.md, "Teach": with a wrong model the arm
// drifts, the rate this test prints in its second case).

#include <gtest/gtest.h>

#include <cmath>

#include "daemon_process.hpp"
#include "daemon_yaml.hpp"
#include "motion_daemon.hpp"

namespace {

using ctracc::test::DaemonYaml;
using ctracc::test::Row;
using Daemon = ctracc::test::MotionDaemon;
using nlohmann::json;

// Joint 1's guard limit below at 0.2 rad; the wall 0.1 rad inside it. The arm starts at
// q = (0.5, -0.5) (the paper trajectory's start).
constexpr double kWall = 0.3;
constexpr double kPush = 20.0;  // N·m into the wall
// The default wall: stiffness 2 × effort limit (250 N·m) / margin (0.1 rad), damping 0.05 s ×
// the stiffness, reached 2 mrad deep.
constexpr double kStiffness = 5000.0;
constexpr double kWallDamping = 250.0;
constexpr double kDepth = 0.002;

DaemonYaml teach_yaml(const std::string& nominal) {
  DaemonYaml y;
  y.friction_and_disturbance = false;
  y.nominal_urdf = nominal;
  y.extra_sim =
      "    external_torque:\n"
      "      - {joint: 1, torque_Nm: -2, start_s: 3, end_s: 3.3}\n"  // a nudge down
      "      - {joint: 1, torque_Nm: -20, start_s: 6, end_s: 9}\n";  // into the wall
  y.extra_safety = "  position_lower_rad: [0.2, -3.14]\n";
  // The paper's trajectory goes below 0.2 rad: a hold at the start position instead.
  y.trajectory = "trajectory:\n  type: hold\n  hold_position_rad: [0.5, -0.5]\n";
  y.extra_sections = "teach:\n  damping_Nms: 10\n  wall_margin_rad: 0.1\n";
  return y;
}

const Row* at(const std::vector<Row>& rows, double t) {
  for (const Row& r : rows)
    if (r.t >= t) return &r;
  return nullptr;
}

// Largest |q_j(t) − q_j(from)| for t in [from, to].
double drift(const std::vector<Row>& rows, double from, double to) {
  const Row* first = at(rows, from);
  if (first == nullptr) return INFINITY;
  double d = 0.0;
  for (const Row& r : rows) {
    if (r.t < from || r.t > to) continue;
    for (int j = 0; j < 2; ++j) d = std::max(d, std::abs(r.q[j] - first->q[j]));
  }
  return d;
}

TEST(DaemonTeach, APushMovesTheArmAWallStopsItAndItStaysWhereItIsLeft) {
  Daemon d("teach", teach_yaml("two_link_paper.urdf"));
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  EXPECT_EQ(d.process.command("teach")["error"], "cannot teach while disabled (enable first)");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  const json reply = d.process.command("teach");
  ASSERT_EQ(reply["state"], "teach") << reply.dump();
  const double t_teach = d.loop_time();
  ASSERT_LT(t_teach, 2.5) << "the first push (plant time 3 s) must come after teach";
  EXPECT_EQ(d.process.command("teach")["error"], "already in teach");
  EXPECT_EQ(d.request({{"cmd", "track"}})["error"], "cannot track while teach (hold first)");
  // Through both pushes and after: teach, no fault.
  const json pushed =
      d.process.wait_for([](const json& st) { return st["loop_time_s"].get<double>() > 12.0; }, 30);
  EXPECT_EQ(pushed["state"], "teach") << pushed.dump();
  EXPECT_TRUE(pushed["fault"].is_null()) << pushed.dump();
  // `hold`: to rest from the measured state (it is at rest), then hold there.
  ASSERT_EQ(d.process.command("hold")["ok"], true);
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  const double t_hold = d.loop_time();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const std::vector<Row> rows = d.stop_and_read_log();

  // Still before the first push (the blend into teach is over after 0.2 s).
  EXPECT_LT(drift(rows, t_teach + 0.3, 2.95), 1e-3) << "rad, before any push";
  // The nudge moved joint 1 down, and the damping brought it to rest: still from 5 s to 6 s.
  const Row* before = at(rows, 2.95);
  const Row* after = at(rows, 5.0);
  ASSERT_TRUE(before != nullptr && after != nullptr);
  EXPECT_LT(after->q[0] - before->q[0], -0.03) << "the nudge moved it down";
  EXPECT_GT(after->q[0], kWall + 0.01) << "the nudge alone does not reach the wall";
  EXPECT_LT(drift(rows, 5.0, 5.95), 1e-3) << "rad, let go after the nudge";
  // Pushed into the wall: never onto the guard's limit (0.2), and at rest at the depth where
  // K d balances the push, 20 / 5000 = 4 mrad.
  double lowest = INFINITY;
  for (const Row& r : rows)
    if (r.t >= 6.0 && r.t < 9.0) lowest = std::min(lowest, r.q[0]);
  EXPECT_GT(lowest, 0.25) << "the wall stopped it well before the guard's limit";
  const Row* pressed = at(rows, 8.95);
  ASSERT_NE(pressed, nullptr);
  EXPECT_NEAR(pressed->q[0], kWall - kPush / kStiffness, 0.5e-3);
  // Let go in the wall: the spring brings it back out, the wall's damper and the damping D
  // brake it, and it comes to rest just outside the wall's edge (it leaves the wall, where
  // spring and damper fade out, at a few cm/s: 4.4 mrad here), where it stays. (The
  // plant's time is never ahead of the loop's, and lags it by the periods a busy machine made
  // the loop miss: each window above ends before, or starts well after, the plant event.)
  const Row* released = at(rows, 11.9);
  ASSERT_NE(released, nullptr);
  EXPECT_GE(released->q[0], kWall);
  EXPECT_LT(released->q[0], kWall + 0.006);
  EXPECT_LT(drift(rows, 11.0, 12.0), 1e-3);
  // The torque through teach never jumps. In the blend (the law's torque to the teach torque,
  // equal but for the law's terms on a zero error): under 1 N·m a tick. After it, every change
  // is what the state's change explains: gravity (its gradient is under 60 N·m/rad here), the
  // damping D Δq̇, and in the wall K Δq + B Δq̇ + (B / w) |q̇| Δq (the damper's ramp). A jump
  // (a damper switched on at the wall) would exceed it by B |q̇| at once.
  constexpr double kD = 10.0, kB = kWallDamping;
  double blend_step = 0.0, unexplained = 0.0;
  const Row* previous = nullptr;
  for (const Row& r : rows) {
    if (r.t < t_teach || r.t > 12.0) continue;
    if (previous != nullptr) {
      const double dq1 = std::abs(r.q[0] - previous->q[0]);
      const double dq2 = std::abs(r.q[1] - previous->q[1]);
      for (int j = 0; j < 2; ++j) {
        const double step = std::abs(r.tau[j] - previous->tau[j]);
        if (r.t < t_teach + 0.21) {
          blend_step = std::max(blend_step, step);
          continue;
        }
        double bound = 60.0 * (dq1 + dq2) + kD * std::abs(r.dq[j] - previous->dq[j]) + 1e-3;
        if (j == 0 && std::min(r.q[0], previous->q[0]) < kWall) {
          bound += kStiffness * dq1 + kB * std::abs(r.dq[0] - previous->dq[0]) +
                   kB / kDepth * std::max(std::abs(r.dq[0]), std::abs(previous->dq[0])) * dq1;
        }
        unexplained = std::max(unexplained, step - bound);
      }
    }
    previous = &r;
  }
  EXPECT_LT(blend_step, 1.0) << "N·m per tick entering teach";
  EXPECT_LE(unexplained, 0.0) << "N·m in one tick beyond what the state's change explains";
  // Held where teach left it.
  const Row* held = at(rows, t_hold + 1.0);
  ASSERT_NE(held, nullptr);
  EXPECT_NEAR(held->q[0], released->q[0], 2e-3);
  EXPECT_NEAR(held->q[1], released->q[1], 2e-3);
}

TEST(DaemonTeach, WithTheMismatchedNominalModelTheArmSinksAtTheRateTheErrorGives) {
  // The paper's nominal masses are 20 % low: 20 % of gravity is not compensated, and the
  // damping alone resists it. The arm sinks; a stop from teach still brings it to a hold.
  DaemonYaml y = teach_yaml("two_link_paper_nominal.urdf");
  y.extra_sim.clear();
  y.extra_safety.clear();
  Daemon d("teach_mismatch", y);
  ASSERT_TRUE(d.process.wait_for_state("disabled", 30)) << d.process.file("stderr.txt");
  ASSERT_EQ(d.process.command("enable")["state"], "holding");
  ASSERT_EQ(d.process.command("teach")["state"], "teach");
  const double t_teach = d.loop_time();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ASSERT_EQ(d.process.command("hold")["ok"], true);
  ASSERT_TRUE(d.process.wait_for_state("holding", 10));
  const std::vector<Row> rows = d.stop_and_read_log();
  const double sank = drift(rows, t_teach, t_teach + 1.0);
  std::printf("with masses 20 %% low the arm moved %.3f rad in its first second of teach\n", sank);
  EXPECT_GT(sank, 0.01);
}

}  // namespace
