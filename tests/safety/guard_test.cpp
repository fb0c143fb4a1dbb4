// The safety guard: saturation, each latched fault with its cause and joint, the reactions,
// reset, the frozen post-mortem ring, and no allocation in filter().

#include "ctracc/safety/guard.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "allocation_counter.hpp"

namespace {

using ctracc::safety::FaultCause;
using ctracc::safety::FaultReaction;
using ctracc::safety::Guard;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Rig {
  explicit Rig(ctracc::safety::GuardOptions o) : guard(2, std::move(o)) {
    state.q << 0.1, -0.2;
    state.dq << 0.5, -0.5;
    state.stamp_ns = {1'000'000, 1'000'000};
    qd = Eigen::Vector2d(0.1, -0.2);
    tau = Eigen::Vector2d(10.0, -5.0);
  }
  bool tick(std::int64_t now_ns = 1'000'000) {
    ctracc::safety::GuardInput in;
    in.state = &state;
    in.qd = &qd;
    in.tau = &tau;
    in.now_ns = now_ns;
    in.tick = tick_index++;
    in.time_s = 1e-3 * static_cast<double>(in.tick);
    in.overrun = overrun;
    in.bus_status = bus;
    in.controller_ok = controller_ok;
    if (with_postmortem_extras) {
      in.dqd = &dqd;
      in.rho = &rho;
      in.state_code = 3.0;
    }
    return guard.filter(in, out);
  }
  Guard guard;
  ctracc::common::JointState state{2};
  Eigen::VectorXd qd, tau, out = Eigen::VectorXd::Zero(2);
  Eigen::VectorXd dqd = Eigen::Vector2d(0.25, -0.75), rho = Eigen::Vector2d(0.125, 0.375);
  bool with_postmortem_extras = false;
  std::uint64_t tick_index = 0;
  bool overrun = false;
  bool controller_ok = true;
  ctracc::common::BusStatus bus = ctracc::common::BusStatus::kOk;
};

ctracc::safety::GuardOptions limits() {
  auto o = ctracc::safety::permissive_guard_options(2, 100.0);
  o.effort_limit_Nm << 50.0, 20.0;
  o.position_lower_rad << -1.0, -1.0;
  o.position_upper_rad << 1.0, 1.0;
  o.velocity_limit_rad_s << 2.0, 2.0;
  o.tracking_error_limit_rad << 0.3, 0.3;
  o.damping_Nms << 10.0, 4.0;
  o.postmortem_ticks = 8;
  return o;
}

TEST(Guard, PassesAndSaturatesTorque) {
  Rig r(limits());
  r.tau << 70.0, -30.0;
  EXPECT_TRUE(r.tick());
  EXPECT_EQ(r.out, Eigen::Vector2d(50.0, -20.0));
  EXPECT_EQ(r.guard.saturated_ticks(0), 1u);
  r.tau << 10.0, -5.0;
  EXPECT_TRUE(r.tick());
  EXPECT_EQ(r.out, Eigen::Vector2d(10.0, -5.0));
  EXPECT_FALSE(r.guard.faulted());
}

TEST(Guard, PositionLimitLatchesWithJointAndDamps) {
  Rig r(limits());
  r.state.q[1] = 1.2;
  r.qd[1] = 1.2;
  EXPECT_FALSE(r.tick());
  ASSERT_TRUE(r.guard.faulted());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kPositionLimit);
  EXPECT_EQ(r.guard.fault().joint, 1);
  EXPECT_DOUBLE_EQ(r.guard.fault().value, 1.2);
  EXPECT_DOUBLE_EQ(r.guard.fault().limit, 1.0);
  // Damping reaction τ = −d q̇, not the controller's command.
  EXPECT_EQ(r.out, Eigen::Vector2d(-10.0 * 0.5, -4.0 * -0.5));
  // Latched: back inside the limits, the reaction stays until reset.
  r.state.q[1] = 0.0;
  r.qd[1] = 0.0;
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.out, Eigen::Vector2d(-5.0, 2.0));
  r.guard.reset();
  EXPECT_TRUE(r.tick());
  EXPECT_EQ(r.out, Eigen::Vector2d(10.0, -5.0));
}

