#pragma once
// Preallocated scratch space for the recursive algorithms: constructing it allocates, using it
// never does (docs/ARCHITECTURE.md, "Real-time rules").

#include <Eigen/Core>
#include <Eigen/StdVector>
#include <vector>

#include "ctracc/model/chain.hpp"

namespace ctracc::model {

/// Per-joint intermediate quantities of CRBA and RNEA. Spatial vectors are [angular; linear]
/// and expressed in each joint's internal frame: the URDF joint frame turned so that the joint
/// axis is its z axis. Then S_i is a unit coordinate vector, Sᵀf one coefficient, and the joint
/// rotation a rotation about z (a few multiplications instead of a 3x3 product).
struct DynamicsWorkspace {
  explicit DynamicsWorkspace(const Chain& chain);

  using Vector6d = Eigen::Matrix<double, 6, 1>;
  /// Ten-parameter rigid-body inertia about a joint frame's origin (see src/model/spatial.hpp).
  struct Inertia {
    double mass = 0.0;
    Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();    ///< m c, kg·m
    Eigen::Matrix3d inertia_origin = Eigen::Matrix3d::Zero();  ///< about the origin, kg·m²
  };
  template <class T>
  using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;

  /// Constant part of joint i's pose in joint i−1's internal frame (placement and the two axis
  /// alignments); the joint variable acts after it, about (or along) z.
  AlignedVector<Eigen::Matrix3d> fixed_rotation;
  AlignedVector<Eigen::Vector3d> fixed_translation;
  /// Index of the non-zero entry of S_i: 2 (rotation about z) or 5 (translation along z).
  std::vector<int> subspace_index;
  // Pose of joint i's internal frame in joint i−1's at configuration `pose_q` (cached: D(q) and
  // h(q, q̇) at the same q compute the poses once).
  AlignedVector<Eigen::Matrix3d> rotation;
  AlignedVector<Eigen::Vector3d> translation;
  Eigen::VectorXd pose_q;
  bool poses_valid = false;
  AlignedVector<Inertia> body_inertia;  ///< I_i, constant, about the joint frame origin
  AlignedVector<Vector6d> velocity;
  AlignedVector<Vector6d> acceleration;
  AlignedVector<Vector6d> force;
  AlignedVector<Inertia> composite_inertia;  ///< I^c_i of CRBA
  Eigen::MatrixXd mass_matrix;               ///< forward-dynamics scratch: D(q), then its L
  Eigen::VectorXd rhs;                       ///< forward-dynamics scratch: τ − h, then q̈
};

}  // namespace ctracc::model
