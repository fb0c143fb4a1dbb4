// What ctraccd refuses when it starts with a file is refused by load_config_file (and so by
// --check-config and a reload) with the key path: hal.sim's robot and plant, the CSV trajectory
// (parsed by the daemon's own traj code), the approach to the trajectory's start, the control
// socket path, the MIT ranges the stop frames are encoded in, the fuzzy labels the controller
// can evaluate, and memory the daemon would lock.

#include <gmock/gmock.h>

#include "config_test_support.hpp"
#include "ctracc/traj/csv_reference.hpp"

namespace ctracc::config::test {
namespace {

// The error of `yaml` written into a scratch directory, after "FILE: ".
class StartChecks : public ::testing::Test {
 protected:
  std::string error(const std::string& yaml) {
    const std::string path = dir_.write("c" + std::to_string(count_++) + ".yaml", yaml);
    const std::string msg = error_of(path);
    return msg.rfind(path + ": ", 0) == 0 ? msg.substr(path.size() + 2) : msg;
  }
  ScratchDir dir_;
  int count_ = 0;
};

TEST_F(StartChecks, SimUrdfIsLoadedAsTheSimHalLoadsIt) {
  const std::string missing = dir_.file("missing.urdf");
  EXPECT_EQ(
      error("robot:\n  urdf: " + kNominalUrdf + "\nhal:\n  sim:\n    urdf: " + missing + "\n"),
      "hal.sim.urdf: " + missing + ": cannot read: No such file or directory");
  EXPECT_EQ(error("robot:\n  urdf: " + kNominalUrdf + "\nhal:\n  sim:\n    urdf: " + kSourceDir +
                  "/config/urdf/puma560.urdf\n"),
            "hal.sim.urdf: its joints differ from robot.urdf's");
  // With type socketcan too: it is the plant ctracc-plantd emulates.
  VariantFile v(kFixtures + "socketcan_mit.yaml",
                {{"urdf: ../../../config/urdf/two_link_paper.urdf", "urdf: missing.urdf"}});
  EXPECT_EQ(error_of(v.path()), v.path() + ": hal.sim.urdf: " + kFixtures +
                                    "missing.urdf: cannot read: No such file or directory");
}

// hal.sim.urdf defaults to robot.urdf as resolved, also for a configuration named by a
// relative path (it was resolved a second time, against the file's directory).
TEST(SimUrdf, DefaultIsRobotUrdfAsResolved) {
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(kSourceDir);
  const Config c = load_config_file("tests/fixtures/config/minimal_two_link.yaml");
  std::filesystem::current_path(cwd);
  EXPECT_EQ(c.robot.urdf, "config/urdf/two_link_paper_nominal.urdf");
  EXPECT_EQ(c.hal.sim.urdf, c.robot.urdf);
}

TEST_F(StartChecks, CsvTrajectoryIsParsedAsTheDaemonParsesIt) {
  const auto csv_yaml = [](const std::string& csv) {
    return two_link_yaml("trajectory:\n  type: csv\n  csv_file: " + csv + "\n");
  };
  const std::string missing = dir_.file("missing.csv");
  // The key's line is 8 (trajectory is line 6).
  EXPECT_EQ(error(csv_yaml(missing)),
            "trajectory.csv_file: " + missing + ": no such file (line 8)");
  EXPECT_EQ(error(csv_yaml(dir_.path())),
            "trajectory.csv_file: " + dir_.path() + ": is a directory, not a file (line 8)");
  const std::string empty = dir_.write("empty.csv", "");
  EXPECT_EQ(error(csv_yaml(empty)), "trajectory.csv_file: " + empty +
                                        ": 0 data row(s), a trajectory needs at least 2 (line 8)");
  const std::string nan = dir_.write("nan.csv", "t,q1,q2\n0,0,0\n1,nan,0\n");
  EXPECT_EQ(error(csv_yaml(nan)),
            "trajectory.csv_file: " + nan +
                ":3: position of joint 1 'nan' is not a finite number (line 8)");
  const std::string backwards = dir_.write("backwards.csv", "0,0,0\n1,0.1,0\n0.5,0.2,0\n");
  EXPECT_EQ(error(csv_yaml(backwards)),
            "trajectory.csv_file: " + backwards +
                ":3: t = 0.5 is not after t = 1 on line 2 (time must increase strictly) (line 8)");
  const std::string three = dir_.write("three.csv", "0,0,0,0\n1,0,0,0\n");
  EXPECT_EQ(
      error(csv_yaml(three)),
      "trajectory.csv_file: " + three +
          ":1: 3 joint position column(s), the robot has 2 joints (or 6 columns of positions, "
          "velocities and accelerations) (line 8)");
  const std::string big = dir_.write("big.csv", std::string((16 << 20) + 1, '#'));
  EXPECT_EQ(error(csv_yaml(big)),
            "trajectory.csv_file: " + big +
                ": is larger than 16777216 bytes (the limit for this file) (line 8)");
  // A good one loads, with the same spline the daemon builds from the file.
  const std::string good = dir_.write("good.csv", "t,q1,q2\n0,0,0\n1,0.1,-0.1\n2,0.2,-0.2\n");
  const Config c = load_config_file(dir_.write("good.yaml", csv_yaml(good)));
  EXPECT_EQ(c.trajectory.csv_file, good);
  traj::CsvReferenceOptions o;
  o.path = good;
  EXPECT_EQ(traj::CsvReference(o).duration_s(), 2.0);
}

// The approach is a reference like every other: its limits may not exceed motion's.
TEST_F(StartChecks, TheApproachStaysWithinTheMotionLimits) {
  EXPECT_EQ(error(two_link_yaml("trajectory:\n  approach: {max_acceleration_rad_s2: 5}\n")),
            "trajectory.approach.max_acceleration_rad_s2: joint 1: 5 is above "
            "motion.max_acceleration_rad_s2 (4)");
  EXPECT_EQ(error(two_link_yaml("trajectory:\n  approach: {max_velocity_rad_s: [1, 2]}\n"
                                "motion: {max_velocity_rad_s: [1, 1.5]}\n")),
            "trajectory.approach.max_velocity_rad_s: joint 2: 2 is above "
            "motion.max_velocity_rad_s (1.5)");
  EXPECT_EQ(error(two_link_yaml("trajectory:\n  approach: {max_velocity_rad_s: 1.5}\n"
                                "motion: {max_velocity_rad_s: [1.5, 1.5]}\n")),
            "no error");
}

// A move plans to cruise at motion.max_velocity_rad_s: at the guard's own limit one overshoot
// latches a velocity fault, so motion stays below it. By default 80 % of it: 3.2 of the URDF's
// 4 rad/s, 1.6 of 2 rad/s.
TEST_F(StartChecks, MovesStayBelowTheGuardsVelocityLimit) {
  Config c = load_config_file(dir_.write("defaults.yaml", two_link_yaml()));
  EXPECT_EQ(c.safety.guard.velocity_limit_rad_s, Eigen::Vector2d(4.0, 4.0));
  EXPECT_EQ(c.motion.max_velocity_rad_s, Eigen::Vector2d(0.8 * 4.0, 0.8 * 4.0));
  EXPECT_EQ(c.values.at("motion.max_velocity_rad_s"), "[3.2000000000000002, 3.2000000000000002]");
  c = load_config_file(
      dir_.write("guard.yaml", two_link_yaml("safety: {velocity_limit_rad_s: [2, 10]}\n")));
  EXPECT_EQ(c.motion.max_velocity_rad_s, Eigen::Vector2d(0.8 * 2.0, 0.8 * 10.0));

  EXPECT_EQ(error(two_link_yaml("motion: {max_velocity_rad_s: 4}\n")),
            "motion.max_velocity_rad_s: joint 1: 4 is not below safety.velocity_limit_rad_s (4): "
            "a move cruising at the guard's limit latches a velocity fault on its first overshoot "
            "(default: 80 % of it) (line 6)");
  EXPECT_EQ(error(two_link_yaml("safety: {velocity_limit_rad_s: [5, 3]}\n"
                                "motion: {max_velocity_rad_s: 3.5}\n")),
            "motion.max_velocity_rad_s: joint 2: 3.5 is not below safety.velocity_limit_rad_s (3): "
            "a move cruising at the guard's limit latches a velocity fault on its first overshoot "
            "(default: 80 % of it) (line 7)");
  EXPECT_EQ(error(two_link_yaml("motion: {max_velocity_rad_s: 3.99}\n")), "no error");
}

// The approach's defaults (1 rad/s, 1 rad/s²) follow lower motion limits down; limits the file
// gives are refused above them (above).
TEST_F(StartChecks, TheApproachsDefaultsFollowLowerMotionLimits) {
  Config c = load_config_file(
      dir_.write("low.yaml", two_link_yaml("trajectory: {type: hold}\n"
                                           "motion: {max_velocity_rad_s: [0.25, 2], "
                                           "max_acceleration_rad_s2: [3, 0.5]}\n")));
  EXPECT_EQ(c.trajectory.approach.max_velocity_rad_s, (std::vector<double>{0.25, 1.0}));
  EXPECT_EQ(c.trajectory.approach.max_acceleration_rad_s2, (std::vector<double>{1.0, 0.5}));
  EXPECT_EQ(c.values.at("trajectory.approach.max_velocity_rad_s"), "[0.25, 1]");
  EXPECT_EQ(c.values.at("trajectory.approach.max_acceleration_rad_s2"), "[1, 0.5]");
  // Below the paper trajectory's own start velocity (0.6 rad/s), the trajectory is refused.
  EXPECT_THAT(error(two_link_yaml("motion: {max_velocity_rad_s: 0.5}\n")),
              ::testing::HasSubstr("trajectory: breaks a limit: joint1 at t = 0 s: velocity 0.6"));
}

// The configured trajectory within the reference limits: the paper's qd1 = 0.5 cos t + 0.2 sin 3t
// has q̈d1 = -0.5 cos t - 1.8 sin 3t, which peaks at 2.2349 rad/s² (t = 0.5086 s) and first
// passes 2 at t = 0.339 s (sampled at the loop's 1 kHz).
TEST_F(StartChecks, TheTrajectoryStaysWithinTheReferenceLimits) {
  EXPECT_EQ(error(two_link_yaml("motion: {max_acceleration_rad_s2: [2, 4]}\n")),
            "trajectory: breaks a limit: joint1 at t = 0.339 s: acceleration -2.00251 rad/s^2 "
            "beyond the limit 2 rad/s^2 (motion.max_acceleration_rad_s2)");
  EXPECT_EQ(error(two_link_yaml("motion: {max_acceleration_rad_s2: [2.234, 4]}\n")),
            "trajectory: breaks a limit: joint1 at t = 0.499 s: acceleration -2.23413 rad/s^2 "
            "beyond the limit 2.234 rad/s^2 (motion.max_acceleration_rad_s2)");
  EXPECT_EQ(error(two_link_yaml("motion: {max_acceleration_rad_s2: [2.235, 4]}\n")), "no error");
  // A period too long to sample at the loop's rate is a configuration error too.
  EXPECT_EQ(error(two_link_yaml("trajectory: {period_s: 1e9}\n")),
            "trajectory: reference limits: a horizon of 1000000000.000000 s at a step of "
            "0.001000 s is more than 10^8 samples");
  EXPECT_NE(error(two_link_yaml("safety: {position_upper_rad: [3.14, 0.5]}\n"))
                .find("trajectory: breaks a limit: joint2 at t = "),
            std::string::npos);
}

TEST_F(StartChecks, TheApproachMustReachTheTrajectorysStart) {
  // The paper's qd1 starts at 0.6 rad/s.
  EXPECT_EQ(error(two_link_yaml("trajectory:\n  approach: {max_velocity_rad_s: 0.5}\n")),
            "trajectory.approach: approach: joint 1 must move at the trajectory's start velocity "
            "0.6 rad/s and acceleration -0.5 rad/s², beyond its limits 0.5 rad/s, 1 rad/s²");
  EXPECT_EQ(error(two_link_yaml("trajectory:\n  approach: {min_duration_s: 0}\n")),
            "trajectory.approach.min_duration_s: 0 is out of range (0, 600] (line 7)");
  // hal.sim.initial_position_rad: ctracc sim and ctracc-plantd approach from there.
  EXPECT_EQ(error("robot:\n  urdf: " + kNominalUrdf +
                  "\nhal:\n  sim: {initial_position_rad: [1e9, 0]}\n"),
            "hal.sim.initial_position_rad: the approach from here to the trajectory's start: "
            "approach: no duration up to max_duration_s 600 s keeps joint 1 within 1 rad/s and "
            "1 rad/s² while reaching the trajectory's start (q 0.5 rad, dq 0.6 rad/s, ddq -0.5 "
            "rad/s²)");
  // The defaults fit the default trajectory.
  EXPECT_EQ(error(two_link_yaml()), "no error");
}

TEST_F(StartChecks, ControlSocketPathFitsSunPath) {
  const std::string base = "/tmp/";
  const std::string fits = base + std::string(107 - base.size(), 's');
  const std::string longer = fits + "s";
  EXPECT_EQ(
      error(two_link_yaml("control_socket:\n  path: " + fits + "\nstreaming:\n  enabled: false\n")),
      "no error");
  // The stream socket's default path is the control socket's with ".stream" appended: it must
  // fit too, or be set, or streaming be off.
  EXPECT_EQ(error(two_link_yaml("control_socket:\n  path: " + fits + "\n")),
            "streaming.socket_path: '" + fits +
                ".stream' has 114 bytes; a Unix socket path has at most 107 (the control "
                "socket's path with '.stream' appended; set it)");
  EXPECT_EQ(error(two_link_yaml("control_socket:\n  path: " + fits +
                                "\nstreaming:\n  socket_path: /tmp/s.stream\n")),
            "no error");
  EXPECT_EQ(error(two_link_yaml("control_socket:\n  path: " + longer + "\n")),
            "control_socket.path: '" + longer +
                "' has 108 bytes; a Unix socket path has at most 107 (line 7)");
  EXPECT_EQ(error(two_link_yaml("control_socket:\n  path: ''\n")),
            "control_socket.path: must not be empty (line 7)");
  // A relative path counts as resolved against the file's directory.
  const std::string relative = std::string(100, 'r');
  const std::string resolved =
      (std::filesystem::path(dir_.path()) / relative).lexically_normal().string();
  ASSERT_GT(resolved.size(), 107u);
  EXPECT_EQ(error(two_link_yaml("control_socket:\n  path: " + relative + "\n")),
            "control_socket.path: '" + resolved + "' has " + std::to_string(resolved.size()) +
                " bytes; a Unix socket path has at most 107 (line 7)");
}

// The zero-torque stop frame (position 0, velocity 0, kp 0, kd 0, torque 0) and the commands
// (kp = kd = 0, torques of either sign) must be inside the ranges they are encoded in.
TEST(MitRanges, EveryValueTheDaemonSendsIsInRange) {
  const std::string fixture = kFixtures + "socketcan_mit.yaml";
  const std::string ranges =
      "ranges: {p_min_rad: -12.5, p_max_rad: 12.5, v_min_rad_s: -65, v_max_rad_s: 65,\n"
      "                 t_min_Nm: -18, t_max_Nm: 18}";
  const auto check = [&](const std::string& to, const std::string& expected) {
    VariantFile v(fixture, {{ranges, to}});
    EXPECT_EQ(error_of(v.path()), v.path() + ": hal.socketcan.joint_defaults.mit.ranges." +
                                      expected + " (line " + std::to_string(v.line_of(to)) + ")");
  };
  check("ranges: {t_min_Nm: -18, t_max_Nm: -1}",
        "t_max_Nm: -1 N m: must be above 0 (the controller commands torques of both signs, and 0 "
        "in every stop frame)");
  check("ranges: {t_min_Nm: 1, t_max_Nm: 18}",
        "t_min_Nm: 1 N m: must be below 0 (the controller commands torques of both signs, and 0 "
        "in every stop frame)");
  check("ranges: {kp_min: 1}",
        "kp_min: 1: must be 0; the daemon commands torque only, sending kp 0, which is exact "
        "(code 0) only when the range starts at 0");
  check("ranges: {kp_min: -1}",
        "kp_min: -1: must be 0; the daemon commands torque only, sending kp 0, which is exact "
        "(code 0) only when the range starts at 0");
  check("ranges: {kd_min: 0.5}",
        "kd_min: 0.5: must be 0; the daemon commands torque only, sending kd 0, which is exact "
        "(code 0) only when the range starts at 0");
  check("ranges: {p_min_rad: 1, p_max_rad: 12.5}",
        "p_min_rad: 1 is above 0: the range must contain the position 0 the daemon sends");
  check("ranges: {v_min_rad_s: -65, v_max_rad_s: -1}",
        "v_max_rad_s: -1 is below 0: the range must contain the velocity 0 the daemon sends");
  // The shipped ranges, and ranges that end at 0 for position and velocity, are fine.
  VariantFile ok(fixture, {{ranges, "ranges: {p_min_rad: 0, p_max_rad: 25, v_max_rad_s: 0}"}});
  EXPECT_EQ(error_of(ok.path()), "no error");
  EXPECT_EQ(error_of(fixture), "no error");
}

TEST(FuzzyLabels, ParametersTheBasisCannotEvaluateAreRefused) {
  const auto check = [](const std::string& labels, const std::string& expected) {
    VariantFile v(kPaper,
                  {{"position_labels: {centres: [-1, -0.5, 0, 0.5, 1], sigma: 0.2124}", labels}});
    EXPECT_EQ(error_of(v.path()), v.path() + ": controller.fuzzy.position_labels." + expected +
                                      " (line " + std::to_string(v.line_of(labels)) + ")");
  };
  check("position_labels: {sigma: 1.0e-320}",
        "sigma: 9.99989e-321 is subnormal (1/sigma overflows); every sigma must be a normal "
        "positive number");
  check("position_labels: {centres: [1e10], sigma: 1e-300}",
        "centres: 1e+10 is outside [-1000, 1000]");
  check("position_labels: {sigma: 1e-300}",
        "sigma: 1e-300 is outside [0.0005, 500]: 1/1000 to 1000 times the smallest spacing of "
        "the centres (0.5)");
  check("position_labels: {centres: [0, 1e-7]}", "centres: 0 and 1e-07 are closer than 1e-06");
  {
    // The default sigma is refused where it does not fit the centres given (no line: the key
    // is not in the file).
    VariantFile v(kPaper, {{"position_labels: {centres: [-1, -0.5, 0, 0.5, 1], sigma: 0.2124}",
                            "position_labels: {centres: [-1000, 1000]}"}});
    EXPECT_EQ(error_of(v.path()), v.path() +
                                      ": controller.fuzzy.position_labels.sigma: 0.2124 (the "
                                      "default) is outside [2, 2e+06]: 1/1000 to 1000 times the "
                                      "smallest spacing of the centres (2000)");
  }
  // Sigma at both ends of the rule.
  VariantFile ends(kPaper, {{"position_labels: {centres: [-1, -0.5, 0, 0.5, 1], sigma: 0.2124}",
                             "position_labels: {centres: [0, 1, 3], sigma: [0.001, 1000, 1]}"}});
  EXPECT_EQ(error_of(ends.path()), "no error");
}

TEST(MemoryBounds, RingAndPostmortemFitWhatTheDaemonLocks) {
  {
    VariantFile v(kPaper, {{"run:\n", "telemetry:\n  ring_capacity_records: 16777216\nrun:\n"}});
    EXPECT_EQ(error_of(v.path()),
              v.path() +
                  ": telemetry.ring_capacity_records: 16777216 records of 112 bytes (2 joints) "
                  "need 1879048192 bytes, more than the 64 MiB the ring may lock in memory (at "
                  "most 524288 records) (line " +
                  std::to_string(v.line_of("  ring_capacity_records")) + ")");
  }
  {
    VariantFile v(kPaper, {{"run:\n", "telemetry:\n  ring_capacity_records: 524288\nrun:\n"}});
    EXPECT_EQ(load_config_file(v.path()).telemetry.ring_capacity_records, 524288u);
  }
  {
    VariantFile v(kSourceDir + "/config/puma560.yaml",
                  {{"safety:\n", "safety:\n  postmortem_ticks: 100000\n"}});
    EXPECT_EQ(error_of(v.path()),
              v.path() +
                  ": safety.postmortem_ticks: 100000 ticks of 6 joints need 70400000 bytes, more "
                  "than the 16 MiB the post-mortem buffers may lock in memory (at most 23831 "
                  "ticks) (line " +
                  std::to_string(v.line_of("  postmortem_ticks")) + ")");
  }
}

TEST(TelemetryKeys, KeepLogs) {
  EXPECT_EQ(load_config_file(kPaper).telemetry.keep_logs, 5u);
  {
    VariantFile v(kPaper, {{"run:\n", "telemetry:\n  keep_logs: 0\nrun:\n"}});
    EXPECT_EQ(load_config_file(v.path()).telemetry.keep_logs, 0u);
  }
  {
    VariantFile v(kPaper, {{"run:\n", "telemetry:\n  keep_logs: 101\nrun:\n"}});
    EXPECT_EQ(error_of(v.path()), v.path() +
                                      ": telemetry.keep_logs: 101 is out of range [0, 100] "
                                      "(line " +
                                      std::to_string(v.line_of("  keep_logs")) + ")");
  }
}

TEST(TelemetryKeys, EmcyHistory) {
  EXPECT_EQ(load_config_file(kPaper).telemetry.emcy_history, 16u);
  {
    VariantFile v(kPaper, {{"run:\n", "telemetry:\n  emcy_history: 1024\nrun:\n"}});
    EXPECT_EQ(load_config_file(v.path()).telemetry.emcy_history, 1024u);
  }
  {
    VariantFile v(kPaper, {{"run:\n", "telemetry:\n  emcy_history: 0\nrun:\n"}});
    EXPECT_EQ(error_of(v.path()), v.path() +
                                      ": telemetry.emcy_history: 0 is out of range [1, 1024] "
                                      "(line " +
                                      std::to_string(v.line_of("  emcy_history")) + ")");
  }
}

TEST(RuleBases, InputNamesAreWholeNumbers) {
  const auto check = [](const std::string& input) {
    VariantFile v(kPaper,
                  {{"structure: single", "structure: custom\n    rule_bases: [{inputs: [q1, " +
                                             input + "], joints: [1, 2]}]"}});
    EXPECT_EQ(error_of(v.path()),
              v.path() + ": controller.fuzzy.rule_bases[0].inputs: '" + input +
                  "' is not a signal q, dq, e or de followed by a joint number 1-2 (line " +
                  std::to_string(v.line_of("rule_bases:")) + ")");
  };
  check("dq1x");  // was read as dq1
  check("q01");
  check("dq99999999999999999999");
  check("dq");
}

TEST_F(StartChecks, StreamingKeysAreChecked) {
  EXPECT_EQ(error(two_link_yaml("streaming:\n  queue_records: 100\n")),
            "streaming.queue_records: 100 is not a power of two (line 7)");
  // At 1 kHz with a 0.2 s delay, 200 setpoints are ahead of the reference.
  EXPECT_EQ(error(two_link_yaml("streaming:\n  delay_s: 0.2\n")),
            "streaming.queue_records: 256 records hold less than twice the 200 setpoints a "
            "client at the loop's 1000 Hz has ahead of the reference with delay_s 0.2");
  EXPECT_EQ(error(two_link_yaml("streaming:\n  delay_s: 0.2\n  queue_records: 512\n")), "no error");
  EXPECT_EQ(error(two_link_yaml("control_socket:\n  path: /tmp/a.sock\n"
                                "streaming:\n  socket_path: /tmp/a.sock\n")),
            "streaming.socket_path: is the control socket's path (line 9)");
  EXPECT_THAT(error(two_link_yaml("streaming:\n  max_interval_s: 0\n")),
              testing::HasSubstr("streaming.max_interval_s"));
  EXPECT_THAT(error(two_link_yaml("streaming:\n  timeout_intervals: 0.5\n")),
              testing::HasSubstr("streaming.timeout_intervals"));
  EXPECT_THAT(error(two_link_yaml("streaming:\n  colour: red\n")),
              testing::HasSubstr("streaming.colour"));
}

TEST_F(StartChecks, TeachKeysAreCheckedAndDefaultFromTheGuard) {
  // Joint limits ±3.14 rad, effort limits 250 and 150 N·m (the URDF's).
  const Config c = load_config_file(dir_.write("teach.yaml", two_link_yaml()));
  const control::TeachTorqueOptions& t = c.teach.torque;
  EXPECT_DOUBLE_EQ(t.wall_lower_rad[0], -3.14 + 0.1);
  EXPECT_DOUBLE_EQ(t.wall_upper_rad[1], 3.14 - 0.1);
  EXPECT_DOUBLE_EQ(t.wall_stiffness_Nm_rad[0], 2.0 * 250.0 / 0.1);  // effort at half the margin
  EXPECT_DOUBLE_EQ(t.wall_stiffness_Nm_rad[1], 2.0 * 150.0 / 0.1);
  EXPECT_DOUBLE_EQ(t.wall_damping_Nms[1], 0.05 * 3000.0);
  EXPECT_DOUBLE_EQ(t.wall_damping_depth_rad, 0.002);
  EXPECT_DOUBLE_EQ(t.damping_Nms[0], 1.0);
  EXPECT_DOUBLE_EQ(c.teach.blend_s, 0.2);
  EXPECT_EQ(error(two_link_yaml("teach:\n  wall_stiffness_Nm_rad: [5000, 1000]\n")),
            "teach.wall_stiffness_Nm_rad: joint 2: 1000 N·m/rad is below "
            "safety.effort_limit_Nm / teach.wall_margin_rad = 1500: the wall would not reach the "
            "effort limit before the position limit (line 7)");
  EXPECT_EQ(error(two_link_yaml("safety:\n  position_lower_rad: [-0.1, -3]\n"
                                "  position_upper_rad: [0.1, 3]\n")),
            "teach.wall_margin_rad: joint 1: 0.1 rad inside each of the position limits [-0.1, "
            "0.1] (safety.position_lower_rad, safety.position_upper_rad) leaves no room");
  EXPECT_THAT(error(two_link_yaml("teach:\n  damping_Nms: [1, -2]\n")),
              testing::HasSubstr("teach.damping_Nms: joint 2: must not be negative"));
  EXPECT_THAT(error(two_link_yaml("teach:\n  wall_margin_rad: 0\n")),
              testing::HasSubstr("teach.wall_margin_rad: 0 is out of range (0, 1]"));
  EXPECT_THAT(error(two_link_yaml("teach:\n  wall_damping_depth_rad: 0.2\n")),
              testing::HasSubstr("teach.wall_damping_depth_rad: 0.2 is out of range (0, 0.1]"));
  EXPECT_THAT(error(two_link_yaml("teach:\n  blend_s: -1\n")), testing::HasSubstr("teach.blend_s"));
  EXPECT_THAT(error("robot:\n  urdf: " + kNominalUrdf + "\nhal:\n  sim:\n    urdf: " + kTrueUrdf +
                    "\n    external_torque:\n"
                    "      - {joint: 1, torque_Nm: 2, start_s: 3, end_s: 2}\n"),
              testing::HasSubstr("external_torque[0].end_s: must be after start_s"));
}

}  // namespace
}  // namespace ctracc::config::test
