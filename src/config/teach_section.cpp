// `teach` -> TeachConfig: the torque of hand guiding (control/teach_torque.hpp): the joint
// damping, and the soft-limit walls inside the guard's position limits (docs/CONFIG.md).

#include <fmt/format.h>

#include <cmath>
#include <string>

#include "ctracc/config/config_error.hpp"
#include "damping_stability.hpp"
#include "sections.hpp"

namespace ctracc::config::detail {

TeachConfig read_teach(YamlMap m, const safety::GuardOptions& guard, const model::Chain& nominal,
                       double rate_hz, HalType hal) {
  const Eigen::Index n = guard.effort_limit_Nm.size();
  TeachConfig c;
  control::TeachTorqueOptions& t = c.torque;
  // Default: 1 N·m·s/rad, lower on joints too light for it (a wrist).
  t.damping_Nms = m.vector("damping_Nms", n, stable_default_damping(nominal, 1.0, rate_hz, hal));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(t.damping_Nms[i] >= 0.0))
      m.fail("damping_Nms", fmt::format("joint {}: must not be negative", i + 1));
  }
  // Teach's torque is gravity and this damper, which must be stable on its own (the hand is
  // not a controller): damping_stability.hpp.
  const std::string unstable =
      damping_stability_problem(nominal, t.damping_Nms, rate_hz, hal, "the teach damping");
  if (!unstable.empty()) m.fail("damping_Nms", unstable);
  c.wall_margin_rad = m.number_in("wall_margin_rad", c.wall_margin_rad, 0.0, 1.0, true);
  const double margin = c.wall_margin_rad;
  t.wall_lower_rad = guard.position_lower_rad.array() + margin;  // −∞ stays −∞: no wall
  t.wall_upper_rad = guard.position_upper_rad.array() - margin;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(t.wall_lower_rad[i] < t.wall_upper_rad[i])) {
      m.fail("wall_margin_rad",
             fmt::format("joint {}: {:g} rad inside each of the position limits [{:g}, {:g}] "
                         "(safety.position_lower_rad, safety.position_upper_rad) leaves no room",
                         i + 1, margin, guard.position_lower_rad[i], guard.position_upper_rad[i]));
    }
  }
  // Default: the wall pushes back with the whole effort limit halfway to the guard's limit.
  t.wall_stiffness_Nm_rad =
      m.vector("wall_stiffness_Nm_rad", n, guard.effort_limit_Nm * (2.0 / margin));
  for (Eigen::Index i = 0; i < n; ++i) {
    const double k = t.wall_stiffness_Nm_rad[i];
    const double need = guard.effort_limit_Nm[i] / margin;
    if (!(k >= need)) {
      // A softer wall would let the arm be pushed onto the guard's limit (a latched fault)
      // before it pushes back with all the drive has.
      m.fail("wall_stiffness_Nm_rad",
             fmt::format("joint {}: {:g} N·m/rad is below safety.effort_limit_Nm / "
                         "teach.wall_margin_rad = {:g}: the wall would not reach the effort "
                         "limit before the position limit",
                         i + 1, k, need));
    }
  }
  // Default: a time constant B / K of 50 ms (over-damped for links up to about 3 kg·m² on the
  // default stiffness of a 250 N·m joint: B ≥ 2 √(K I)).
  t.wall_damping_Nms = m.vector("wall_damping_Nms", n, t.wall_stiffness_Nm_rad * 0.05);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(t.wall_damping_Nms[i] >= 0.0))
      m.fail("wall_damping_Nms", fmt::format("joint {}: must not be negative", i + 1));
  }
  t.wall_damping_depth_rad =
      m.number_in("wall_damping_depth_rad", std::min(0.002, margin), 0.0, margin, true);
  c.blend_s = m.number_in("blend_s", c.blend_s, 0.0, 10.0);
  m.finish();
  int joint = -1;
  const std::string problem =
      control::teach_torque_options_problem(t, static_cast<std::size_t>(n), &joint);
  if (!problem.empty())
    throw ConfigError(m.file(), m.path(), fmt::format("joint {}: {}", joint + 1, problem));
  return c;
}

}  // namespace ctracc::config::detail
