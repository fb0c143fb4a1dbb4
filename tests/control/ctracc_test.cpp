#include "ctracc/control/ctracc.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "allocation_counter.hpp"
#include "ctracc/control/errors.hpp"
#include "ctracc/control/riccati.hpp"
#include "ctracc/model/dynamics.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace ctracc::control {
namespace {

using ::testing::HasSubstr;

std::string urdf(const std::string& name) {
  return std::string(CTRACC_SOURCE_DIR) + "/config/urdf/" + name;
}
model::Chain two_link() {
  return model::load_urdf_file(urdf("two_link_paper_nominal.urdf"));
}
model::Chain puma() {
  return model::load_urdf_file(urdf("puma560.urdf"));
}

struct State {
  Eigen::VectorXd q, dq, qd, dqd, ddqd;
};

State random_state(Eigen::Index n, std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto v = [&](double s) {
    Eigen::VectorXd x(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = s * u(rng);
    return x;
  };
  return {v(scale), v(scale), v(scale), v(scale), v(3.0 * scale)};
}

Eigen::MatrixXd random_spd(Eigen::Index n, std::mt19937& rng, double min_eigenvalue) {
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd G = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
  return G * G.transpose() + min_eigenvalue * Eigen::MatrixXd::Identity(n, n);
}

// τ0 of (2) from the model's D̂ and Ĥ, independently of the controller's one-pass RNEA.
Eigen::VectorXd computed_torque(model::Dynamics& model, const CtraccOptions& o, const State& s,
                                const Eigen::VectorXd& extra_acceleration) {
  const Eigen::Index n = s.q.size();
  Eigen::MatrixXd D(n, n);
  Eigen::VectorXd H(n);
  model.mass_matrix(s.q, D);
  model.nonlinear_effects(s.q, s.dq, H);
  const Eigen::VectorXd e = s.qd - s.q, de = s.dqd - s.dq;
  return D * (s.ddqd + o.Kv * de + o.Kp * e + extra_acceleration) + H;
}

// ξ of the paper's fuzzy inputs z = (q1, q̇1, q2, q̇2) with the default memberships (625 rules),
// from a basis of its own: the reference the two-link tests check ρ and Θ against.
Eigen::VectorXd paper_basis(const State& s) {
  Eigen::VectorXd z(4);
  z << s.q[0], s.dq[0], s.q[1], s.dq[1];
  FuzzyBasis basis({std::vector<MembershipOptions>(4)});
  basis.evaluate(z);
  Eigen::VectorXd xi(625);
  basis.basis(xi);
  return xi;
}

TEST(Ctracc, ControlCaseNames) {
  EXPECT_EQ(parse_control_case("ct"), ControlCase::kComputedTorque);
  EXPECT_EQ(parse_control_case("ct_af"), ControlCase::kAdaptiveFuzzy);
  EXPECT_EQ(parse_control_case("ctracc"), ControlCase::kCtracc);
  EXPECT_FALSE(parse_control_case("CTRACC").has_value());
  EXPECT_STREQ(to_string(ControlCase::kAdaptiveFuzzy), "ct_af");
  EXPECT_STREQ(to_string(Ctracc::Status::kInvalidInput), "invalid input");
}

TEST(Ctracc, Case1IsExactlyComputedTorque) {
  std::mt19937 rng(21);
  CtraccOptions o = paper_options(2);
  o.control_case = ControlCase::kComputedTorque;
  o.Kp = random_spd(2, rng, 50.0);  // full matrices, not only the paper's diagonal ones
  o.Kv = random_spd(2, rng, 10.0);
  o.Q.resize(0, 0);  // Case 1 needs no Riccati data
  Ctracc controller(two_link(), o);
  model::Dynamics model(two_link());
  EXPECT_EQ(controller.rule_base_count(), 0u);
  EXPECT_EQ(controller.riccati().P.size(), 0);
  Eigen::VectorXd tau(2);
  for (int trial = 0; trial < 200; ++trial) {
    const State s = random_state(2, rng, 2.0);
    ASSERT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau), Ctracc::Status::kOk);
    const Eigen::VectorXd expected = computed_torque(model, o, s, Eigen::VectorXd::Zero(2));
    EXPECT_LT((tau - expected).norm(), 1e-12 * (1.0 + expected.norm())) << "trial " << trial;
    EXPECT_EQ(controller.Phi_f(), Eigen::VectorXd::Zero(2));
    EXPECT_EQ(controller.Phi_h(), Eigen::VectorXd::Zero(2));
  }
}

