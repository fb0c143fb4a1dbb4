#include "ctracc/control/teach_torque.hpp"

#include <algorithm>
#include <cmath>

namespace ctracc::control {

const char* teach_torque_options_problem(const TeachTorqueOptions& o, std::size_t dof, int* joint) {
  const auto n = static_cast<Eigen::Index>(dof);
  for (const Eigen::VectorXd* v : {&o.damping_Nms, &o.wall_lower_rad, &o.wall_upper_rad,
                                   &o.wall_stiffness_Nm_rad, &o.wall_damping_Nms}) {
    if (v->size() != n) return "a vector has the wrong number of joints";
  }
  if (!(o.wall_damping_depth_rad > 0.0) || !std::isfinite(o.wall_damping_depth_rad))
    return "the wall damping depth must be positive";
  for (Eigen::Index i = 0; i < n; ++i) {
    if (joint != nullptr) *joint = static_cast<int>(i);
    if (!(o.damping_Nms[i] >= 0.0) || !std::isfinite(o.damping_Nms[i]))
      return "the damping must be finite and not negative";
    if (!(o.wall_stiffness_Nm_rad[i] > 0.0) || !std::isfinite(o.wall_stiffness_Nm_rad[i]))
      return "the wall stiffness must be finite and positive";
    if (!(o.wall_damping_Nms[i] >= 0.0) || !std::isfinite(o.wall_damping_Nms[i]))
      return "the wall damping must be finite and not negative";
    if (!(o.wall_lower_rad[i] < o.wall_upper_rad[i]) || std::isnan(o.wall_lower_rad[i]) ||
        std::isnan(o.wall_upper_rad[i]))
      return "the lower wall must be below the upper wall";
  }
  if (joint != nullptr) *joint = -1;
  return "";
}

void teach_torque(const TeachTorqueOptions& o, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& dq,
                  const Eigen::Ref<const Eigen::VectorXd>& gravity,
                  Eigen::Ref<Eigen::VectorXd> tau) noexcept {
  const double w = o.wall_damping_depth_rad;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    double t = gravity[i] - o.damping_Nms[i] * dq[i];
    const double above = q[i] - o.wall_upper_rad[i];  // > 0: beyond the upper wall
    const double below = o.wall_lower_rad[i] - q[i];  // > 0: beyond the lower wall
    if (above > 0.0) {
      t -= o.wall_stiffness_Nm_rad[i] * above +
           o.wall_damping_Nms[i] * std::min(above / w, 1.0) * dq[i];
    } else if (below > 0.0) {
      t += o.wall_stiffness_Nm_rad[i] * below -
           o.wall_damping_Nms[i] * std::min(below / w, 1.0) * dq[i];
    }
    tau[i] = t;
  }
}

}  // namespace ctracc::control
