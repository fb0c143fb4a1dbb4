// The simulated plant: friction and disturbance laws, RK4 accuracy and order, rest at
// equilibrium, no allocation per step, bad options refused.

#include "ctracc/sim/plant.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace {

using ctracc::sim::Plant;
using ctracc::sim::PlantOptions;

ctracc::model::Chain paper_arm() {
  return ctracc::model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf");
}

PlantOptions frictionless(std::size_t n = 2) {
  PlantOptions o;
  o.friction.coulomb_Nm = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  o.friction.viscous_Nms = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  return o;
}

TEST(Friction, CoulombPlusViscous) {
  ctracc::sim::FrictionOptions f;
  f.coulomb_Nm = Eigen::Vector2d(80, 80);
  f.viscous_Nms = Eigen::Vector2d(10, 10);
  f.sign = ctracc::sim::SignModel::kHard;
  Eigen::VectorXd out(2);
  ctracc::sim::friction_torque(f, Eigen::Vector2d(0.5, -2.0), out);
  EXPECT_DOUBLE_EQ(out[0], 80 + 5);
  EXPECT_DOUBLE_EQ(out[1], -80 - 20);
  ctracc::sim::friction_torque(f, Eigen::Vector2d(0.0, 0.0), out);
  EXPECT_DOUBLE_EQ(out[0], 0.0);
  f.sign = ctracc::sim::SignModel::kSmooth;
  f.smooth_velocity_rad_s = 0.05;
  ctracc::sim::friction_torque(f, Eigen::Vector2d(0.05, -1.0), out);
  EXPECT_DOUBLE_EQ(out[0], 80 * std::tanh(1.0) + 0.5);
  EXPECT_NEAR(out[1], -90.0, 1e-12);  // tanh(−20) = −1 to double precision
}

TEST(Disturbance, PaperPayload) {
  const auto d = ctracc::sim::paper_payload_disturbance();
  Eigen::VectorXd out(2);
  for (double t : {0.0, 0.7, 2.0, 10.0}) {
    ctracc::sim::disturbance_torque(d, t, out);
    EXPECT_NEAR(out[0], 10 * std::sin(t), 1e-12);
    EXPECT_NEAR(out[1], 10 * std::cos(t), 1e-12);
  }
}