// Φh = R⁻¹ Bᵀ P x written out with B = [0; I] and x = [e; ė], P from an independent solve of
// (12); Φf = ρ tanh(ρ Bᵀ P x / κ) with ρ = Θᵀ ξ from the rule base; τ = τ0 + D̂ (Φf + Φh).
TEST(Ctracc, TermsAndCompositionMatchTheirEquations) {
  std::mt19937 rng(22);
  CtraccOptions o = paper_options(2);
  o.R_inv << 21.0, 2.0, 2.0, 15.0;  // non-diagonal, R⁻¹ − ξ⁻¹ I > 0
  o.theta_initial = 3.0;
  Ctracc controller(two_link(), o);
  model::Dynamics model(two_link());
  const RiccatiSolution P_solution = solve_riccati(RiccatiProblem{o.Kp, o.Kv, o.Q, o.R_inv, o.xi});
  EXPECT_EQ(controller.riccati().P, P_solution.P);
  const Eigen::MatrixXd B = error_dynamics_B(2);
  ASSERT_EQ(controller.rule_base_count(), 1u);
  EXPECT_EQ(controller.rule_base(0).rule_count(), 625u);
  Eigen::VectorXd tau(2), theta(625);
  for (int trial = 0; trial < 100; ++trial) {
    const State s = random_state(2, rng, 0.8);
    controller.rule_base(0).theta(theta);  // Θ before this tick's adaptation
    ASSERT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau), Ctracc::Status::kOk);
    Eigen::VectorXd x(4);
    x << s.qd - s.q, s.dqd - s.dq;
    const Eigen::VectorXd s_expected = B.transpose() * P_solution.P * x;
    const Eigen::VectorXd Phi_h = o.R_inv * s_expected;
    EXPECT_LT((controller.s() - s_expected).norm(), 1e-13 * (1.0 + s_expected.norm()));
    EXPECT_LT((controller.Phi_h() - Phi_h).norm(), 1e-12 * (1.0 + Phi_h.norm()));
    // ρ from Θ and the basis of z = (q1, q̇1, q2, q̇2), the paper's inputs.
    const double rho = theta.dot(paper_basis(s));
    EXPECT_NEAR(controller.rho()[0], rho, 1e-12 * rho);
    EXPECT_EQ(controller.rho()[1], controller.rho()[0]);
    for (Eigen::Index i = 0; i < 2; ++i) {
      EXPECT_NEAR(controller.Phi_f()[i], rho * std::tanh(rho * s_expected[i] / o.kappa),
                  1e-12 * rho);
    }
    const Eigen::VectorXd expected = computed_torque(model, o, s, controller.Phi_f() + Phi_h);
    EXPECT_LT((tau - expected).norm(), 1e-11 * (1.0 + expected.norm()));
  }
}

TEST(Ctracc, Case2HasNoHinfTerm) {
  std::mt19937 rng(23);
  CtraccOptions o = paper_options(2);
  o.control_case = ControlCase::kAdaptiveFuzzy;
  o.theta_initial = 5.0;
  Ctracc controller(two_link(), o);
  model::Dynamics model(two_link());
  Eigen::VectorXd tau(2);
  const State s = random_state(2, rng);
  ASSERT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau), Ctracc::Status::kOk);
  EXPECT_EQ(controller.Phi_h(), Eigen::VectorXd::Zero(2));
  EXPECT_GT(controller.Phi_f().norm(), 0.0);
  const Eigen::VectorXd expected = computed_torque(model, o, s, controller.Phi_f());
  EXPECT_LT((tau - expected).norm(), 1e-11 * (1.0 + expected.norm()));
}

TEST(Ctracc, AdaptiveLawIsDrivenByTheNormOfBtPx) {
  CtraccOptions o = paper_options(2);
  Ctracc controller(two_link(), o);
  std::mt19937 rng(24);
  const State s = random_state(2, rng);
  Eigen::VectorXd tau(2), theta(625);
  const double dt = 1e-3;
  ASSERT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, dt, tau), Ctracc::Status::kOk);
  // From Θ = 0 one tick gives Θ = (1 − e^{−λ dt})/λ · L ξ ‖s‖.
  controller.rule_base(0).theta(theta);
  const Eigen::VectorXd xi = paper_basis(s);
  const Eigen::VectorXd expected =
      (-std::expm1(-o.lambda * dt) / o.lambda) * o.L * controller.s().norm() * xi;
  EXPECT_LT((theta - expected).cwiseAbs().maxCoeff(), 1e-15 + 1e-13 * expected.maxCoeff());
}

