#pragma once
// What a reload does with each key that changed (docs/OPERATIONS.md, "Reload"): the controller
// and the safety limits are applied at the next tick, the trajectory at the next enable, and
// every other key is refused with its key path, because the running daemon cannot change it
// (the robot, the HAL, the loop's rate and scheduling, buffers sized at start, files opened at
// start). A reload with any refused key applies nothing.

#include <map>
#include <string>
#include <vector>

namespace ctracc::app {

struct ReloadPlan {
  std::vector<std::string> applied;      ///< controller.*, safety.*, motion.*, teach.*: next tick
  std::vector<std::string> next_enable;  ///< trajectory.*: used from the next enable
  std::vector<std::string> refused;      ///< everything else: needs a restart
  bool controller_changed = false;
  bool limits_changed = false;
  bool motion_changed = false;  ///< the reference limits (motion.*) that stops are planned with
  bool teach_changed = false;   ///< the teach torque (teach.*)

  bool changed() const { return !applied.empty() || !next_enable.empty() || !refused.empty(); }
  /// "FILE: loop.stop_ramp_s, robot.gravity_m_s2: changed; needs a restart (nothing applied)".
  std::string refusal(const std::string& file) const;
};

/// Compares the effective values of two loads of the file (config::Config::values: key path ->
/// value text; a key present in one only counts as changed).
ReloadPlan plan_reload(const std::map<std::string, std::string>& running,
                       const std::map<std::string, std::string>& next);

}  // namespace ctracc::app
