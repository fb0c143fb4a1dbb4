#pragma once
// The plant behind the emulated drives (sim::PlantDrives) of the bus tests: n coaxial revolute
// joints, each body a uniform 1 kg with 0.5 kg·m² about every axis (bench/hal and the vcan test
// use other inertias), no gravity, no friction. Coaxial joints have a constant mass matrix, so
// there are no Coriolis terms: without torque every joint keeps its velocity exactly, and a joint
// at rest stays where it is.

#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "ctracc/model/chain.hpp"
#include "ctracc/sim/plant.hpp"

namespace ctracc::hal::test_support {

inline sim::Plant coaxial_plant(const Eigen::VectorXd& q0, const Eigen::VectorXd& dq0,
                                double inertia_kgm2 = 0.5) {
  model::Chain c;
  c.source = "coaxial test chain";
  c.base_link = "base";
  c.tip_link = "link" + std::to_string(q0.size());
  c.gravity.setZero();
  for (Eigen::Index k = 0; k < q0.size(); ++k) {
    model::Joint j;
    j.name = "joint" + std::to_string(k + 1);
    j.type = model::JointType::kContinuous;
    j.child_link = "link" + std::to_string(k + 1);
    j.body.mass = 1.0;
    j.body.inertia_com = Eigen::Matrix3d::Identity() * inertia_kgm2;
    c.joints.push_back(j);
  }
  sim::PlantOptions o;
  o.friction.coulomb_Nm = Eigen::VectorXd::Zero(q0.size());
  o.friction.viscous_Nms = Eigen::VectorXd::Zero(q0.size());
  o.substeps = 1;
  sim::Plant p(std::move(c), o);
  p.reset(q0, dq0);
  return p;
}

}  // namespace ctracc::hal::test_support
