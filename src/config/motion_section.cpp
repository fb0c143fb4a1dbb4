// `motion` -> MotionConfig: the limits every reference is planned with (moves, stops) or
// checked against. They sit below the guard's limits, which latch a fault (docs/CONFIG.md).

#include <fmt/format.h>

#include <cmath>

#include "sections.hpp"

namespace ctracc::config::detail {

// rad/s²: at least what the shipped configurations give their approach (4) and what the
// paper's trajectory needs (2.235 rad/s² at its peak, Section 4). Set it to what the arm and
// its load allow.
constexpr double kDefaultMaxAcceleration = 4.0;
// A move plans to cruise at max_velocity_rad_s and the tracking arm overshoots it by its
// tracking error's rate: at the guard's own limit, one late tick latches a velocity fault
// (4.42 against 4 rad/s was seen under load). By default a move keeps 20 % below the guard.
constexpr double kDefaultVelocityShareOfGuard = 0.8;
// rad/s: where the guard has no velocity limit (the URDF's <limit velocity> is 0).
constexpr double kDefaultVelocityWithoutGuard = 1.0;

MotionConfig read_motion(YamlMap m, const model::Chain& chain,
                         const Eigen::VectorXd& guard_velocity_rad_s) {
  const auto n = static_cast<Eigen::Index>(chain.dof());
  MotionConfig c;
  Eigen::VectorXd velocity(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double guard = guard_velocity_rad_s[i];
    velocity[i] =
        std::isfinite(guard) ? kDefaultVelocityShareOfGuard * guard : kDefaultVelocityWithoutGuard;
  }
  c.max_velocity_rad_s = m.vector("max_velocity_rad_s", n, velocity);
  c.max_acceleration_rad_s2 =
      m.vector("max_acceleration_rad_s2", n, Eigen::VectorXd::Constant(n, kDefaultMaxAcceleration));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(c.max_velocity_rad_s[i] > 0.0))
      m.fail("max_velocity_rad_s", fmt::format("joint {}: must be positive", i + 1));
    if (!(c.max_velocity_rad_s[i] < guard_velocity_rad_s[i])) {
      m.fail("max_velocity_rad_s",
             fmt::format("joint {}: {:g} is not below safety.velocity_limit_rad_s ({:g}): a move "
                         "cruising at the guard's limit latches a velocity fault on its first "
                         "overshoot (default: {:g} % of it)",
                         i + 1, c.max_velocity_rad_s[i], guard_velocity_rad_s[i],
                         100.0 * kDefaultVelocityShareOfGuard));
    }
    if (!(c.max_acceleration_rad_s2[i] > 0.0))
      m.fail("max_acceleration_rad_s2", fmt::format("joint {}: must be positive", i + 1));
  }
  c.stop_max_s = m.number_in("stop_max_s", c.stop_max_s, 0.01, 60.0);
  m.finish();
  return c;
}

}  // namespace ctracc::config::detail
