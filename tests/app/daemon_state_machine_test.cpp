// The daemon's state machine: every state (with each pending disable or exit it can carry)
// against every event, checked against a table written out here independently of the
// implementation; then the time-driven transitions, the torque each state asks for, and the
// bound on every stop.

#include "ctracc/app/daemon_state_machine.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "ctracc/telemetry/tick_record_layout.hpp"

namespace {

using ctracc::app::DaemonEvent;
using ctracc::app::DaemonState;
using ctracc::app::DaemonStateMachine;
using ctracc::app::DisableAction;
using ctracc::app::TorqueMode;
using E = DaemonEvent;
using S = DaemonState;

constexpr double kRamp = 2.0;
constexpr double kBrakeDelay = 0.25;

DaemonStateMachine::Options options(DisableAction action) {
  return {action, kRamp, kBrakeDelay};
}

// The starting points: every state, and those that can carry a pending disable ("d") or exit
// ("x"). `path` is a list of events from kDisabled at t = 0 that leads there.
struct Start {
  const char* name;
  std::vector<DaemonEvent> path;
  S state;
  char pending;  // '-', 'd' or 'x'
};

const std::vector<Start> kStarts = {
    {"disabled", {}, S::kDisabled, '-'},
    {"holding", {E::kEnable}, S::kHolding, '-'},
    {"moving", {E::kEnable, E::kMove}, S::kMoving, '-'},
    {"tracking", {E::kEnable, E::kTrack, E::kApproachDone}, S::kTracking, '-'},
    {"streaming", {E::kEnable, E::kStream}, S::kStreaming, '-'},
    {"teach", {E::kEnable, E::kTeach}, S::kTeach, '-'},
    {"stopping", {E::kEnable, E::kMove, E::kHold}, S::kStopping, '-'},
    {"stopping d", {E::kEnable, E::kMove, E::kDisable}, S::kStopping, 'd'},
    {"stopping x", {E::kEnable, E::kMove, E::kStop}, S::kStopping, 'x'},
    {"disabling d", {E::kEnable, E::kDisable}, S::kDisabling, 'd'},
    {"disabling x", {E::kEnable, E::kStop}, S::kDisabling, 'x'},
    {"faulted", {E::kFault}, S::kFaulted, '-'},
    {"faulted x", {E::kFault, E::kStop}, S::kFaulted, 'x'},
    {"stopped", {E::kStopNow}, S::kStopped, '-'},
};

const std::array<DaemonEvent, 16> kEvents = {
    E::kEnable,         E::kMove,   E::kTrack,    E::kHold,    E::kArrived, E::kApproachDone,
    E::kTrajectoryDone, E::kAtRest, E::kPowerOff, E::kDisable, E::kStop,    E::kStopNow,
    E::kFault,          E::kReset,  E::kStream,   E::kTeach};

// Each entry: state letter, pending, accepted ('+' or '.').
// States: D disabled, H holding, M moving, T tracking, S stopping, G disabling, F faulted,
// X stopped, R streaming, L teach (lead-through). E.g. "S d +" = stopping with a disable
// pending, accepted.
// Columns: enable, move, track, hold, arrived, approach done, trajectory done, at rest,
//          power off, disable, stop, stop now, fault, reset, stream, teach.
const std::vector<std::array<const char*, 16>> kTable = {
    // disabled
    {"H-+", "D-.", "D-.", "D-.", "D-.", "D-.", "D-.", "D-.", "D-.", "D-.", "X-+", "X-+", "F-+",
     "D-.", "D-.", "D-."},
    // holding
    {"H-.", "M-+", "M-+", "H-+", "H-.", "H-.", "H-.", "H-.", "H-.", "Gd+", "Gx+", "X-+", "F-+",
     "H-.", "R-+", "L-+"},
    // moving
    {"M-.", "M-+", "M-.", "S-+", "H-+", "T-+", "M-.", "M-.", "M-.", "Sd+", "Sx+", "X-+", "F-+",
     "M-.", "M-.", "M-."},
    // tracking
    {"T-.", "M-+", "T-.", "S-+", "T-.", "T-.", "H-+", "T-.", "T-.", "Sd+", "Sx+", "X-+", "F-+",
     "T-.", "T-.", "T-."},
    // streaming: as moving and tracking, and a stream only starts from holding
    {"R-.", "M-+", "R-.", "S-+", "R-.", "R-.", "R-.", "R-.", "R-.", "Sd+", "Sx+", "X-+", "F-+",
     "R-.", "R-.", "R-."},
    // teach: a hold, a disable or a stop decelerate from the measured state; a move starts there
    {"L-.", "M-+", "L-.", "S-+", "L-.", "L-.", "L-.", "L-.", "L-.", "Sd+", "Sx+", "X-+", "F-+",
     "L-.", "L-.", "L-."},
    // stopping
    {"S-.", "M-+", "S-.", "S-+", "S-.", "S-.", "S-.", "H-+", "S-.", "Sd+", "Sx+", "X-+", "F-+",
     "S-.", "S-.", "S-."},
    // stopping with a disable pending: a move or a hold would cancel the disable: refused
    {"Sd.", "Sd.", "Sd.", "Sd.", "Sd.", "Sd.", "Sd.", "Gd+", "Sd.", "Sd.", "Sx+", "X-+", "F-+",
     "Sd.", "Sd.", "Sd."},
    // stopping with an exit pending
    {"Sx.", "Sx.", "Sx.", "Sx.", "Sx.", "Sx.", "Sx.", "Gx+", "Sx.", "Sx.", "Sx.", "X-+", "Fx+",
     "Sx.", "Sx.", "Sx."},
    // disabling for a disable
    {"Gd.", "Gd.", "Gd.", "Gd.", "Gd.", "Gd.", "Gd.", "Gd.", "D-+", "Gd.", "Gx+", "X-+", "F-+",
     "Gd.", "Gd.", "Gd."},
    // disabling for an exit
    {"Gx.", "Gx.", "Gx.", "Gx.", "Gx.", "Gx.", "Gx.", "Gx.", "X-+", "Gx.", "Gx.", "X-+", "Fx+",
     "Gx.", "Gx.", "Gx."},
    // faulted
    {"F-.", "F-.", "F-.", "F-.", "F-.", "F-.", "F-.", "F-.", "F-.", "F-.", "Fx+", "X-+", "F-.",
     "D-+", "F-.", "F-."},
    // faulted with an exit pending: a reset does not cancel a stop
    {"Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "Fx.", "X-+", "Fx.",
     "Fx.", "Fx.", "Fx."},
    // stopped: terminal
    {"X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.", "X-.",
     "X-.", "X-.", "X-."},
};

S state_of(char c) {
  switch (c) {
    case 'D':
      return S::kDisabled;
    case 'H':
      return S::kHolding;
    case 'M':
      return S::kMoving;
    case 'T':
      return S::kTracking;
    case 'S':
      return S::kStopping;
    case 'G':
      return S::kDisabling;
    case 'F':
      return S::kFaulted;
    case 'R':
      return S::kStreaming;
    case 'L':
      return S::kTeach;
    default:
      return S::kStopped;
  }
}

char pending_of(const DaemonStateMachine& m) {
  return m.exit_pending() ? 'x' : m.disable_pending() ? 'd' : '-';
}

DaemonStateMachine reach(const Start& start) {
  // A long ramp and brake delay: nothing time-driven happens at the times used below.
  DaemonStateMachine m({DisableAction::kRamp, 100.0, 100.0});
  for (DaemonEvent e : start.path) EXPECT_TRUE(m.on(e, 0.0)) << start.name;
  EXPECT_EQ(m.state(), start.state) << start.name;
  EXPECT_EQ(pending_of(m), start.pending) << start.name;
  return m;
}

// The telemetry's state column writes a DaemonState by its number and reads it by these words:
// the two lists must be the same, in the same order.
TEST(DaemonStateMachine, TheTelemetryStateWordsAreTheStatesNames) {
  ASSERT_EQ(static_cast<std::size_t>(ctracc::app::kDaemonStateCount),
            ctracc::telemetry::kRowStateNames.size());
  for (int i = 0; i < ctracc::app::kDaemonStateCount; ++i) {
    EXPECT_EQ(ctracc::app::to_string(static_cast<DaemonState>(i)),
              ctracc::telemetry::kRowStateNames[static_cast<std::size_t>(i)]);
  }
  EXPECT_EQ(ctracc::telemetry::kRowStateNames[ctracc::telemetry::kTrackingRowState],
            ctracc::app::to_string(DaemonState::kTracking));
}

TEST(DaemonStateMachine, EveryStateAgainstEveryEvent) {
  ASSERT_EQ(kStarts.size(), kTable.size());
  ASSERT_EQ(static_cast<int>(kEvents.size()), ctracc::app::kDaemonEventCount);
  for (std::size_t s = 0; s < kStarts.size(); ++s) {
    for (std::size_t e = 0; e < kEvents.size(); ++e) {
      DaemonStateMachine m = reach(kStarts[s]);
      const std::string want = kTable[s][e];
      const std::string where =
          std::string(kStarts[s].name) + " + " + ctracc::app::to_string(kEvents[e]);
      EXPECT_EQ(m.accepts(kEvents[e]), want[2] == '+') << where;
      EXPECT_EQ(m.on(kEvents[e], 0.5), want[2] == '+') << where;
      EXPECT_EQ(m.state(), state_of(want[0]))
          << where << " -> " << ctracc::app::to_string(m.state());
      EXPECT_EQ(pending_of(m), want[1]) << where;
    }
  }
}

TEST(DaemonStateMachine, TorqueOfEachState) {
  struct Case {
    S state;
    TorqueMode mode;
  };
  for (const Start& start : kStarts) {
    const DaemonStateMachine m = reach(start);
    TorqueMode want = TorqueMode::kZero;
    switch (start.state) {
      case S::kHolding:
      case S::kMoving:
      case S::kTracking:
      case S::kStreaming:
      case S::kStopping:
        want = TorqueMode::kControl;
        break;
      case S::kDisabling:
        want = TorqueMode::kRamp;  // reach() disables with a ramp
        break;
      case S::kFaulted:
        want = TorqueMode::kFaultReaction;
        break;
      case S::kTeach:
        want = TorqueMode::kTeach;
        break;
      default:
        break;
    }
    EXPECT_EQ(m.torque_mode(), want) << start.name;
  }
}

TEST(DaemonStateMachine, DisableWithARampRampsTheHoldingTorqueThenDisables) {
  DaemonStateMachine m(options(DisableAction::kRamp));
  m.on(E::kEnable, 0.0);
  ASSERT_TRUE(m.on(E::kDisable, 10.0));
  EXPECT_EQ(m.state(), S::kDisabling);
  EXPECT_EQ(m.torque_mode(), TorqueMode::kRamp);
  EXPECT_DOUBLE_EQ(m.torque_scale(10.5), 0.75);
  EXPECT_DOUBLE_EQ(m.torque_scale(11.0), 0.5);
  EXPECT_FALSE(m.brake_requested());
  m.advance(11.999);
  EXPECT_EQ(m.state(), S::kDisabling);
  m.advance(12.0);
  EXPECT_EQ(m.state(), S::kDisabled);  // a disable leaves the daemon running
  EXPECT_DOUBLE_EQ(m.torque_scale(12.0), 0.0);
}

TEST(DaemonStateMachine, DisableWithBrakesHoldsUntilTheBrakesHaveClosed) {
  DaemonStateMachine m(options(DisableAction::kBrake));
  m.on(E::kEnable, 0.0);
  m.on(E::kMove, 1.0);
  ASSERT_TRUE(m.on(E::kDisable, 2.0));
  EXPECT_EQ(m.state(), S::kStopping);  // first to rest ...
  EXPECT_FALSE(m.brake_requested());
  m.on(E::kAtRest, 3.0);
  EXPECT_EQ(m.state(), S::kDisabling);  // ... then the brakes
  EXPECT_TRUE(m.brake_requested());
  EXPECT_EQ(m.torque_mode(), TorqueMode::kControl);  // the law holds while they close
  EXPECT_DOUBLE_EQ(m.torque_scale(3.1), 1.0);
  m.advance(3.0 + kBrakeDelay - 1e-9);
  EXPECT_EQ(m.state(), S::kDisabling);
  m.advance(3.0 + kBrakeDelay);
  EXPECT_EQ(m.state(), S::kDisabled);
}

TEST(DaemonStateMachine, ZeroTorqueDisablesAtOnceOnceAtRest) {
  DaemonStateMachine m(options(DisableAction::kZeroTorque));
  m.on(E::kEnable, 0.0);
  m.on(E::kDisable, 1.0);
  EXPECT_EQ(m.state(), S::kDisabled);
}

TEST(DaemonStateMachine, AStopWhileMovingComesToRestThenLeavesPowerThenEnds) {
  DaemonStateMachine m(options(DisableAction::kRamp));
  m.on(E::kEnable, 0.0);
  m.on(E::kTrack, 0.0);
  m.on(E::kApproachDone, 1.0);
  ASSERT_TRUE(m.on(E::kStop, 5.0));
  EXPECT_EQ(m.state(), S::kStopping);
  EXPECT_TRUE(m.exit_pending());
  EXPECT_FALSE(m.on(E::kMove, 5.1));  // no new motion during a stop
  m.on(E::kAtRest, 6.0);
  EXPECT_EQ(m.state(), S::kDisabling);
  m.advance(8.0);
  EXPECT_EQ(m.state(), S::kStopped);
  EXPECT_TRUE(m.finished());
}

TEST(DaemonStateMachine, AFaultDuringTheStopEndsWithinOneMoreRamp) {
  // The defect this type removes: a fault latching mid-stop used to drop the pending exit, so
  // the daemon applied its fault reaction forever.
  DaemonStateMachine m(options(DisableAction::kRamp));
  m.on(E::kEnable, 0.0);
  m.on(E::kStop, 5.0);   // disabling: the ramp would end at 7
  m.on(E::kFault, 6.5);  // the tracking-error limit latches mid-ramp
  EXPECT_EQ(m.state(), S::kFaulted);
  EXPECT_TRUE(m.exit_pending());
  EXPECT_EQ(m.torque_mode(), TorqueMode::kFaultReaction);
  m.advance(8.49);
  EXPECT_EQ(m.state(), S::kFaulted);
  m.advance(8.5);  // one ramp length of the reaction
  EXPECT_EQ(m.state(), S::kStopped);
}

TEST(DaemonStateMachine, StopWhileFaultedLetsTheReactionRunOneRampThenEnds) {
  DaemonStateMachine m(options(DisableAction::kBrake));
  m.on(E::kFault, 1.0);
  m.advance(100.0);
  EXPECT_EQ(m.state(), S::kFaulted);  // no stop asked: faulted until reset
  m.on(E::kStop, 100.0);
  m.advance(101.9);
  EXPECT_EQ(m.state(), S::kFaulted);
  m.advance(102.0);
  EXPECT_EQ(m.state(), S::kStopped);
}

TEST(DaemonStateMachine, ResetLeadsToDisabledAndAFaultAgainLatches) {
  DaemonStateMachine m(options(DisableAction::kBrake));
  m.on(E::kEnable, 0.0);
  m.on(E::kFault, 1.0);
  EXPECT_FALSE(m.on(E::kEnable, 2.0));  // no power from faulted
  EXPECT_TRUE(m.on(E::kReset, 3.0));
  EXPECT_EQ(m.state(), S::kDisabled);
  EXPECT_TRUE(m.on(E::kFault, 3.001));
  EXPECT_EQ(m.state(), S::kFaulted);
}

TEST(DaemonStateMachine, TeachBlendsItsTorqueInAndAStopLeavesIt) {
  DaemonStateMachine::Options o = options(DisableAction::kBrake);
  o.teach_blend_s = 0.4;
  DaemonStateMachine m(o);
  EXPECT_FALSE(m.on(E::kTeach, 0.0));  // not from disabled: no power
  m.on(E::kEnable, 0.0);
  EXPECT_DOUBLE_EQ(m.teach_weight(1.0), 0.0);
  ASSERT_TRUE(m.on(E::kTeach, 1.0));
  EXPECT_EQ(m.torque_mode(), TorqueMode::kTeach);
  EXPECT_DOUBLE_EQ(m.teach_weight(1.0), 0.0);  // the law's torque at first ...
  EXPECT_DOUBLE_EQ(m.teach_weight(1.1), 0.25);
  EXPECT_DOUBLE_EQ(m.teach_weight(1.3), 0.75);
  EXPECT_DOUBLE_EQ(m.teach_weight(1.4), 1.0);  // ... the teach torque alone after 0.4 s
  EXPECT_DOUBLE_EQ(m.teach_weight(9.0), 1.0);
  EXPECT_DOUBLE_EQ(m.torque_scale(1.2), 1.0);  // the law runs while it has a share
  ASSERT_TRUE(m.on(E::kDisable, 10.0));
  EXPECT_EQ(m.state(), S::kStopping);  // to rest under the law first, then the brakes
  EXPECT_DOUBLE_EQ(m.teach_weight(10.0), 0.0);
  EXPECT_TRUE(m.disable_pending());
}

TEST(DaemonStateMachine, TeachWithoutABlendIsTheTeachTorqueAtOnce) {
  DaemonStateMachine::Options o = options(DisableAction::kBrake);
  o.teach_blend_s = 0.0;
  DaemonStateMachine m(o);
  m.on(E::kEnable, 0.0);
  m.on(E::kTeach, 2.0);
  EXPECT_DOUBLE_EQ(m.teach_weight(2.0), 1.0);
}

}  // namespace
