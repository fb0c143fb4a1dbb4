// What a reload does with each changed key: applied at the next tick, at the next enable, or
// refused with its key path.

#include "ctracc/app/reload_plan.hpp"

#include <gtest/gtest.h>

namespace {

using ctracc::app::plan_reload;
using Values = std::map<std::string, std::string>;

const Values kRunning = {{"controller.kp", "100"},
                         {"controller.fuzzy.gain", "1"},
                         {"safety.velocity_limit_rad_s", "[2, 2]"},
                         {"safety.postmortem_ticks", "500"},
                         {"trajectory.type", "sinusoids"},
                         {"loop.rate_hz", "1000"},
                         {"loop.stop_ramp_s", "0.5"},
                         {"robot.gravity_m_s2", "[0, 0, -9.81]"},
                         {"robot.urdf.content", "0123456789abcdef"},
                         {"telemetry.log_path", "/tmp/a.csv"},
                         {"state_dir", "/var/lib/ctracc"}};

TEST(ReloadPlan, TheSameValuesChangeNothing) {
  const auto plan = plan_reload(kRunning, kRunning);
  EXPECT_FALSE(plan.changed());
  EXPECT_FALSE(plan.controller_changed);
  EXPECT_FALSE(plan.limits_changed);
}

TEST(ReloadPlan, ControllerAndSafetyAtTheNextTickTrajectoryAtTheNextEnable) {
  Values next = kRunning;
  next["controller.kp"] = "200";
  next["safety.velocity_limit_rad_s"] = "[1, 1]";
  next["trajectory.type"] = "hold";
  const auto plan = plan_reload(kRunning, next);
  EXPECT_EQ(plan.applied,
            (std::vector<std::string>{"controller.kp", "safety.velocity_limit_rad_s"}));
  EXPECT_EQ(plan.next_enable, std::vector<std::string>{"trajectory.type"});
  EXPECT_TRUE(plan.refused.empty());
  EXPECT_TRUE(plan.controller_changed);
  EXPECT_TRUE(plan.limits_changed);
}

TEST(ReloadPlan, EverythingElseIsRefusedWithItsKeyPath) {
  Values next = kRunning;
  next["controller.kp"] = "200";
  next["robot.gravity_m_s2"] = "[0, 0, -9.7]";
  next["loop.stop_ramp_s"] = "2";
  next["safety.postmortem_ticks"] = "1000";
  next["robot.urdf.content"] = "fedcba9876543210";
  next.erase("telemetry.log_path");             // a key that vanished
  next["control_socket.path"] = "/run/x.sock";  // and one that appeared
  const auto plan = plan_reload(kRunning, next);
  EXPECT_EQ(plan.refused,
            (std::vector<std::string>{"control_socket.path", "loop.stop_ramp_s",
                                      "robot.gravity_m_s2", "robot.urdf.content",
                                      "safety.postmortem_ticks", "telemetry.log_path"}));
  EXPECT_EQ(plan.refusal("/etc/ctracc/robot.yaml"),
            "/etc/ctracc/robot.yaml: control_socket.path, loop.stop_ramp_s, robot.gravity_m_s2, "
            "robot.urdf.content, safety.postmortem_ticks, telemetry.log_path: changed; needs a "
            "restart (nothing applied)");
}

TEST(ReloadPlan, ASectionNameIsMatchedWholly) {
  // "controllers.x" or "safetyx" are not under controller / safety.
  Values a = {{"controllers.x", "1"}, {"safetyx", "1"}};
  Values b = {{"controllers.x", "2"}, {"safetyx", "2"}};
  const auto plan = plan_reload(a, b);
  EXPECT_EQ(plan.refused, (std::vector<std::string>{"controllers.x", "safetyx"}));
}

}  // namespace
