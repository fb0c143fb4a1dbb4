// The daemon's state machine: every state (with and without a pending exit) against every
// event, checked against a table written out here independently of the implementation; then the
// time-driven transitions, the torque each state asks for, and the bound on every stop.

#include "ctracc/app/daemon_state_machine.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

namespace {

using ctracc::app::DaemonEvent;
using ctracc::app::DaemonState;
using ctracc::app::DaemonStateMachine;
using ctracc::app::TorqueMode;
using E = DaemonEvent;
using S = DaemonState;

constexpr double kRamp = 2.0;

// The starting points: every state, and the two that can carry a pending exit with it.
struct Start {
  const char* name;
  std::vector<DaemonEvent> path;  // events from kDisabled at t = 0 that lead there
  S state;
  bool exit_pending;
};

const std::array<Start, 8> kStarts = {{
    {"disabled", {}, S::kDisabled, false},
    {"approach", {E::kEnable}, S::kApproach, false},
    {"tracking", {E::kEnable, E::kApproachDone}, S::kTracking, false},
    {"stopping (disable)", {E::kEnable, E::kDisable}, S::kStopping, false},
    {"stopping (exit)", {E::kEnable, E::kStop}, S::kStopping, true},
    {"faulted", {E::kFault}, S::kFaulted, false},
    {"faulted (exit)", {E::kFault, E::kStop}, S::kFaulted, true},
    {"stopped", {E::kStopNow}, S::kStopped, false},
}};

constexpr std::array<DaemonEvent, 8> kEvents = {E::kEnable,  E::kApproachDone, E::kDurationDone,
                                                E::kDisable, E::kStop,         E::kStopNow,
                                                E::kFault,   E::kReset};

struct Expected {
  S state;
  bool exit_pending;
  bool accepted;
};

// kTable[start][event]: the state after the event, at a time inside any ramp.
// Columns: enable, approach done, duration done, disable, stop, stop now, fault, reset.
const Expected kTable[8][8] = {
    // disabled
    {{S::kApproach, false, true},
     {S::kDisabled, false, false},
     {S::kDisabled, false, false},
     {S::kDisabled, false, false},
     {S::kStopped, false, true},
     {S::kStopped, false, true},
     {S::kFaulted, false, true},
     {S::kDisabled, false, false}},
    // approach
    {{S::kApproach, false, false},
     {S::kTracking, false, true},
     {S::kApproach, false, false},
     {S::kStopping, false, true},
     {S::kStopping, true, true},
     {S::kStopped, false, true},
     {S::kFaulted, false, true},
     {S::kApproach, false, false}},
    // tracking
    {{S::kTracking, false, false},
     {S::kTracking, false, false},
     {S::kStopping, true, true},
     {S::kStopping, false, true},
     {S::kStopping, true, true},
     {S::kStopped, false, true},
     {S::kFaulted, false, true},
     {S::kTracking, false, false}},
    // stopping (disable)
    {{S::kStopping, false, false},
     {S::kStopping, false, false},
     {S::kStopping, false, false},
     {S::kStopping, false, false},
     {S::kStopping, true, true},
     {S::kStopped, false, true},
     {S::kFaulted, false, true},
     {S::kStopping, false, false}},
    // stopping (exit)
    {{S::kStopping, true, false},
     {S::kStopping, true, false},
     {S::kStopping, true, false},
     {S::kStopping, true, false},
     {S::kStopping, true, false},
     {S::kStopped, false, true},
     {S::kFaulted, true, true},
     {S::kStopping, true, false}},
    // faulted
    {{S::kFaulted, false, false},
     {S::kFaulted, false, false},
     {S::kFaulted, false, false},
     {S::kFaulted, false, false},
     {S::kFaulted, true, true},
     {S::kStopped, false, true},
     {S::kFaulted, false, false},
     {S::kDisabled, false, true}},
    // faulted (exit): a reset does not cancel a stop
    {{S::kFaulted, true, false},
     {S::kFaulted, true, false},
     {S::kFaulted, true, false},
     {S::kFaulted, true, false},
     {S::kFaulted, true, false},
     {S::kStopped, false, true},
     {S::kFaulted, true, false},
     {S::kFaulted, true, false}},
    // stopped: terminal
    {{S::kStopped, false, false},
     {S::kStopped, false, false},
     {S::kStopped, false, false},
     {S::kStopped, false, false},
     {S::kStopped, false, false},
     {S::kStopped, false, false},
     {S::kStopped, false, false},
     {S::kStopped, false, false}},
};

DaemonStateMachine reach(const Start& start) {
  DaemonStateMachine m({kRamp});
  for (DaemonEvent e : start.path) EXPECT_TRUE(m.on(e, 0.0)) << start.name;
  EXPECT_EQ(m.state(), start.state) << start.name;
  EXPECT_EQ(m.exit_pending(), start.exit_pending) << start.name;
  return m;
}

TEST(DaemonStateMachine, EveryStateAgainstEveryEvent) {
  for (std::size_t s = 0; s < kStarts.size(); ++s) {
    for (std::size_t e = 0; e < kEvents.size(); ++e) {
      DaemonStateMachine m = reach(kStarts[s]);
      const Expected& want = kTable[s][e];
      const std::string where =
          std::string(kStarts[s].name) + " + " + ctracc::app::to_string(kEvents[e]);
      EXPECT_EQ(m.accepts(kEvents[e]), want.accepted) << where;
      EXPECT_EQ(m.on(kEvents[e], 0.5), want.accepted) << where;
      EXPECT_EQ(m.state(), want.state) << where << " -> " << ctracc::app::to_string(m.state());
      EXPECT_EQ(m.exit_pending(), want.exit_pending) << where;
    }
  }
}

TEST(DaemonStateMachine, TorqueOfEachState) {
  const std::array<TorqueMode, 8> want = {
      TorqueMode::kZero, TorqueMode::kControl,       TorqueMode::kControl,       TorqueMode::kRamp,
      TorqueMode::kRamp, TorqueMode::kFaultReaction, TorqueMode::kFaultReaction, TorqueMode::kZero};
  const std::array<double, 8> scale = {0, 1, 1, 1, 1, 0, 0, 0};  // at the ramp's start
  for (std::size_t s = 0; s < kStarts.size(); ++s) {
    const DaemonStateMachine m = reach(kStarts[s]);
    EXPECT_EQ(m.torque_mode(), want[s]) << kStarts[s].name;
    EXPECT_DOUBLE_EQ(m.torque_scale(0.0), scale[s]) << kStarts[s].name;
  }
}

TEST(DaemonStateMachine, TheRampIsLinearAndEndsInDisabledOrStopped) {
  DaemonStateMachine m({kRamp});
  m.on(E::kEnable, 0.0);
  m.on(E::kApproachDone, 1.0);
  ASSERT_TRUE(m.on(E::kDisable, 10.0));
  EXPECT_DOUBLE_EQ(m.torque_scale(10.5), 0.75);
  EXPECT_DOUBLE_EQ(m.torque_scale(11.0), 0.5);
  m.advance(11.999);
  EXPECT_EQ(m.state(), S::kStopping);
  m.advance(12.0);
  EXPECT_EQ(m.state(), S::kDisabled);  // a disable leaves the daemon running
  EXPECT_DOUBLE_EQ(m.torque_scale(12.0), 0.0);

  // A stop during a disable's ramp keeps that ramp (it does not restart) and ends the loop.
  m.on(E::kEnable, 20.0);
  m.on(E::kDisable, 21.0);
  ASSERT_TRUE(m.on(E::kStop, 22.0));
  EXPECT_DOUBLE_EQ(m.torque_scale(22.0), 0.5);
  EXPECT_DOUBLE_EQ(m.exit_due_s(), 23.0);
  m.advance(23.0);
  EXPECT_EQ(m.state(), S::kStopped);
  EXPECT_TRUE(m.finished());
}

TEST(DaemonStateMachine, AFaultDuringTheStopRampEndsWithinTwoRamps) {
  // The defect this type removes: a fault latching mid-ramp used to drop the pending exit, so
  // the daemon applied its fault reaction forever.
  DaemonStateMachine m({kRamp});
  m.on(E::kEnable, 0.0);
  m.on(E::kApproachDone, 1.0);
  m.on(E::kStop, 5.0);   // the ramp would end at 7
  m.on(E::kFault, 6.5);  // the tracking-error limit latches mid-ramp
  EXPECT_EQ(m.state(), S::kFaulted);
  EXPECT_TRUE(m.exit_pending());
  EXPECT_EQ(m.torque_mode(), TorqueMode::kFaultReaction);
  EXPECT_DOUBLE_EQ(m.exit_due_s(), 8.5);  // the reaction runs for one ramp length
  m.advance(8.49);
  EXPECT_EQ(m.state(), S::kFaulted);
  m.advance(8.5);
  EXPECT_EQ(m.state(), S::kStopped);
  EXPECT_LE(8.5 - 5.0, 2 * kRamp);
}

TEST(DaemonStateMachine, StopWhileFaultedLetsTheReactionRunOneRampThenEnds) {
  DaemonStateMachine m({kRamp});
  m.on(E::kFault, 1.0);
  m.advance(100.0);
  EXPECT_EQ(m.state(), S::kFaulted);  // no stop asked: faulted until reset
  m.on(E::kStop, 100.0);
  m.advance(101.9);
  EXPECT_EQ(m.state(), S::kFaulted);
  m.advance(102.0);
  EXPECT_EQ(m.state(), S::kStopped);
}

TEST(DaemonStateMachine, ZeroRampStopsAtOnce) {
  DaemonStateMachine m({0.0});
  m.on(E::kEnable, 0.0);
  m.on(E::kStop, 1.0);
  EXPECT_EQ(m.state(), S::kStopped);
  DaemonStateMachine f({0.0});
  f.on(E::kFault, 0.0);
  f.on(E::kStop, 1.0);
  EXPECT_EQ(f.state(), S::kStopped);
  DaemonStateMachine d({0.0});
  d.on(E::kEnable, 0.0);
  d.on(E::kDisable, 1.0);
  EXPECT_EQ(d.state(), S::kDisabled);
  EXPECT_DOUBLE_EQ(d.torque_scale(1.0), 0.0);
}

TEST(DaemonStateMachine, ResetLeadsToDisabledAndAFaultAgainLatches) {
  DaemonStateMachine m({kRamp});
  m.on(E::kEnable, 0.0);
  m.on(E::kFault, 1.0);
  EXPECT_FALSE(m.on(E::kEnable, 2.0));  // no motion from faulted
  EXPECT_TRUE(m.on(E::kReset, 3.0));
  EXPECT_EQ(m.state(), S::kDisabled);
  EXPECT_TRUE(m.on(E::kFault, 3.001));
  EXPECT_EQ(m.state(), S::kFaulted);
}

}  // namespace
