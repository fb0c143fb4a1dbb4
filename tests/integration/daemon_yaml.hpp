#pragma once
// The integration tests' daemon configuration (the paper scenario of
// tests/fixtures/config/daemon_sim.yaml on the sim HAL), with the keys the tests vary, written
// as a file with absolute URDF paths. Written atomically (temporary file, rename), so that a
// reload never reads half a file.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace ctracc::test {

struct DaemonYaml {
  double stop_ramp_s = 0.2;
  double kp = 40000;
  double kv = 400;
  std::string gravity_m_s2;  ///< empty: the default
  double tracking_error_limit_rad = 0.5;
  std::string velocity_limit_rad_s;  ///< empty: the URDF's
  int stale_feedback_ticks = 20;
  /// Long: what these tests check is what the arm does, not the loop's timing, and an
  /// ASan-built daemon on two cores shared with a VM and another test has missed 287 periods
  /// in half a second, latching the default streak of 10 (the guard's overrun fault is tested
  /// in tests/safety/guard_test.cpp).
  int overrun_streak_limit = 100000;
  std::string feedback_stops_after_s;  ///< empty: never
  int telemetry_decimation = 1;
  std::string disable_action;  ///< empty: the default (brake, the sim drives have brakes)
  /// The plant's friction (80 N m Coulomb) and disturbance (10 N m); false: neither, the arm
  /// only under gravity (and the nominal model's mass mismatch).
  bool friction_and_disturbance = true;
  std::string extra_loop;  ///< more `loop:` lines, e.g. "  fifo_priority: 10\n"
  /// The whole `trajectory:` section; empty: the paper's sinusoids.
  std::string trajectory;
  std::string extra_sim;     ///< more `hal.sim:` lines, e.g. "    external_torque: ...\n"
  std::string extra_safety;  ///< more `safety:` lines, e.g. "  position_lower_rad: ...\n"
  /// The controller's nominal model: the paper's (masses 20 % low); "two_link_paper.urdf":
  /// the plant's own.
  std::string nominal_urdf = "two_link_paper_nominal.urdf";
  std::string extra_sections;  ///< whole sections at the end, e.g. "streaming:\n  ...\n"
};

inline std::string daemon_yaml_text(const DaemonYaml& y) {
  const std::string urdf = CTRACC_SOURCE_DIR "/config/urdf/";
  std::string t;
  t += "robot:\n  urdf: " + urdf + y.nominal_urdf + "\n  joints: [joint1, joint2]\n";
  if (!y.gravity_m_s2.empty()) t += "  gravity_m_s2: " + y.gravity_m_s2 + "\n";
  t += "loop:\n  rate_hz: 1000\n  stop_ramp_s: " + std::to_string(y.stop_ramp_s) +
       "\n  lock_memory: false\n" + y.extra_loop;
  t += "controller:\n  case: ctracc\n  kp: " + std::to_string(y.kp) +
       "\n  kv: " + std::to_string(y.kv) +
       "\n  hinf: {xi: 0.3, q: 3000, r_inv: 20}\n"
       "  fuzzy: {structure: single, kappa: 10, lambda_per_s: 0.03, gain: 20, theta_max: 1000}\n";
  t += y.trajectory.empty()
           ? "trajectory:\n  type: sinusoids\n  period_s: 6.283185307179586\n"
             "  approach: {max_velocity_rad_s: 2.0, max_acceleration_rad_s2: 4.0}\n"
           : y.trajectory;
  t += "hal:\n  type: sim\n  sim:\n    urdf: " + urdf + "two_link_paper.urdf\n";
  if (y.friction_and_disturbance) {
    t += "    friction: {coulomb_Nm: 80, viscous_Nms: 10, sign: smooth, smooth_velocity_rad_s: "
         "0.05}\n"
         "    disturbance:\n"
         "      - {joint: 1, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 0}\n"
         "      - {joint: 2, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 1.5707963267948966}\n";
  }
  // 4 RK4 steps per 1 ms tick, not 10: the same tracking to 0.05 % in Ep, and 2.5 times less
  // plant work, which the sanitizer builds need to keep 1 kHz (docs/TESTING.md, "The plant in
  // the process tests").
  t += "    substeps: 4\n";
  if (!y.feedback_stops_after_s.empty())
    t += "    feedback_stops_after_s: " + y.feedback_stops_after_s + "\n";
  t += y.extra_sim;
  t += "safety:\n  tracking_error_limit_rad: " + std::to_string(y.tracking_error_limit_rad) +
       "\n  stale_feedback_ticks: " + std::to_string(y.stale_feedback_ticks) +
       "\n  overrun_streak_limit: " + std::to_string(y.overrun_streak_limit) +
       "\n  reaction: damping\n  damping_Nms: 5\n";
  if (!y.velocity_limit_rad_s.empty())
    t += "  velocity_limit_rad_s: " + y.velocity_limit_rad_s + "\n";
  if (!y.disable_action.empty()) t += "  disable_action: " + y.disable_action + "\n";
  t += y.extra_safety;
  t += "telemetry:\n  decimation: " + std::to_string(y.telemetry_decimation) + "\n";
  t += y.extra_sections;
  return t;
}

inline void write_daemon_yaml(const std::string& path, const DaemonYaml& y) {
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    out << daemon_yaml_text(y);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace ctracc::test
