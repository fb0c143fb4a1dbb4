// Recursive Newton–Euler algorithm, Featherstone (2008) Table 5.1, with gravity introduced as
// a fictitious base acceleration a_0 = −g so that G(q) comes out of the same recursion.

#include "ctracc/model/rnea.hpp"

#include "joint_poses.hpp"
#include "spatial.hpp"

namespace ctracc::model {
namespace {

using spatial::Vector6d;

// Shared recursion, gravity always included (as a base acceleration −g). `dq` may be null for
// q̇ = 0 (no velocity-product terms: gravity only), `ddq` null for q̈ = 0.
void recursive_newton_euler(const Chain& chain, DynamicsWorkspace& ws,
                            const Eigen::Ref<const Eigen::VectorXd>& q, const double* dq,
                            const double* ddq, Eigen::Ref<Eigen::VectorXd> tau) {
  const std::size_t n = chain.dof();
  detail::update_joint_poses(chain, ws, q);

  Vector6d v_parent = Vector6d::Zero();
  Vector6d a_parent = Vector6d::Zero();
  a_parent.tail<3>() = -chain.gravity;

  for (std::size_t i = 0; i < n; ++i) {
    const spatial::FramePose X = detail::joint_pose(ws, i);
    const int s = ws.subspace_index[i];  // S_i = e_s
    Vector6d& v = ws.velocity[i];
    Vector6d& a = ws.acceleration[i];
    a = spatial::motion_to_child(X, a_parent);
    if (dq != nullptr) {
      v = spatial::motion_to_child(X, v_parent);
      v[s] += dq[i];
      a += spatial::cross_motion_unit_z(v, s, dq[i]);
    } else {
      v.setZero();
    }
    if (ddq != nullptr) a[s] += ddq[i];
    const spatial::BodyInertia& I = ws.body_inertia[i];
    ws.force[i] = spatial::apply(I, a);
    if (dq != nullptr) ws.force[i] += spatial::cross_force(v, spatial::apply(I, v));
    v_parent = v;
    a_parent = a;
  }

  for (std::size_t k = n; k-- > 0;) {
    tau[static_cast<Eigen::Index>(k)] = ws.force[k][ws.subspace_index[k]];
    if (k > 0) ws.force[k - 1] += spatial::force_to_parent(detail::joint_pose(ws, k), ws.force[k]);
  }
}

}  // namespace

void rnea(const Chain& chain, DynamicsWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& q,
          const Eigen::Ref<const Eigen::VectorXd>& dq, const Eigen::Ref<const Eigen::VectorXd>& ddq,
          Eigen::Ref<Eigen::VectorXd> tau) {
  recursive_newton_euler(chain, ws, q, dq.data(), ddq.data(), tau);
}

void nonlinear_effects(const Chain& chain, DynamicsWorkspace& ws,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq, Eigen::Ref<Eigen::VectorXd> h) {
  recursive_newton_euler(chain, ws, q, dq.data(), nullptr, h);
}

void gravity_torque(const Chain& chain, DynamicsWorkspace& ws,
                    const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> g) {
  recursive_newton_euler(chain, ws, q, nullptr, nullptr, g);
}

}  // namespace ctracc::model
