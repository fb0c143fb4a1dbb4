// The stability check of the joint dampers (safety.damping_Nms, teach.damping_Nms): the fastest
// mode of D(0)⁻¹ diag(d) against the 2×2 closed form, the bound that halves where the drives
// apply a torque a tick later (hal.socketcan), and the default teach damping of a six-axis arm
// whose wrist is too light for 1 N·m·s/rad.

#include "damping_stability.hpp"

#include <gmock/gmock.h>

#include <cmath>
#include <iostream>

#include "config_test_support.hpp"
#include "ctracc/model/dynamics.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace ctracc::config::test {
namespace {

using detail::damping_stability_problem;
using detail::fastest_damping_mode;
using testing::HasSubstr;

const std::string kTeachFixture = kFixtures + "socketcan_cia402_teach.yaml";

// λ_max of D⁻¹ diag(d) for a 2×2 D: (tr + √(tr² − 4 det)) / 2.
double closed_form_lambda(const model::Chain& chain, const Eigen::Vector2d& d) {
  model::Dynamics dynamics(chain);
  Eigen::MatrixXd D(2, 2);
  dynamics.mass_matrix(Eigen::VectorXd::Zero(2), D);
  const Eigen::Matrix2d A = D.inverse() * d.asDiagonal();
  const double tr = A.trace(), det = A.determinant();
  return 0.5 * (tr + std::sqrt(tr * tr - 4.0 * det));
}

TEST(DampingStability, FastestModeIsTheClosedFormsEigenvalueTimesDt) {
  const model::Chain chain = model::load_urdf_file(kNominalUrdf, {});
  for (const Eigen::Vector2d& d : {Eigen::Vector2d(5, 7), Eigen::Vector2d(1, 1),
                                   Eigen::Vector2d(0, 3), Eigen::Vector2d(40, 0.5)}) {
    const double lambda = closed_form_lambda(chain, d);
    EXPECT_NEAR(fastest_damping_mode(chain, d, 250.0).a, lambda / 250.0, 1e-12 * lambda) << d;
    EXPECT_NEAR(fastest_damping_mode(chain, d, 1000.0).a, lambda / 1000.0, 1e-12 * lambda) << d;
  }
  // The outer joint's effective inertia with the inner one free, det D / D₁₁, is what limits
  // it, well below D₂₂: the mode is mostly joint 2 and faster than d₂ / D₂₂.
  model::Dynamics dynamics(chain);
  Eigen::MatrixXd D(2, 2);
  dynamics.mass_matrix(Eigen::VectorXd::Zero(2), D);
  const detail::DampingMode m = fastest_damping_mode(chain, Eigen::Vector2d(1, 10), 1000.0);
  EXPECT_EQ(m.joint, 1);
  EXPECT_GT(m.a, 1.5 * 10.0 / D(1, 1) / 1000.0);
}

TEST(DampingStability, TheBoundIsTwoWithTheSimHalAndOneOverTheBus) {
  const model::Chain chain = model::load_urdf_file(kNominalUrdf, {});
  // d scaled so that λ dt is 1.5: stable when the torque acts at once, not a tick later.
  const Eigen::Vector2d unit(1, 1);
  const Eigen::Vector2d d = unit * (1.5 * 250.0 / closed_form_lambda(chain, unit));
  EXPECT_EQ(damping_stability_problem(chain, d, 250.0, HalType::kSim, "it"), "");
  EXPECT_THAT(damping_stability_problem(chain, d, 250.0, HalType::kSocketCan, "it"),
              HasSubstr("would make it unstable at 250 Hz (its fastest mode, mostly this joint, "
                        "has λ dt = 1.5, λ the largest eigenvalue of D(0)⁻¹ diag(d) of the "
                        "nominal model; it must stay below 1 with hal.socketcan"));
  EXPECT_THAT(damping_stability_problem(chain, d * 1.4, 250.0, HalType::kSim, "it"),
              HasSubstr("has λ dt = 2.1,"));
  EXPECT_THAT(damping_stability_problem(chain, d * 1.4, 250.0, HalType::kSim, "it"),
              HasSubstr("every damping below 0.952 times these is stable"));
}

TEST(DampingStability, TeachAndSafetyDampingAreRefusedOverTheBusWhereTheSimAcceptsThem) {
  // The teach fixture (hal.socketcan, 250 Hz): its own dampers are stable, and well damped
  // over the drives' delay (real roots of z² − z + a for a ≤ 1/4).
  const Config teach = load_config_file(kTeachFixture);
  const double a = fastest_damping_mode(teach.nominal, teach.teach.torque.damping_Nms, 250.0).a;
  EXPECT_LE(a, 0.25);
  std::cout << "teach fixture's damping: λ dt = " << a << "\n";
  {
    // 20 N·m·s/rad on both joints: λ dt = 1.57 (the VM test's arm oscillated into a
    // velocity fault with it); accepted where the torque acts in its own tick.
    VariantFile bus(kTeachFixture, {{"damping_Nms: [5, 3]", "damping_Nms: [20, 20]"}});
    EXPECT_THAT(error_of(bus.path()),
                HasSubstr(": teach.damping_Nms: joint 2: 20 N m s/rad would make the teach "
                          "damping unstable at 250 Hz"));
    EXPECT_THAT(error_of(bus.path()), HasSubstr("has λ dt = 1.57,"));
    VariantFile sim(kTeachFixture, {{"damping_Nms: [5, 3]", "damping_Nms: [20, 20]"},
                                    {"  type: socketcan", "  type: sim"}});
    EXPECT_NO_THROW(load_config_file(sim.path())) << error_of(sim.path());
  }
  {
    VariantFile bus(kTeachFixture, {{"  damping_Nms: 5\n", "  damping_Nms: 15\n"}});
    EXPECT_THAT(error_of(bus.path()),
                HasSubstr(": safety.damping_Nms: joint 2: 15 N m s/rad would make the damping "
                          "reaction unstable at 250 Hz"));
    VariantFile sim(kTeachFixture, {{"  damping_Nms: 5\n", "  damping_Nms: 15\n"},
                                    {"  type: socketcan", "  type: sim"}});
    EXPECT_NO_THROW(load_config_file(sim.path())) << error_of(sim.path());
  }
}

TEST(DampingStability, TheDefaultTeachDampingOfASixAxisArmIsStable) {
  const std::string puma = kSourceDir + "/config/puma560.yaml";
  const Config c = load_config_file(puma);
  const Eigen::VectorXd& d = c.teach.torque.damping_Nms;
  ASSERT_EQ(d.size(), 6);
  // The heavy joints keep 1 N·m·s/rad; the wrist's last joint gets less.
  EXPECT_DOUBLE_EQ(d[0], 1.0);
  EXPECT_DOUBLE_EQ(d[1], 1.0);
  EXPECT_LT(d[5], 0.5);
  EXPECT_GT(d[5], 0.0);
  // At most half the stable bound of hal.sim (2).
  const detail::DampingMode m = fastest_damping_mode(c.nominal, d, c.loop.rate_hz);
  EXPECT_LE(m.a, 1.0 + 1e-12);
  EXPECT_GT(m.a, 0.1) << "not lowered further than it needs";
  // 1 N·m·s/rad on every joint is refused, naming the wrist.
  VariantFile all_one(puma, {{"\nsafety:", "\nteach:\n  damping_Nms: 1\nsafety:"}});
  EXPECT_THAT(error_of(all_one.path()),
              HasSubstr(": teach.damping_Nms: joint 6: 1 N m s/rad would make the teach "
                        "damping unstable at 1000 Hz"));
  std::cout << "default teach damping of the PUMA 560: " << d.transpose() << " (λ dt = " << m.a
            << ")\n";
}

}  // namespace
}  // namespace ctracc::config::test
