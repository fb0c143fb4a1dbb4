#include "ctracc/traj/move_via_rest.hpp"

#include <cmath>

namespace ctracc::traj {

MoveViaRest::MoveViaRest(std::size_t dof)
    : stop_(dof), move_(dof), zeros_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof))) {}

bool MoveViaRest::plan_to(const Eigen::Ref<const Eigen::VectorXd>& q0,
                          const Eigen::Ref<const Eigen::VectorXd>& dq0,
                          const Eigen::Ref<const Eigen::VectorXd>& ddq0,
                          const Eigen::Ref<const Eigen::VectorXd>& target,
                          const RestQuinticLimits& limits,
                          const RestQuinticLimits* stop_limits) noexcept {
  stop_s_ = 0.0;
  if (move_.plan_to(q0, dq0, ddq0, target, limits)) return true;
  bool finite = true;
  for (Eigen::Index i = 0; i < q0.size(); ++i)
    finite = finite && std::isfinite(q0[i]) && std::isfinite(dq0[i]) && std::isfinite(ddq0[i]);
  if (stop_limits == nullptr || !finite) return false;
  // The stop as `hold` plans it: used even where its own check says a start beyond the velocity
  // limit could not be kept below it (it is then the shortest within the acceleration limit,
  // the most a stop can do).
  stop_.plan_stop(q0, dq0, ddq0, *stop_limits);
  if (!move_.plan_to(stop_.end_position(), zeros_, zeros_, target, limits)) return false;
  stop_s_ = stop_.duration_s();
  return true;
}

void MoveViaRest::sample(double t_s, Eigen::Ref<Eigen::VectorXd> qd,
                         Eigen::Ref<Eigen::VectorXd> dqd,
                         Eigen::Ref<Eigen::VectorXd> ddqd) const noexcept {
  if (t_s < stop_s_) {
    stop_.sample(t_s, qd, dqd, ddqd);
  } else {
    move_.sample(t_s - stop_s_, qd, dqd, ddqd);
  }
}

}  // namespace ctracc::traj
