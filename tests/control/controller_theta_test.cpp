// Θ of every rule base at once: read back exactly, carried over to a retuned controller, capped
// at the receiving controller's theta_max (and counted), and refused all or nothing.

#include "ctracc/control/controller_theta.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <vector>

#include "ctracc/control/controller_fingerprint.hpp"
#include "ctracc/control/errors.hpp"
#include "ctracc/control/rule_base_layout.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace ctracc::control {
namespace {

Ctracc make(const CtraccOptions& options) {
  return Ctracc(model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper_nominal.urdf"),
                options);
}

Eigen::VectorXd random_theta(std::size_t n, unsigned seed, double max) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, max);
  Eigen::VectorXd t(static_cast<Eigen::Index>(n));
  for (Eigen::Index l = 0; l < t.size(); ++l) t[l] = u(rng);
  return t;
}

TEST(ControllerTheta, OneVectorPerRuleBase) {
  CtraccOptions per_joint = paper_options(2);
  per_joint.rule_bases = per_joint_rule_bases(2);
  const Ctracc controller = make(per_joint);
  const std::vector<Eigen::VectorXd> theta = controller_theta(controller);
  ASSERT_EQ(theta.size(), 2u);
  for (std::size_t i = 0; i < theta.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(theta[i].size()), controller.rule_base(i).rule_count());
    EXPECT_EQ(theta[i].maxCoeff(), per_joint.theta_initial);
  }
  CtraccOptions computed_torque = paper_options(2);
  computed_torque.control_case = ControlCase::kComputedTorque;
  EXPECT_TRUE(controller_theta(make(computed_torque)).empty());
}

TEST(ControllerTheta, CarriesOverToAReloadedController) {
  const CtraccOptions options = paper_options(2);
  Ctracc running = make(options);
  const Eigen::VectorXd learned = random_theta(running.rule_base(0).rule_count(), 18, 50.0);
  running.set_theta(0, learned);
  CtraccOptions retuned = options;
  retuned.Kv *= 1.2;
  Ctracc next = make(retuned);
  ASSERT_EQ(controller_fingerprint(next), controller_fingerprint(running));
  EXPECT_EQ(set_controller_theta(next, controller_theta(running)), 0u);
  EXPECT_EQ(controller_theta(next)[0], learned);
}

TEST(ControllerTheta, ValuesAboveThetaMaxAreCappedAndCounted) {
  CtraccOptions options = paper_options(2);
  options.theta_max = 25.0;
  Ctracc controller = make(options);
  Eigen::VectorXd theta = random_theta(controller.rule_base(0).rule_count(), 19, 50.0);
  theta[0] = 25.0;  // at the cap: kept, not counted
  theta[1] = 25.5;
  std::size_t above = 0;
  for (Eigen::Index l = 0; l < theta.size(); ++l) above += theta[l] > 25.0 ? 1 : 0;
  ASSERT_GT(above, 1u);
  EXPECT_EQ(set_controller_theta(controller, {theta}), above);
  const Eigen::VectorXd applied = controller_theta(controller)[0];
  EXPECT_EQ(applied, Eigen::VectorXd(theta.cwiseMin(25.0)));
  EXPECT_EQ(applied[0], 25.0);
  EXPECT_EQ(applied[1], 25.0);
}

TEST(ControllerTheta, ARefusedThetaLeavesItAsItWas) {
  const CtraccOptions options = paper_options(2);
  Ctracc fresh = make(options);
  const std::size_t rules = fresh.rule_base(0).rule_count();
  const auto unchanged = [&] {
    return controller_theta(fresh)[0].maxCoeff() == options.theta_initial;
  };

  Eigen::VectorXd negative = random_theta(rules, 20, 50.0);
  negative[7] = -1.0;
  EXPECT_THROW(set_controller_theta(fresh, {negative}), ControlOptionsError);
  EXPECT_TRUE(unchanged());
  Eigen::VectorXd nan = random_theta(rules, 21, 50.0);
  nan[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(set_controller_theta(fresh, {nan}), ControlOptionsError);
  EXPECT_TRUE(unchanged());
  EXPECT_THROW(set_controller_theta(fresh, {}), ControlOptionsError);
  Eigen::VectorXd short_one = random_theta(rules, 22, 50.0);
  short_one.conservativeResize(10);
  EXPECT_THROW(set_controller_theta(fresh, {short_one}), ControlOptionsError);
  EXPECT_TRUE(unchanged());
  EXPECT_THAT([&] { set_controller_theta(fresh, {negative}); },
              testing::ThrowsMessage<ControlOptionsError>(
                  testing::StrEq("Theta of rule base 0, value 7 is -1")));
}

}  // namespace
}  // namespace ctracc::control
