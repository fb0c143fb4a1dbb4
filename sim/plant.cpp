#include "ctracc/sim/plant.hpp"

#include <fmt/format.h>

namespace ctracc::sim {
namespace {

void check_vector(const Eigen::VectorXd& v, std::size_t n, const char* name) {
  if (static_cast<std::size_t>(v.size()) != n) {
    throw PlantError(fmt::format("plant: {} has {} entries for {} joints", name, v.size(), n));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]) || v[i] < 0.0) {
      throw PlantError(
          fmt::format("plant: {}[{}] = {} must be finite and non-negative", name, i, v[i]));
    }
  }
}

}  // namespace

Plant::Plant(model::Chain true_robot, PlantOptions options)
    : dynamics_(std::move(true_robot)), options_(std::move(options)), encoder_(options_.encoder) {
  const std::size_t n = dynamics_.dof();
  check_vector(options_.friction.coulomb_Nm, n, "friction.coulomb_Nm");
  check_vector(options_.friction.viscous_Nms, n, "friction.viscous_Nms");
  if (options_.friction.sign == SignModel::kSmooth &&
      !(options_.friction.smooth_velocity_rad_s > 0.0)) {
    throw PlantError(fmt::format("plant: friction.smooth_velocity_rad_s = {} must be positive",
                                 options_.friction.smooth_velocity_rad_s));
  }
  for (const DisturbanceTerm& term : options_.disturbance.terms) {
    if (term.joint >= n) {
      throw PlantError(
          fmt::format("plant: disturbance term on joint {} of a {}-joint robot", term.joint, n));
    }
  }
  for (const ExternalTorque& push : options_.disturbance.pushes) {
    if (push.joint >= n) {
      throw PlantError(
          fmt::format("plant: external torque on joint {} of a {}-joint robot", push.joint, n));
    }
  }
  if (options_.substeps < 1)
    throw PlantError(fmt::format("plant: substeps = {} must be at least 1", options_.substeps));
  const auto size = static_cast<Eigen::Index>(n);
  for (Eigen::VectorXd* v : {&q_, &dq_, &q_next_, &dq_next_, &stage_q_, &v2_, &v3_, &v4_, &a1_,
                             &a2_, &a3_, &a4_, &net_, &f_, &disturbance_}) {
    v->setZero(size);
  }
}

void Plant::reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& dq, double t_s) {
  q_ = q;
  dq_ = dq;
  t_ = t_s;
}

bool Plant::acceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& dq, double t,
                         const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::VectorXd& ddq) {
  friction_torque(options_.friction, dq, f_);
  if (!(t == disturbance_t_)) {
    disturbance_torque(options_.disturbance, t, disturbance_);
    disturbance_t_ = t;
  }
  net_ = tau - f_ - disturbance_;  // τ − F of (1): friction and disturbance are on F's side
  return dynamics_.forward(q, dq, net_, ddq);
}

bool Plant::step(const Eigen::Ref<const Eigen::VectorXd>& tau, double dt_s) {
  const double h = dt_s / options_.substeps;
  double t = t_;
  // Integrate copies, so that a failure leaves the state untouched.
  q_next_ = q_;
  dq_next_ = dq_;
  for (int s = 0; s < options_.substeps; ++s) {
    // Classical RK4 on x = (q, v), ẋ = (v, q̈(q, v, t)).
    const Eigen::VectorXd& v1 = dq_next_;
    if (!acceleration(q_next_, v1, t, tau, a1_)) return false;
    v2_ = v1 + 0.5 * h * a1_;
    stage_q_ = q_next_ + 0.5 * h * v1;
    if (!acceleration(stage_q_, v2_, t + 0.5 * h, tau, a2_)) return false;
    v3_ = v1 + 0.5 * h * a2_;
    stage_q_ = q_next_ + 0.5 * h * v2_;
    if (!acceleration(stage_q_, v3_, t + 0.5 * h, tau, a3_)) return false;
    v4_ = v1 + h * a3_;
    stage_q_ = q_next_ + h * v3_;
    if (!acceleration(stage_q_, v4_, t + h, tau, a4_)) return false;
    q_next_ += (h / 6.0) * (v1 + 2.0 * v2_ + 2.0 * v3_ + v4_);
    dq_next_ += (h / 6.0) * (a1_ + 2.0 * a2_ + 2.0 * a3_ + a4_);
    t += h;
  }
  if (!q_next_.allFinite() || !dq_next_.allFinite()) return false;
  q_ = q_next_;
  dq_ = dq_next_;
  t_ = t;
  return true;
}

void Plant::measure(Eigen::Ref<Eigen::VectorXd> q_measured,
                    Eigen::Ref<Eigen::VectorXd> dq_measured) {
  encoder_.measure(q_, dq_, q_measured, dq_measured);
}

}  // namespace ctracc::sim