TEST(Guard, ZeroTorqueReaction) {
  auto o = limits();
  o.reaction = FaultReaction::kZeroTorque;
  Rig r(o);
  r.state.dq[0] = 3.0;
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kVelocityLimit);
  EXPECT_EQ(r.guard.fault().joint, 0);
  EXPECT_EQ(r.out, Eigen::Vector2d::Zero());
}

TEST(Guard, DampingReactionIsSaturatedToo) {
  Rig r(limits());
  r.guard.emergency_stop(0, 0.0);
  r.state.dq << 1.9, 1.9;  // −4 · 1.9 within 20; −10 · 1.9 within 50
  r.tick();
  EXPECT_EQ(r.out, Eigen::Vector2d(-19.0, -7.6));
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kEmergencyStop);
}

TEST(Guard, TrackingError) {
  Rig r(limits());
  r.qd[0] = 0.5;  // e = 0.4 > 0.3
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kTrackingError);
  EXPECT_NEAR(r.guard.fault().value, 0.4, 1e-15);
}

TEST(Guard, StaleFeedbackAfterTheConfiguredTicks) {
  auto o = limits();
  o.stale_feedback_ticks = 3;
  o.period_s = 1e-3;
  Rig r(o);
  EXPECT_TRUE(r.tick(1'000'000 + 3'000'000));  // exactly 3 periods old: still fresh
  EXPECT_FALSE(r.tick(1'000'000 + 3'000'001));
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kStaleFeedback);
  EXPECT_EQ(r.guard.fault().joint, 0);
}

TEST(Guard, FeedbackAgesCountFromTheStalenessOrigin) {
  // The daemon sets the origin at the loop's first deadline and on reset: feedback read at
  // start-up, long before, is not stale at the first tick, but it ages from there.
  auto o = limits();
  o.stale_feedback_ticks = 3;
  o.period_s = 1e-3;
  Rig r(o);
  r.guard.set_staleness_origin(50'000'000);
  EXPECT_TRUE(r.tick(50'000'000 + 3'000'000));
  EXPECT_FALSE(r.tick(50'000'000 + 3'000'001));
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kStaleFeedback);
  // A stamp newer than the origin counts from itself.
  Rig fresh(o);
  fresh.guard.set_staleness_origin(500'000);
  EXPECT_FALSE(fresh.tick(1'000'000 + 3'000'001));
}

TEST(Guard, NeverRefreshedFeedbackIsStale) {
  Rig r(limits());
  r.state.stamp_ns[1] = 0;
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kStaleFeedback);
  EXPECT_EQ(r.guard.fault().joint, 1);
}

TEST(Guard, NonFiniteTorqueOrState) {
  Rig r(limits());
  r.tau[1] = std::nan("");
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kNonFinite);
  EXPECT_EQ(r.guard.fault().joint, 1);
  EXPECT_TRUE(r.out.allFinite());
  Rig s(limits());
  s.state.dq[0] = kInf;
  EXPECT_FALSE(s.tick());
  EXPECT_EQ(s.guard.fault().cause, FaultCause::kNonFinite);
  EXPECT_TRUE(s.out.allFinite());  // damping skips the non-finite joint
}

TEST(Guard, DriveFaultCarriesTheCode) {
  Rig r(limits());
  r.state.drive_fault[1] = 0x2310;  // CiA 301 EMCY: continuous over-current
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kDriveFault);
  EXPECT_EQ(r.guard.fault().joint, 1);
  EXPECT_EQ(r.guard.fault().code, 0x2310u);
}

TEST(Guard, OverrunAndBusErrorStreaks) {
  auto o = limits();
  o.overrun_streak_limit = 3;
  Rig r(o);
  r.overrun = true;
  EXPECT_TRUE(r.tick());
  EXPECT_TRUE(r.tick());
  r.overrun = false;  // a good tick breaks the streak
  EXPECT_TRUE(r.tick());
  r.overrun = true;
  EXPECT_TRUE(r.tick());
  EXPECT_TRUE(r.tick());
  EXPECT_FALSE(r.tick());
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kOverrunStreak);

  Rig b(limits());
  b.bus = ctracc::common::BusStatus::kBusError;
  EXPECT_TRUE(b.tick());
  EXPECT_TRUE(b.tick());
  EXPECT_FALSE(b.tick());
  EXPECT_EQ(b.guard.fault().cause, FaultCause::kBusError);
}

