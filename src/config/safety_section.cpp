// `safety` -> safety::GuardOptions (defaults from the URDF's <limit>), checked by building the
// guard as ctraccd does.

#include <fmt/format.h>

#include <limits>

#include "ctracc/safety/guard.hpp"
#include "damping_stability.hpp"
#include "sections.hpp"

namespace ctracc::config::detail {

SafetyConfig read_safety(YamlMap m, const model::Chain& chain, double rate_hz, HalType hal,
                         bool hal_can_brake) {
  const std::size_t n = chain.dof();
  const auto index = static_cast<Eigen::Index>(n);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  SafetyConfig s;
  safety::GuardOptions& g = s.guard;
  Eigen::VectorXd effort(index), lower(index), upper(index), velocity(index);
  for (std::size_t j = 0; j < n; ++j) {
    const model::JointLimits& l = chain.joints[j].limits;
    const auto i = static_cast<Eigen::Index>(j);
    effort[i] = l.effort;
    lower[i] = l.has_position_limits ? l.lower : -kInf;
    upper[i] = l.has_position_limits ? l.upper : kInf;
    velocity[i] = l.velocity > 0.0 ? l.velocity : kInf;
  }
  g.effort_limit_Nm = m.vector("effort_limit_Nm", index, effort);
  for (std::size_t j = 0; j < n; ++j) {
    if (!(g.effort_limit_Nm[static_cast<Eigen::Index>(j)] > 0.0)) {
      m.fail("effort_limit_Nm", fmt::format("joint {} ({}) has no positive effort limit: give one "
                                            "here or in the URDF's <limit effort>",
                                            j + 1, chain.joints[j].name));
    }
  }
  g.position_lower_rad = m.vector("position_lower_rad", index, lower);
  g.position_upper_rad = m.vector("position_upper_rad", index, upper);
  for (Eigen::Index i = 0; i < index; ++i) {
    if (g.position_lower_rad[i] > g.position_upper_rad[i])
      m.fail("position_lower_rad", fmt::format("joint {}: lower above upper", i + 1));
  }
  g.velocity_limit_rad_s = m.vector("velocity_limit_rad_s", index, velocity);
  g.tracking_error_limit_rad =
      m.vector("tracking_error_limit_rad", index, Eigen::VectorXd::Constant(index, 0.5));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (!(g.velocity_limit_rad_s[i] > 0.0))
      m.fail("velocity_limit_rad_s", "every limit must be positive");
    if (!(g.tracking_error_limit_rad[i] > 0.0))
      m.fail("tracking_error_limit_rad", "every limit must be positive");
  }
  g.stale_feedback_ticks =
      static_cast<int>(m.integer_in("stale_feedback_ticks", g.stale_feedback_ticks, 1, 100000));
  g.overrun_streak_limit =
      static_cast<int>(m.integer_in("overrun_streak_limit", g.overrun_streak_limit, 1, 100000));
  g.bus_error_streak_limit =
      static_cast<int>(m.integer_in("bus_error_streak_limit", g.bus_error_streak_limit, 1, 100000));
  const std::string reaction = m.choice("reaction", "damping", {"damping", "zero_torque"});
  g.reaction =
      reaction == "damping" ? safety::FaultReaction::kDamping : safety::FaultReaction::kZeroTorque;
  g.damping_Nms = m.vector("damping_Nms", index, Eigen::VectorXd::Constant(index, 5.0));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (g.damping_Nms[i] < 0.0) m.fail("damping_Nms", "must not be negative");
  }
  // The damping reaction τ = −d q̇ is itself a discrete loop on the arm's inertia
  // (damping_stability.hpp).
  const std::string unstable =
      damping_stability_problem(chain, g.damping_Nms, rate_hz, hal, "the damping reaction");
  if (!unstable.empty()) m.fail("damping_Nms", unstable);
  const long ticks = m.integer_in("postmortem_ticks", 500, 1, 100000);
  // The guard holds the last ticks in a ring and a frozen copy, each (2 + 7 n) doubles a tick.
  const std::size_t bytes_per_tick = 2 * safety::Guard::postmortem_record_width(n) * sizeof(double);
  if (static_cast<std::size_t>(ticks) > kMaxPostmortemBytes / bytes_per_tick) {
    m.fail("postmortem_ticks",
           fmt::format("{} ticks of {} joints need {} bytes, more than the {} MiB the post-mortem "
                       "buffers may lock in memory (at most {} ticks)",
                       ticks, n, static_cast<std::size_t>(ticks) * bytes_per_tick,
                       kMaxPostmortemBytes >> 20, kMaxPostmortemBytes / bytes_per_tick));
  }
  g.postmortem_ticks = static_cast<std::size_t>(ticks);
  g.period_s = 1.0 / rate_hz;
  // Leaving power: the drives' brakes where the HAL has them, otherwise the holding torque
  // ramped down (an arm under gravity must not be dropped by default).
  const std::string action = m.choice("disable_action", hal_can_brake ? "brake" : "ramp",
                                      {"brake", "zero_torque", "ramp"});
  if (action == "brake" && !hal_can_brake) {
    m.fail("disable_action",
           hal == HalType::kSim
               ? "brake: hal.sim.brake is false (the simulated drives have no brakes); use ramp "
                 "or zero_torque"
               : "brake: an MIT actuator has no holding brake to close (only CiA 402 drives "
                 "leave operation with their brakes); use ramp or zero_torque");
  }
  s.disable_action = action == "brake"         ? safety::DisableAction::kBrake
                     : action == "zero_torque" ? safety::DisableAction::kZeroTorque
                                               : safety::DisableAction::kRamp;
  s.brake_delay_s = m.number_in("brake_delay_s", s.brake_delay_s, 0.0, 10.0);
  m.finish();
  try {
    const safety::Guard probe(n, g);
  } catch (const std::exception& e) {
    throw ConfigError(m.file(), m.path(), e.what());
  }
  return s;
}

}  // namespace ctracc::config::detail
