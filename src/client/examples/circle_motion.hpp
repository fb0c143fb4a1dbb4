#pragma once
// The motion ctracc-stream-circle streams (stream_circle.cpp), as a pure function of time, so that
// tests/client/stream_client_test.cpp can check what the daemon will be sent.
//
// Joints 0 and 1 trace a circle of radius ρ(t) around the start position, at one turn per
// period: q0 = s0 + ρ cos θ, q1 = s1 + ρ sin θ, θ = 2π t / period. The radius grows from 0 to
// `radius_rad` over the first period along the quintic smoothstep σ(u) = 10u³ − 15u⁴ + 6u⁵, whose
// first and second derivatives vanish at both ends. The first sample is therefore the start
// position itself (the daemon takes a stream's first setpoint only within its start tolerance of
// the held position, docs/STREAMING.md), and velocity and acceleration start at 0 and stay
// continuous when the ramp ends. The other joints hold their start.
//
// |q̇| on the plane of joints 0 and 1 is sqrt(ρ'² + (ρω)²) ≤ sqrt(1.875² + (2π)²) r / period
// ≈ 6.56 r / period (σ' peaks at 15/8).

#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>

namespace ctracc::client::examples {

/// q and its analytic time derivative dq at `t_s` seconds from the start of the motion (t ≤ 0:
/// the start, at rest). `q`, `dq` and `start` have one value per joint; a 1-joint arm moves joint 0
/// only. `period_s` > 0.
inline void circle_motion(double t_s, std::span<const double> start, double radius_rad,
                          double period_s, std::span<double> q, std::span<double> dq) noexcept {
  for (std::size_t i = 0; i < start.size() && i < q.size() && i < dq.size(); ++i) {
    q[i] = start[i];
    dq[i] = 0.0;
  }
  if (t_s <= 0.0) return;
  const double u = std::fmin(t_s / period_s, 1.0);
  const double sigma = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
  const double dsigma = 30.0 * u * u * (1.0 - u) * (1.0 - u) / period_s;  // d/dt, 0 once u = 1
  const double rho = radius_rad * sigma;
  const double drho = radius_rad * dsigma;
  const double omega = 2.0 * std::numbers::pi / period_s;
  const double theta = omega * t_s;
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  if (q.size() > 0 && dq.size() > 0 && start.size() > 0) {
    q[0] = start[0] + rho * c;
    dq[0] = drho * c - rho * omega * s;
  }
  if (q.size() > 1 && dq.size() > 1 && start.size() > 1) {
    q[1] = start[1] + rho * s;
    dq[1] = drho * s + rho * omega * c;
  }
}

}  // namespace ctracc::client::examples