TEST(Guard, FirstFaultWinsLaterOnesAreCounted) {
  Rig r(limits());
  r.state.q[0] = 2.0;
  r.tick();
  r.state.q[0] = 0.1;
  r.state.dq[1] = 5.0;
  r.tick();
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kPositionLimit);
  EXPECT_EQ(r.guard.fault_count(FaultCause::kPositionLimit), 1u);
  EXPECT_EQ(r.guard.fault_count(FaultCause::kVelocityLimit), 1u);
}

TEST(Guard, PostmortemIsFrozenAtTheFaultOldestFirst) {
  Rig r(limits());  // 8-tick ring
  for (int k = 0; k < 20; ++k) {
    r.state.q[0] = 0.01 * k;
    r.qd[0] = 0.01 * k;
    r.tick();
  }
  r.state.q[0] = 1.5;
  r.qd[0] = 1.5;
  r.tick();                              // tick 20 latches
  for (int k = 0; k < 5; ++k) r.tick();  // later ticks do not overwrite the snapshot
  ASSERT_EQ(r.guard.postmortem_size(), 8u);
  EXPECT_EQ(r.guard.postmortem_fault().tick, 20u);
  for (std::size_t i = 0; i < 8; ++i) {
    const auto rec = r.guard.postmortem_record(i);
    ASSERT_EQ(rec.size(), 2 + 7 * 2u);
    EXPECT_NEAR(rec[0], 1e-3 * static_cast<double>(13 + i), 1e-12);  // ticks 13 … 20
  }
  // The telemetry log's columns, then τ requested: t, (qd q dqd dq tau rho) × 2, state, tau_req
  // × 2.
  const auto last = r.guard.postmortem_record(7);
  EXPECT_DOUBLE_EQ(last[1], 1.5);           // qd1
  EXPECT_DOUBLE_EQ(last[2], 1.5);           // q1 at the fault
  EXPECT_DOUBLE_EQ(last[3], 0.0);           // dqd1: none given
  EXPECT_DOUBLE_EQ(last[4], 0.5);           // dq1
  EXPECT_DOUBLE_EQ(last[5], -10.0 * 0.5);   // τ1 applied: the damping reaction
  EXPECT_DOUBLE_EQ(last[6], 0.0);           // ρ1: none given
  EXPECT_DOUBLE_EQ(last[7], -0.2);          // qd2
  EXPECT_DOUBLE_EQ(last[10], -0.5);         // dq2
  EXPECT_DOUBLE_EQ(last[11], -4.0 * -0.5);  // τ2 applied
  EXPECT_DOUBLE_EQ(last[13], 0.0);          // state code: none given
  EXPECT_DOUBLE_EQ(last[14], 10.0);         // τ1 requested
  EXPECT_DOUBLE_EQ(last[15], -5.0);         // τ2 requested
}

TEST(Guard, PostmortemRecordsTheReferenceVelocityRhoAndTheOwnersState) {
  Rig r(limits());
  r.with_postmortem_extras = true;
  r.tick();
  r.guard.emergency_stop(1, 1e-3);
  ASSERT_EQ(r.guard.postmortem_size(), 1u);
  const auto rec = r.guard.postmortem_record(0);
  EXPECT_DOUBLE_EQ(rec[3], 0.25);    // dqd1
  EXPECT_DOUBLE_EQ(rec[6], 0.125);   // ρ1
  EXPECT_DOUBLE_EQ(rec[9], -0.75);   // dqd2
  EXPECT_DOUBLE_EQ(rec[12], 0.375);  // ρ2
  EXPECT_DOUBLE_EQ(rec[13], 3.0);    // the state code as given
  EXPECT_DOUBLE_EQ(rec[5], 10.0);    // τ1 applied (within the limits) …
  EXPECT_DOUBLE_EQ(rec[14], 10.0);   // … as requested
}

// kFaultCauseCount sizes the per-cause counters: every cause below it has its own name, and the
// counter of the last one (the estop) is counted.
TEST(Guard, EveryFaultCauseHasANameAndACounter) {
  for (std::size_t c = 1; c < ctracc::safety::kFaultCauseCount; ++c) {
    EXPECT_STRNE(ctracc::safety::to_string(static_cast<FaultCause>(c)), "unknown") << c;
  }
  Rig r(limits());
  r.tick();
  r.guard.emergency_stop(1, 1e-3);
  EXPECT_EQ(r.guard.fault_count(FaultCause::kEmergencyStop), 1u);
}