TEST(Ctracc, NonFiniteInputsDoNotPoisonTheta) {
  CtraccOptions o = paper_options(2);
  o.theta_initial = 1.0;
  Ctracc controller(two_link(), o);
  std::mt19937 rng(25);
  State s = random_state(2, rng);
  Eigen::VectorXd tau(2), before(625), after(625);
  ASSERT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau), Ctracc::Status::kOk);
  controller.rule_base(0).theta(before);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int which = 0; which < 5; ++which) {
    State bad = s;
    Eigen::VectorXd* fields[] = {&bad.q, &bad.dq, &bad.qd, &bad.dqd, &bad.ddqd};
    (*fields[which])[which % 2] = which % 2 == 0 ? nan : inf;
    EXPECT_EQ(controller.update(bad.q, bad.dq, bad.qd, bad.dqd, bad.ddqd, 1e-3, tau),
              Ctracc::Status::kInvalidInput);
    EXPECT_TRUE(tau.array().isNaN().all());
  }
  controller.rule_base(0).theta(after);
  EXPECT_EQ(after, before);
  EXPECT_EQ(controller.invalid_inputs(), 5u);
  // A bad dt: τ valid, Θ untouched (no decay either).
  for (double dt : {0.0, -1e-3, nan, inf}) {
    EXPECT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, dt, tau),
              Ctracc::Status::kInvalidTimeStep);
    EXPECT_TRUE(tau.allFinite());
  }
  controller.rule_base(0).theta(after);
  EXPECT_EQ(after, before);
  EXPECT_EQ(controller.skipped_adaptations(), 4u);
  // Wrong sizes are refused as well (never a crash).
  const Eigen::VectorXd three = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(controller.update(three, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau),
            Ctracc::Status::kInvalidInput);
  Eigen::VectorXd tau3(3);
  EXPECT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau3),
            Ctracc::Status::kInvalidInput);
  // Finite but absurd inputs: Θ stays finite and within the cap whatever τ does.
  State huge = s;
  huge.qd.setConstant(1e200);
  huge.dqd.setConstant(-1e200);
  controller.update(huge.q, huge.dq, huge.qd, huge.dqd, huge.ddqd, 1e-3, tau);
  controller.rule_base(0).theta(after);
  EXPECT_TRUE(after.allFinite());
  EXPECT_LE(after.maxCoeff(), o.theta_max);
  EXPECT_GE(after.minCoeff(), 0.0);
}

// Persistent excitation: large, never-vanishing tracking errors for 200 s. The σ-modification
// bounds every Θ_l by max(Θ_l(0), L sup‖s‖ / λ); the hard cap bounds it by theta_max.
TEST(Ctracc, ThetaStaysBoundedUnderPersistentExcitation) {
  for (double theta_max : {1e6, 1.5}) {  // uncapped, Θ settles near 3.2; capped
    CtraccOptions o = paper_options(2);
    o.lambda = 0.5;
    o.theta_max = theta_max;
    Ctracc controller(two_link(), o);
    Eigen::VectorXd q(2), dq(2), qd(2), dqd(2), ddqd(2), tau(2), theta(625);
    double sup_s = 0.0;
    const double dt = 1e-3;
    for (int k = 0; k < 200000; ++k) {
      const double t = k * dt;
      q << 0.8 * std::sin(0.7 * t), 0.6 * std::cos(1.3 * t);
      dq << 0.56 * std::cos(0.7 * t), -0.78 * std::sin(1.3 * t);
      qd << q[0] + 0.5 * std::sin(3.1 * t), q[1] - 0.4 * std::cos(2.3 * t);  // e never dies out
      dqd << dq[0] + 2.0 * std::cos(5.0 * t), dq[1] + 1.5;
      ddqd.setZero();
      ASSERT_EQ(controller.update(q, dq, qd, dqd, ddqd, dt, tau), Ctracc::Status::kOk);
      sup_s = std::max(sup_s, controller.s().norm());
    }
    controller.rule_base(0).theta(theta);
    EXPECT_TRUE(theta.allFinite());
    EXPECT_GE(theta.minCoeff(), 0.0);
    EXPECT_LE(theta.maxCoeff(), std::min(theta_max, o.L * sup_s / o.lambda));
    EXPECT_GT(theta.maxCoeff(), 0.0);
    if (theta_max < 2.0) {
      EXPECT_GT(controller.rule_base(0).cap_hits(), 0u);
      EXPECT_EQ(theta.maxCoeff(), theta_max);
    }
  }
}