TEST(Plant, RestsAtEquilibriumWhenTorqueIsGravity) {
  Plant plant(paper_arm(), frictionless());
  ctracc::model::Dynamics model(paper_arm());
  const Eigen::Vector2d q0(0.4, -0.7);
  Eigen::VectorXd g(2);
  model.gravity(q0, g);
  plant.reset(q0, Eigen::Vector2d::Zero());
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(plant.step(g, 1e-3));
  EXPECT_LT((plant.q() - q0).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(plant.dq().cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(plant.time(), 1.0, 1e-9);
}

TEST(Plant, ConservesEnergyWithoutFrictionOrTorque) {
  // A swinging double pendulum: total energy ½ q̇ᵀ D q̇ + V(q) must stay constant.
  Plant plant(paper_arm(), frictionless());
  ctracc::model::Dynamics model(paper_arm());
  const auto energy = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
    Eigen::MatrixXd D(2, 2);
    model.mass_matrix(q, D);
    const double m1 = 6.83, m2 = 3.09, r1 = 0.287, r2 = 0.2005, g = 9.81;
    const double V = (m1 + m2) * g * r1 * std::sin(q[0]) + m2 * g * r2 * std::sin(q[0] + q[1]);
    return 0.5 * dq.dot(D * dq) + V;
  };
  plant.reset(Eigen::Vector2d(1.0, 0.5), Eigen::Vector2d(0.0, 2.0));
  const double e0 = energy(plant.q(), plant.dq());
  for (int k = 0; k < 5000; ++k) ASSERT_TRUE(plant.step(Eigen::Vector2d::Zero(), 1e-3));
  EXPECT_NEAR(energy(plant.q(), plant.dq()), e0, 1e-6 * std::abs(e0));
}

TEST(Plant, Rk4IsFourthOrderWithSmoothFriction) {
  PlantOptions options;
  options.friction.coulomb_Nm = Eigen::Vector2d(80, 80);
  options.friction.viscous_Nms = Eigen::Vector2d(10, 10);
  options.friction.smooth_velocity_rad_s = 0.5;
  options.disturbance = ctracc::sim::paper_payload_disturbance();
  const auto run = [&](int substeps) {
    PlantOptions o = options;
    o.substeps = substeps;
    Plant plant(paper_arm(), o);
    plant.reset(Eigen::Vector2d(0.2, 0.1), Eigen::Vector2d(1.0, -1.0));
    const Eigen::Vector2d tau(60.0, 20.0);
    for (int k = 0; k < 200; ++k) EXPECT_TRUE(plant.step(tau, 1e-3));
    return Eigen::VectorXd(plant.q());
  };
  // The smoothed friction is stiff: |∂q̈/∂q̇| ≈ (Fc / v_s + Fv) / λmin(D) ≈ 2800 1/s, so the
  // asymptotic regime needs h ≪ 1/2800 s; 4, 8 and 16 sub-steps of a 1 ms period are in it.
  const Eigen::VectorXd reference = run(256);
  const double e4 = (run(4) - reference).norm();
  const double e8 = (run(8) - reference).norm();
  const double e16 = (run(16) - reference).norm();
  // Halving the step divides the error by about 2⁴ = 16.
  EXPECT_GT(e4 / e8, 12.0) << e4 << " " << e8;
  EXPECT_GT(e8 / e16, 12.0) << e8 << " " << e16;
  EXPECT_LT(e16, 1e-9);
}

TEST(Plant, StepAllocatesNothing) {
  PlantOptions options;
  options.friction.coulomb_Nm = Eigen::Vector2d(80, 80);
  options.friction.viscous_Nms = Eigen::Vector2d(10, 10);
  options.disturbance = ctracc::sim::paper_payload_disturbance();
  options.encoder.position_noise_rad = 1e-4;
  Plant plant(paper_arm(), options);
  plant.reset(Eigen::Vector2d(0.5, -0.5), Eigen::Vector2d::Zero());
  Eigen::VectorXd tau = Eigen::Vector2d(10.0, 5.0), q(2), dq(2);
  ctracc::test::NoAllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    EXPECT_TRUE(plant.step(tau, 1e-3));
    plant.measure(q, dq);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Plant, NonFiniteTorqueLeavesTheStateUntouched) {
  Plant plant(paper_arm(), frictionless());
  plant.reset(Eigen::Vector2d(0.5, -0.5), Eigen::Vector2d(0.1, 0.2));
  EXPECT_FALSE(plant.step(Eigen::Vector2d(std::nan(""), 0.0), 1e-3));
  EXPECT_EQ(plant.q(), Eigen::Vector2d(0.5, -0.5));
  EXPECT_EQ(plant.dq(), Eigen::Vector2d(0.1, 0.2));
  EXPECT_EQ(plant.time(), 0.0);
}

TEST(Plant, EncoderQuantises) {
  PlantOptions options = frictionless();
  options.encoder.position_resolution_rad = 2 * M_PI / 4096;
  Plant plant(paper_arm(), options);
  plant.reset(Eigen::Vector2d(0.123456, -0.654321), Eigen::Vector2d(0.5, 0.25));
  Eigen::VectorXd q(2), dq(2);
  plant.measure(q, dq);
  for (int i = 0; i < 2; ++i) {
    const double counts = q[i] / options.encoder.position_resolution_rad;
    EXPECT_NEAR(counts, std::round(counts), 1e-9);
    EXPECT_LE(std::abs(q[i] - plant.q()[i]), 0.5 * options.encoder.position_resolution_rad + 1e-15);
  }
  EXPECT_EQ(dq, plant.dq());
}

TEST(Plant, RefusesInconsistentOptions) {
  PlantOptions bad = frictionless(3);
  EXPECT_THROW(Plant(paper_arm(), bad), ctracc::sim::PlantError);
  bad = frictionless();
  bad.friction.coulomb_Nm[1] = -1.0;
  EXPECT_THAT([&] { Plant plant(paper_arm(), bad); },
              ::testing::ThrowsMessage<ctracc::sim::PlantError>(::testing::StrEq(
                  "plant: friction.coulomb_Nm[1] = -1 must be finite and non-negative")));
  bad = frictionless();
  bad.substeps = 0;
  EXPECT_THROW(Plant(paper_arm(), bad), ctracc::sim::PlantError);
  bad = frictionless();
  bad.disturbance.terms.push_back({5, 1.0, 1.0, 0.0});
  EXPECT_THROW(Plant(paper_arm(), bad), ctracc::sim::PlantError);
}

}  // namespace
