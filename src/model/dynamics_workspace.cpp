#include "ctracc/model/dynamics_workspace.hpp"

#include <Eigen/Geometry>

#include "spatial.hpp"

namespace ctracc::model {

DynamicsWorkspace::DynamicsWorkspace(const Chain& chain) {
  const std::size_t n = chain.dof();
  fixed_rotation.assign(n, Eigen::Matrix3d::Identity());
  fixed_translation.assign(n, Eigen::Vector3d::Zero());
  subspace_index.assign(n, 2);
  rotation.assign(n, Eigen::Matrix3d::Identity());
  translation.assign(n, Eigen::Vector3d::Zero());
  body_inertia.assign(n, Inertia{});
  velocity.assign(n, Vector6d::Zero());
  acceleration.assign(n, Vector6d::Zero());
  force.assign(n, Vector6d::Zero());
  composite_inertia.assign(n, Inertia{});
  pose_q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));

  // A_i turns the URDF joint frame into the internal one: A_i e_z = axis_i.
  Eigen::Matrix3d previous_alignment = Eigen::Matrix3d::Identity();  // the base frame is not turned
  for (std::size_t i = 0; i < n; ++i) {
    const Joint& joint = chain.joints[i];
    const Eigen::Matrix3d A =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), joint.axis).toRotationMatrix();
    fixed_rotation[i] = previous_alignment.transpose() * joint.placement.linear() * A;
    fixed_translation[i] = previous_alignment.transpose() * joint.placement.translation();
    subspace_index[i] = joint.type == JointType::kPrismatic ? 5 : 2;
    body_inertia[i] = spatial::body_inertia(joint.body.mass, A.transpose() * joint.body.com,
                                            A.transpose() * joint.body.inertia_com * A);
    previous_alignment = A;
  }
  const auto size = static_cast<Eigen::Index>(n);
  mass_matrix = Eigen::MatrixXd::Zero(size, size);
  rhs = Eigen::VectorXd::Zero(size);
}

}  // namespace ctracc::model