TEST(Ctracc, UpdateAllocatesNothing) {
  for (ControlCase c :
       {ControlCase::kComputedTorque, ControlCase::kAdaptiveFuzzy, ControlCase::kCtracc}) {
    CtraccOptions o = paper_options(2);
    o.control_case = c;
    Ctracc controller(two_link(), o);
    std::mt19937 rng(26);
    const State s = random_state(2, rng);
    Eigen::VectorXd tau(2);
    State edge = s;
    edge.q.setConstant(1.0);  // truncated rule base
    const Eigen::VectorXd nan = Eigen::VectorXd::Constant(2, std::nan(""));
    test::NoAllocationScope scope;
    for (int k = 0; k < 50; ++k) {
      controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau);
      controller.update(edge.q, edge.dq, edge.qd, edge.dqd, edge.ddqd, 1e-3, tau);
      controller.update(nan, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau);
      controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 0.0, tau);
    }
    controller.reset_adaptation();
    EXPECT_EQ(scope.allocations(), 0u) << to_string(c);
  }
}

// The extension for n ≥ 3: one rule base per joint on (q_i, q̇_i), acting on component i of
// Bᵀ P x only.
TEST(Ctracc, SixJointsWithOneRuleBasePerJoint) {
  model::Chain chain = puma();
  ASSERT_EQ(chain.dof(), 6u);
  CtraccOptions o = paper_options(6);
  o.rule_bases = per_joint_rule_bases(6);
  o.theta_initial = 2.0;
  Ctracc controller(chain, o);
  ASSERT_EQ(controller.rule_base_count(), 6u);
  for (std::size_t b = 0; b < 6; ++b) {
    EXPECT_EQ(controller.rule_base(b).rule_count(), 25u);
    EXPECT_EQ(controller.rule_base_layout(b).joints, std::vector<std::size_t>{b});
  }
  std::mt19937 rng(27);
  model::Dynamics model(puma());
  Eigen::VectorXd tau(6), theta(25);
  std::vector<Eigen::VectorXd> theta_before(6, Eigen::VectorXd(25));
  const double dt = 2e-3;
  for (int trial = 0; trial < 30; ++trial) {
    const State s = random_state(6, rng, 0.9);
    for (std::size_t b = 0; b < 6; ++b) controller.rule_base(b).theta(theta_before[b]);
    ASSERT_EQ(controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, dt, tau), Ctracc::Status::kOk);
    const double decay = std::exp(-o.lambda * dt);
    const double gain = -std::expm1(-o.lambda * dt) / o.lambda;
    for (Eigen::Index i = 0; i < 6; ++i) {
      FuzzyBasis basis({std::vector<MembershipOptions>(2)});
      Eigen::Vector2d z(s.q[i], s.dq[i]);
      basis.evaluate(z);
      Eigen::VectorXd xi(25);
      basis.basis(xi);
      const double rho = theta_before[static_cast<std::size_t>(i)].dot(xi);
      EXPECT_NEAR(controller.rho()[i], rho, 1e-12 * rho);
      const double s_i = controller.s()[i];
      EXPECT_NEAR(controller.Phi_f()[i], rho * std::tanh(rho * s_i / o.kappa), 1e-12 * rho);
      // Θ_i driven by |s_i| alone.
      controller.rule_base(static_cast<std::size_t>(i)).theta(theta);
      const Eigen::VectorXd expected =
          decay * theta_before[static_cast<std::size_t>(i)] + gain * o.L * std::abs(s_i) * xi;
      EXPECT_LT((theta - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.maxCoeff());
    }
    const Eigen::VectorXd expected =
        computed_torque(model, o, s, controller.Phi_f() + controller.Phi_h());
    EXPECT_LT((tau - expected).norm(), 1e-10 * (1.0 + expected.norm()));
  }
  // And without allocating.
  const State s = random_state(6, rng);
  test::NoAllocationScope scope;
  for (int k = 0; k < 20; ++k) controller.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, dt, tau);
  EXPECT_EQ(scope.allocations(), 0u);
}

