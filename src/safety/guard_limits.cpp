#include "ctracc/safety/guard_limits.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace ctracc::safety {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void check_size(const Eigen::VectorXd& v, std::size_t n, const char* name) {
  if (static_cast<std::size_t>(v.size()) != n) {
    throw SafetyOptionsError(
        fmt::format("safety: {} has {} entries for {} joints", name, v.size(), n));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isnan(v[i]))
      throw SafetyOptionsError(fmt::format("safety: {} of joint {} is NaN", name, i + 1));
  }
}

}  // namespace

GuardOptions permissive_guard_options(std::size_t dof, double effort_limit_Nm) {
  const auto n = static_cast<Eigen::Index>(dof);
  GuardOptions o;
  o.effort_limit_Nm = Eigen::VectorXd::Constant(n, effort_limit_Nm);
  o.position_lower_rad = Eigen::VectorXd::Constant(n, -kInf);
  o.position_upper_rad = Eigen::VectorXd::Constant(n, kInf);
  o.velocity_limit_rad_s = Eigen::VectorXd::Constant(n, kInf);
  o.tracking_error_limit_rad = Eigen::VectorXd::Constant(n, kInf);
  o.damping_Nms = Eigen::VectorXd::Zero(n);
  return o;
}

GuardLimits::GuardLimits(std::size_t dof, GuardOptions options)
    : n_(dof), options_(std::move(options)) {
  check_size(options_.effort_limit_Nm, n_, "effort_limit_Nm");
  check_size(options_.position_lower_rad, n_, "position_lower_rad");
  check_size(options_.position_upper_rad, n_, "position_upper_rad");
  check_size(options_.velocity_limit_rad_s, n_, "velocity_limit_rad_s");
  check_size(options_.tracking_error_limit_rad, n_, "tracking_error_limit_rad");
  check_size(options_.damping_Nms, n_, "damping_Nms");
  for (std::size_t j = 0; j < n_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    // A finite, positive effort limit: the fault reaction and the saturation are bounded by it.
    if (!(options_.effort_limit_Nm[i] > 0.0) || !std::isfinite(options_.effort_limit_Nm[i])) {
      throw SafetyOptionsError(
          fmt::format("safety: effort limit of joint {} must be positive and finite", j + 1));
    }
    if (options_.position_lower_rad[i] > options_.position_upper_rad[i]) {
      throw SafetyOptionsError(
          fmt::format("safety: position limits of joint {} are inverted", j + 1));
    }
    if (!(options_.velocity_limit_rad_s[i] > 0.0) ||
        !(options_.tracking_error_limit_rad[i] > 0.0)) {
      throw SafetyOptionsError(fmt::format(
          "safety: velocity and tracking-error limits of joint {} must be positive", j + 1));
    }
    if (options_.damping_Nms[i] < 0.0 || !std::isfinite(options_.damping_Nms[i])) {
      throw SafetyOptionsError(
          fmt::format("safety: damping of joint {} must be finite and not negative", j + 1));
    }
  }
  if (options_.stale_feedback_ticks < 1 || options_.overrun_streak_limit < 1 ||
      options_.bus_error_streak_limit < 1) {
    throw SafetyOptionsError("safety: staleness and streak limits must be at least 1 tick");
  }
  if (!(options_.period_s > 0.0) || !std::isfinite(options_.period_s))
    throw SafetyOptionsError("safety: period_s must be positive and finite");
  stale_after_ns_ = static_cast<std::int64_t>(
      std::llround(options_.stale_feedback_ticks * options_.period_s * 1e9));
}

}  // namespace ctracc::safety
