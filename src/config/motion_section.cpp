// `motion` -> MotionConfig: the limits every reference is planned with (moves, stops) or
// checked against. Defaults from the URDF's <limit velocity>; they sit below the guard's limits,
// which latch a fault (docs/CONFIG.md).

#include <fmt/format.h>

#include <cmath>

#include "sections.hpp"

namespace ctracc::config::detail {

// rad/s²: at least what the shipped configurations give their approach (4) and what the
// paper's trajectory needs (2.235 rad/s² at its peak, Section 4). Set it to what the arm and
// its load allow.
constexpr double kDefaultMaxAcceleration = 4.0;

MotionConfig read_motion(YamlMap m, const model::Chain& chain) {
  const auto n = static_cast<Eigen::Index>(chain.dof());
  MotionConfig c;
  Eigen::VectorXd velocity(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = chain.joints[static_cast<std::size_t>(i)].limits.velocity;
    velocity[i] = v > 0.0 ? v : 1.0;
  }
  c.max_velocity_rad_s = m.vector("max_velocity_rad_s", n, velocity);
  c.max_acceleration_rad_s2 =
      m.vector("max_acceleration_rad_s2", n, Eigen::VectorXd::Constant(n, kDefaultMaxAcceleration));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(c.max_velocity_rad_s[i] > 0.0))
      m.fail("max_velocity_rad_s", fmt::format("joint {}: must be positive", i + 1));
    if (!(c.max_acceleration_rad_s2[i] > 0.0))
      m.fail("max_acceleration_rad_s2", fmt::format("joint {}: must be positive", i + 1));
  }
  c.stop_max_s = m.number_in("stop_max_s", c.stop_max_s, 0.01, 60.0);
  m.finish();
  return c;
}

}  // namespace ctracc::config::detail