TEST(Guard, FilterAllocatesNothing) {
  Rig r(limits());
  ctracc::test::NoAllocationScope scope;
  for (int k = 0; k < 100; ++k) r.tick();
  r.state.q[0] = 3.0;
  r.tick();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Guard, RefusesBadOptions) {
  auto o = limits();
  o.effort_limit_Nm[1] = 0.0;
  EXPECT_THROW(Guard(2, o), ctracc::safety::SafetyOptionsError);
  o = limits();
  o.position_lower_rad[0] = 2.0;
  EXPECT_THROW(Guard(2, o), ctracc::safety::SafetyOptionsError);
  EXPECT_THROW(Guard(3, limits()), ctracc::safety::SafetyOptionsError);
}

TEST(Guard, NewLimitsKeepTheLatchTheStalenessOriginAndTheStreaks) {
  auto o = limits();
  o.stale_feedback_ticks = 5;  // 5 ms at the default 1 ms period
  o.overrun_streak_limit = 4;
  Rig r(o);
  r.guard.set_staleness_origin(2'000'000);
  // Three overruns of a streak of four, then new limits (a reload): the streak goes on.
  r.overrun = true;
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(r.tick(2'000'000));
  auto looser = limits();
  looser.stale_feedback_ticks = 5;
  looser.overrun_streak_limit = 4;
  looser.velocity_limit_rad_s << 5.0, 5.0;
  const ctracc::safety::GuardLimits next(2, looser);
  ASSERT_TRUE(r.guard.set_limits(next));
  EXPECT_EQ(&r.guard.limits(), &next);
  EXPECT_FALSE(r.tick(2'000'000));  // the fourth overrun in a row latches
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kOverrunStreak);
  EXPECT_DOUBLE_EQ(r.guard.fault().value, 4.0);

  // The latch survives another swap: the reaction goes on, the post-mortem stays.
  const auto frozen = r.guard.postmortem_size();
  const ctracc::safety::GuardLimits again(2, limits());
  ASSERT_TRUE(r.guard.set_limits(again));
  EXPECT_FALSE(r.tick(2'000'000));
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kOverrunStreak);
  EXPECT_EQ(r.out, Eigen::Vector2d(-10.0 * 0.5, -4.0 * -0.5));  // damping of `again`
  EXPECT_EQ(r.guard.postmortem_size(), frozen);

  // The staleness origin survives a swap: stamps from 1 ms count from 2 ms, so at 7.5 ms the
  // feedback is 5.5 ms old: stale under both limit sets.
  r.guard.reset();
  r.overrun = false;
  ASSERT_TRUE(r.guard.set_limits(next));
  EXPECT_TRUE(r.tick(6'900'000));
  ASSERT_TRUE(r.guard.set_limits(again));
  EXPECT_FALSE(r.tick(7'500'000));
  EXPECT_EQ(r.guard.fault().cause, FaultCause::kStaleFeedback);
}

TEST(Guard, RefusesLimitsForAnotherNumberOfJoints) {
  Rig r(limits());
  const ctracc::safety::GuardLimits three(3, ctracc::safety::permissive_guard_options(3, 1.0));
  EXPECT_FALSE(r.guard.set_limits(three));
  r.tau << 70.0, -30.0;
  EXPECT_TRUE(r.tick());
  EXPECT_EQ(r.out, Eigen::Vector2d(50.0, -20.0));  // the old limits are still in force
}

TEST(Guard, LimitsRefuseNonPositiveVelocityAndTrackingLimits) {
  auto o = limits();
  o.velocity_limit_rad_s[0] = 0.0;
  EXPECT_THROW(ctracc::safety::GuardLimits(2, o), ctracc::safety::SafetyOptionsError);
  o = limits();
  o.tracking_error_limit_rad[1] = -1.0;
  EXPECT_THROW(ctracc::safety::GuardLimits(2, o), ctracc::safety::SafetyOptionsError);
  o = limits();
  o.damping_Nms[1] = kInf;
  EXPECT_THROW(ctracc::safety::GuardLimits(2, o), ctracc::safety::SafetyOptionsError);
}

}  // namespace