template <typename E, typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception of the expected type)";
}

TEST(Ctracc, RefusesInadmissibleOptions) {
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(6);
      Ctracc c(puma(), o);  // the paper's single rule base for six joints: 5^12 rules
    });
    EXPECT_THAT(what, HasSubstr("rule base 0"));
    EXPECT_THAT(what, HasSubstr("one rule base per joint"));
  }
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(3);
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("Kp is 3x3, expected 2x2"));
  }
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(2);
      o.Kv(1, 1) = -1.0;
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("Kv is not positive definite"));
  }
  {
    const std::string what = error_of<RiccatiError>([] {
      CtraccOptions o = paper_options(2);
      o.R_inv = 3.0 * Eigen::MatrixXd::Identity(2, 2);  // < 1/ξ = 3.33
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("R_inv - I/xi is not positive definite"));
  }
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(2);
      o.kappa = 0.0;
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("kappa = 0 is not positive"));
  }
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(2);
      o.rule_bases = per_joint_rule_bases(2);
      o.rule_bases[1].joints = {0};
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("already covered by rule base 0"));
  }
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(2);
      o.rule_bases = per_joint_rule_bases(3);
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("rule base 2: input q of joint 2, but the model has 2 joints"))
        << what;
  }
  {
    const std::string what = error_of<ControlOptionsError>([] {
      CtraccOptions o = paper_options(2);
      o.theta_initial = -1.0;
      Ctracc c(two_link(), o);
    });
    EXPECT_THAT(what, HasSubstr("theta_initial"));
  }
}

TEST(Ctracc, ThetaSaveAndRestore) {
  CtraccOptions o = paper_options(2);
  Ctracc a(two_link(), o), b(two_link(), o);
  std::mt19937 rng(28);
  Eigen::VectorXd tau_a(2), tau_b(2), theta(625);
  for (int k = 0; k < 100; ++k) {
    const State s = random_state(2, rng);
    a.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau_a);
  }
  a.rule_base(0).theta(theta);
  EXPECT_GT(theta.maxCoeff(), 0.0);
  b.set_theta(0, theta);
  const State s = random_state(2, rng);
  a.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau_a);
  b.update(s.q, s.dq, s.qd, s.dqd, s.ddqd, 1e-3, tau_b);
  EXPECT_LT((tau_a - tau_b).norm(), 1e-12 * tau_a.norm());
  EXPECT_THROW(b.set_theta(1, theta), ControlOptionsError);
  EXPECT_THROW(b.set_theta(0, Eigen::VectorXd::Zero(3)), ControlOptionsError);
  b.reset_adaptation();
  b.rule_base(0).theta(theta);
  EXPECT_EQ(theta, Eigen::VectorXd::Zero(625));
}

}  // namespace
}  // namespace ctracc::control

namespace {

// Θ carried over to a new controller of the same layout (a reload), capped at its theta_max.
TEST(CtraccAdoptAdaptation, TakesThetaOfTheSameLayout) {
  const auto chain =
      ctracc::model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper_nominal.urdf");
  auto options = ctracc::control::paper_options(2);
  options.theta_max = 50.0;
  ctracc::control::Ctracc old_controller(chain, options);
  Eigen::VectorXd theta = Eigen::VectorXd::LinSpaced(625, 0.0, 40.0);
  old_controller.set_theta(0, theta);
  options.theta_max = 30.0;
  options.Kp *= 2.0;
  ctracc::control::Ctracc next(chain, options);
  {
    ctracc::test::NoAllocationScope scope;
    EXPECT_TRUE(next.adopt_adaptation(old_controller));
    EXPECT_EQ(scope.allocations(), 0u);
  }
  Eigen::VectorXd adopted(625);
  next.rule_base(0).theta(adopted);
  EXPECT_EQ(adopted, theta.cwiseMin(30.0));

  auto ct = ctracc::control::paper_options(2);
  ct.control_case = ctracc::control::ControlCase::kComputedTorque;
  ctracc::control::Ctracc no_rules(chain, ct);
  EXPECT_FALSE(next.adopt_adaptation(no_rules));  // different layout: refused, unchanged
  next.rule_base(0).theta(adopted);
  EXPECT_EQ(adopted, theta.cwiseMin(30.0));
}

}  // namespace
