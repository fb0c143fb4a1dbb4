// The emulated drives of ctracc-plantd (sim::PlantDrives) against the host's SocketCanBus over
// the in-memory transport: the whole start-up, torque in -> motion out (against an independent
// integration of the plant), and every injected fault -> the host-side status and drive_fault
// (and the safety guard's latched fault), plus the host heartbeat watched by the drives.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/hal/can/error_frame.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/model/dynamics.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/safety/guard.hpp"
#include "plant_drives_rig.hpp"

namespace ctracc::test {
namespace {

namespace cia402 = hal::protocol::cia402;
namespace canopen = hal::protocol::canopen;
using hal::BusStatus;
using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;
// One count of a joint with 4096 counts per motor revolution behind gear 100, rad.
constexpr double kCountRad = 2 * kPi / (4096.0 * 100.0);

sim::DriveEmulatorSettings settings_with_rated(double r1 = 2.5, double r2 = 1.5) {
  sim::DriveEmulatorSettings s;
  s.rated_torque_Nm = {r1, r2};
  return s;
}

std::vector<hal::SocketCanJointOptions> two_cia402() {
  auto j2 = cia402_joint("elbow", 2);
  j2.units.direction = -1;
  j2.units.offset_rad = 0.25;
  return {cia402_joint("shoulder", 1), j2};
}

// Guard that checks only staleness and drive faults (effort limits wide).
safety::Guard staleness_guard(double period_s, int stale_ticks) {
  safety::GuardOptions g = safety::permissive_guard_options(2, 1000.0);
  g.period_s = period_s;
  g.stale_feedback_ticks = stale_ticks;
  return safety::Guard(2, g);
}

// Runs the guard on the rig's last reading (what ControlCycle does each tick).
bool guard_ok(safety::Guard& guard, const PlantRig& rig, BusStatus status, std::uint64_t tick) {
  static const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  safety::GuardInput in;
  in.state = &rig.state;
  in.bus_status = status;
  in.qd = &rig.state.q;  // no tracking error: only staleness and drive faults matter here
  in.tau = &tau;
  in.now_ns = rig_now();
  in.tick = tick;
  Eigen::VectorXd out(2);
  return guard.filter(in, out);
}

TEST(PlantDrivesBus, CiA402StartUpConfiguresAndEnablesTheEmulatedDrives) {
  // No gravity: the arm stays where it is however long the start-up takes.
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant({0.3, -0.2}, false));
  rig.start_and_freeze();
  for (std::size_t k = 0; k < 2; ++k) {
    const sim::Cia402DriveEmulator& d = *rig.drives->cia402(k);
    EXPECT_EQ(d.power_state(), cia402::State::kOperationEnabled) << k;
    EXPECT_EQ(d.nmt_state(), canopen::NmtState::kOperational) << k;
    EXPECT_EQ(d.mode_display(), cia402::kModeCyclicSynchronousTorque) << k;
    EXPECT_EQ(d.producer_heartbeat_ms(), 100) << k;        // 1017h from heartbeat_period_s
    EXPECT_EQ(d.consumer_heartbeat(1), 0x007F012Cu) << k;  // host node 127, 300 ms
    ASSERT_NE(d.tpdo(1), nullptr);
    EXPECT_EQ(cia402::describe(*d.tpdo(0)),
              cia402::describe(
                  cia402::make_pdo_map(cia402::PdoLayout::full().tpdos[0], true, d.node_id())));
  }
  // 6076h of the emulated drives, read by the host at start.
  EXPECT_DOUBLE_EQ(rig.bus->rated_torque_Nm(0), 2.5);
  EXPECT_DOUBLE_EQ(rig.bus->rated_torque_Nm(1), 1.5);
  EXPECT_TRUE(rig.drives->cyclic_started());  // the start-up SYNC
  // The identity of each drive, read at start (1008h/1009h/100Ah in segments, 1018h:01..04).
  const std::vector<std::string> lines = rig.bus->describe();
  ASSERT_EQ(lines.size(), 3u);  // one interface, two drives
  for (std::size_t k = 0; k < 2; ++k) {
    const std::string serial = "serial " + std::to_string(rig.drives->cia402(k)->node_id());
    EXPECT_THAT(lines[1 + k], HasSubstr("vendor 00000000h, product 402, revision 1, " + serial +
                                        "; 'ctracc-plantd CiA 402 drive', hardware 'emulated', "
                                        "software 'ctracc-plantd'"))
        << lines[1 + k];
  }

  // The first reading is the plant where it stands, in SI units through the drive units.
  EXPECT_EQ(rig.bus->read(rig.state), BusStatus::kOk);
  EXPECT_NEAR(rig.state.q[0], 0.3, kCountRad);
  EXPECT_NEAR(rig.state.q[1], -0.2, kCountRad);
  EXPECT_EQ(rig.state.drive_fault[0], 0u);
  EXPECT_EQ(rig.state.drive_fault[1], 0u);
}

TEST(PlantDrivesBus, DriveUnitsAreTheInverseOfTheHostScaling) {
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant({0, 0}));
  // Joint 1: 0.5 rad * 4096 * 100 / (2 pi) = 32595.0 counts; joint 2 reversed with offset 0.25:
  // -(0.5 - 0.25) * 409600 / (2 pi) = -16297.47 -> -16297.
  EXPECT_EQ(rig.drives->position_counts(0, 0.5), 32595);
  EXPECT_EQ(rig.drives->position_counts(1, 0.5), -16297);
  // 1 rad/s on joint 1 = 100 motor rad/s = 100 / (2 pi) rev/s * 4096 counts = 65189.86 -> 65190.
  EXPECT_EQ(rig.drives->velocity_units(0, 1.0), 65190);
  EXPECT_EQ(rig.drives->velocity_units(1, 1.0), -65190);
}

TEST(PlantDrivesBus, TorqueInMotionOutMatchesAnIndependentIntegration) {
  const Eigen::Vector2d q0(0.4, -0.3);
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant(q0, /*gravity=*/false));
  rig.start_and_freeze();
  // 10 N m = 40 per mille of 2.5 N m x gear 100; -4.5 N m on the reversed joint = +30 per mille
  // of 1.5 N m x 100: both exact, so the applied torque is known without rounding.
  Eigen::VectorXd tau(2);
  tau << 10.0, -4.5;
  ASSERT_EQ(rig.tick(tau), BusStatus::kOk);
  EXPECT_EQ(rig.drives->cia402(0)->applied_torque_per_mille(), 40);
  EXPECT_EQ(rig.drives->cia402(1)->applied_torque_per_mille(), 30);
  EXPECT_DOUBLE_EQ(rig.drives->torque_Nm()[0], 10.0);
  EXPECT_DOUBLE_EQ(rig.drives->torque_Nm()[1], -4.5);
  // Without gravity and friction nothing moved before this SYNC.
  EXPECT_NEAR((rig.drives->plant().q() - q0).norm(), 0.0, 1e-15);
  const double t_start = rig.drives->plant().time();

  // The host reads, one tick late, what the plant was at each SYNC.
  std::vector<Eigen::VectorXd> at_sync{rig.drives->plant().q()};
  for (int k = 0; k < 250; ++k) {
    ASSERT_EQ(rig.tick(tau), BusStatus::kOk) << k;
    EXPECT_NEAR(rig.state.q[0], at_sync.back()[0], kCountRad) << k;
    EXPECT_NEAR(rig.state.q[1], at_sync.back()[1], kCountRad) << k;
    EXPECT_NEAR(rig.state.tau[0], 10.0, 1e-12);
    EXPECT_NEAR(rig.state.tau[1], -4.5, 1e-12);
    at_sync.push_back(rig.drives->plant().q());
  }
  const double t_end = rig.drives->plant().time();
  EXPECT_NEAR(t_end - t_start, 250 * 0.004,
              1e-3);  // 100 ns per clock reading  // real time elapses a little too

  // Oracle: the same torque held on a fresh plant from t_start, in fine steps.
  sim::Plant oracle = paper_plant(q0, false);
  oracle.reset(q0, Eigen::VectorXd::Zero(2), t_start);
  const Eigen::Vector2d applied(10.0, -4.5);
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(oracle.step(applied, (t_end - t_start) / 2000));
  EXPECT_NEAR((rig.drives->plant().q() - oracle.q()).norm(), 0.0, 1e-9);
  EXPECT_NEAR((rig.drives->plant().dq() - oracle.dq()).norm(), 0.0,
              1e-7);                          // RK4 at 0.4 ms vs 50 us
  EXPECT_GT((oracle.q() - q0).norm(), 0.05);  // it did move
}

TEST(PlantDrivesBus, MitStartUpTorqueAndUnwrappedPosition) {
  std::vector<hal::SocketCanJointOptions> joints = {mit_joint("shoulder", 1),
                                                    mit_joint("elbow", 2)};
  joints[1].units.direction = -1;
  PlantRig rig(joints, {}, paper_plant({0.6, -0.1}, false));
  rig.start_and_freeze();
  EXPECT_TRUE(rig.drives->mit(0)->motor_mode());
  EXPECT_TRUE(rig.drives->mit(1)->motor_mode());
  // 0.6 rad x gear 20 = 12 rad: inside the reply range of +-12.5 rad.
  ASSERT_EQ(rig.bus->read(rig.state), BusStatus::kOk);
  EXPECT_NEAR(rig.state.q[0], 0.6, 25.0 / 65535 / 20);
  EXPECT_NEAR(rig.state.q[1], -0.1, 25.0 / 65535 / 20);

  // +10 N m on joint 1 (0.5 N m at the actuator) drives it beyond 12.5 actuator rad in 0.4 s:
  // the reply wraps, the host unwraps.
  Eigen::VectorXd tau(2);
  tau << 10.0, -4.0;
  std::vector<Eigen::VectorXd> history;
  for (int k = 0; k < 100; ++k) {
    rig.tick(tau);
    history.push_back(rig.drives->plant().q());
  }
  const double code = 36.0 / 4095;  // torque resolution at the actuator, N m
  EXPECT_NEAR(rig.drives->mit(0)->torque_Nm(), 0.5, code);
  EXPECT_NEAR(rig.drives->mit(1)->torque_Nm(), 0.2, code);  // reversed: -1 x -4 / 20
  EXPECT_NEAR(rig.drives->torque_Nm()[0], 10.0, 20 * code);
  EXPECT_NEAR(rig.drives->torque_Nm()[1], -4.0, 20 * code);
  EXPECT_GT(rig.drives->plant().q()[0], 0.7);  // past the wrap at 0.625 rad
  // An MIT reply answers the command of the same tick: the reading is the plant at that command.
  ASSERT_EQ(rig.tick(tau), BusStatus::kOk);
  EXPECT_NEAR(rig.state.q[0], history.back()[0], 25.0 / 65535 / 20 + 1e-5);
  EXPECT_NEAR(rig.state.q[1], history.back()[1], 25.0 / 65535 / 20 + 1e-5);
}

TEST(PlantDrivesBus, CustomPdoLayoutConfiguredOrStoredReachesTheHost) {
  // TPDO1 statusword + position, TPDO3 on COB-ID 3A5h with torque actual after a 2-byte gap
  // (dummy-mapped when configured); velocity derived by the host.
  cia402::PdoLayout layout;
  layout.rpdos = {{1, 0, {{cia402::Object::kControlword, 0}, {cia402::Object::kTargetTorque, 2}}}};
  layout.tpdos = {{1, 0, {{cia402::Object::kStatusword, 0}, {cia402::Object::kPositionActual, 2}}},
                  {3, 0x3A5, {{cia402::Object::kTorqueActual, 2}}}};
  for (const bool configure : {true, false}) {
    auto joints = two_cia402();
    for (auto& j : joints) {
      j.cia402.pdo = layout;
      j.cia402.configure_pdos = configure;  // false: the drive's stored mapping must match
    }
    joints[1].cia402.pdo.tpdos[1].cob_id = 0x3A6;
    PlantRig rig(joints, settings_with_rated(), paper_plant({0.3, 0.2}, false));
    rig.start_and_freeze();
    Eigen::VectorXd tau(2);
    tau << 10.0, -4.5;
    std::vector<double> q1;  // joint 1 at each SYNC
    for (int k = 0; k < 20; ++k) {
      ASSERT_EQ(rig.tick(tau), BusStatus::kOk) << configure << k;
      q1.push_back(rig.drives->plant().q()[0]);
    }
    EXPECT_NEAR(rig.state.tau[0], 10.0, 1e-12) << configure;
    EXPECT_NEAR(rig.state.tau[1], -4.5, 1e-12) << configure;
    // Derived by the host: the backward difference of the last two positions (each within one
    // count) over the 4 ms between their SYNCs.
    EXPECT_NEAR(rig.state.dq[0], (q1[18] - q1[17]) / 0.004, 2 * kCountRad / 0.004) << configure;
    ASSERT_NE(rig.drives->cia402(1)->tpdo(2), nullptr);
    EXPECT_EQ(cia402::describe(*rig.drives->cia402(1)->tpdo(2)),
              "TPDO3 0x3A6: torque_actual@2 (4 bytes)");
  }
}

TEST(PlantDrivesBus, InjectedDriveFaultIsTheHostsDriveFaultWithTheEmcyCode) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.fault_joint = 1;
  s.faults.fault_after_s = 0.2;
  s.faults.fault_code = 0x3210;  // DC link over-voltage
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  safety::Guard guard = staleness_guard(rig.period_s, 25);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  int ok_ticks = 0;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const BusStatus st = rig.tick(tau);
    if (st == BusStatus::kOk) {
      ++ok_ticks;
      EXPECT_TRUE(guard_ok(guard, rig, st, k));
    } else {
      EXPECT_EQ(st, BusStatus::kDriveFault);
      EXPECT_EQ(rig.state.drive_fault[1], 0x3210u);
      EXPECT_EQ(rig.state.drive_fault[0], 0u);
      guard_ok(guard, rig, st, k);
    }
  }
  EXPECT_NEAR(ok_ticks, 50, 3);  // 0.2 s at 250 Hz
  ASSERT_TRUE(guard.faulted());
  EXPECT_EQ(guard.fault().cause, safety::FaultCause::kDriveFault);
  EXPECT_EQ(guard.fault().joint, 1);
  EXPECT_EQ(guard.fault().code, 0x3210u);
  // The drive itself: Fault, power stage off, 603Fh holds the code.
  EXPECT_EQ(rig.drives->cia402(1)->power_state(), cia402::State::kFault);
  EXPECT_EQ(rig.drives->cia402(1)->error_code(), 0x3210);
  EXPECT_EQ(rig.drives->torque_Nm()[1], 0.0);
  EXPECT_EQ(rig.drives->cia402(0)->power_state(), cia402::State::kOperationEnabled);
}

// `ctraccctl reset` after a drive fault: the host resets the drive through the cyclic RPDO
// (fault reset, shutdown, switch on, enable operation), holds the torque at zero on the way and
// the fault report back, and the guard, reset at the same tick, stays clear.
TEST(PlantDrivesBus, FaultResetOnRequestBringsTheDriveBackThroughTheRpdo) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.fault_joint = 1;
  s.faults.fault_after_s = 0.1;
  s.faults.fault_code = 0x3210;
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  safety::Guard guard = staleness_guard(rig.period_s, 25);
  const Eigen::VectorXd tau = Eigen::Vector2d(1.0, 0.5);
  std::uint64_t k = 0;
  double torque_before = 0.0;  // the drive's torque for the same command before its fault
  for (; k < 50; ++k) {
    guard_ok(guard, rig, rig.tick(tau), k);
    if (k == 10) torque_before = rig.drives->torque_Nm()[1];
  }
  ASSERT_NE(torque_before, 0.0);
  ASSERT_TRUE(guard.faulted());
  ASSERT_EQ(rig.drives->cia402(1)->power_state(), cia402::State::kFault);
  EXPECT_EQ(rig.state.drive_fault[1], 0x3210u);

  // The daemon's reset: the bus first, then the guard.
  EXPECT_TRUE(rig.bus->request_fault_reset());
  guard.reset();
  int ticks_to_operation = -1;
  for (int t = 0; t < 50; ++t, ++k) {
    const BusStatus st = rig.tick(tau);
    EXPECT_TRUE(guard_ok(guard, rig, st, k)) << "tick " << t << ": " << hal::to_string(st);
    EXPECT_EQ(rig.state.drive_fault[1], 0u) << "tick " << t;
    if (ticks_to_operation < 0 &&
        rig.drives->cia402(1)->power_state() == cia402::State::kOperationEnabled) {
      ticks_to_operation = t;
    }
    if (ticks_to_operation < 0) {
      EXPECT_EQ(rig.drives->torque_Nm()[1], 0.0) << "torque before Operation Enabled";
    }
  }
  // Fault -> Switch on disabled -> Ready to switch on -> Switched on -> Operation enabled: a
  // tick per transition, plus the statusword's way back to the host.
  EXPECT_GE(ticks_to_operation, 3);
  EXPECT_LE(ticks_to_operation, 10);
  EXPECT_EQ(rig.drives->cia402(1)->error_code(), 0);
  EXPECT_EQ(rig.drives->cia402(0)->power_state(), cia402::State::kOperationEnabled);
  // Torque flows again, as before the fault.
  EXPECT_EQ(rig.drives->torque_Nm()[1], torque_before);
  EXPECT_FALSE(guard.faulted());
}

TEST(PlantDrivesBus, ADriveThatDoesNotComeBackReportsItsFaultAgain) {
  // The drive faults, then falls silent (it still applies commands, the host sees nothing):
  // the host cannot see it come back, so after the enable timeout it reports the fault again.
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.fault_joint = 0;
  s.faults.fault_after_s = 0.05;
  s.faults.fault_code = 0x2310;  // continuous over-current
  s.faults.silent_joint = 0;
  s.faults.silent_after_s = 0.1;
  std::vector<hal::SocketCanJointOptions> joints = two_cia402();
  joints[0].cia402.heartbeat_timeout_s = 5.0;  // heartbeat loss must not end the wait here
  hal::SocketCanBusOptions host;
  host.enable_timeout_s = 0.2;
  PlantRig rig(joints, s, paper_plant({0.1, 0.1}), host);
  rig.start_and_freeze();
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < 50; ++k) rig.tick(tau);
  ASSERT_EQ(rig.state.drive_fault[0], 0x2310u);
  EXPECT_TRUE(rig.bus->request_fault_reset());
  int held = 0;
  for (int k = 0; k < 100; ++k) {
    rig.tick(tau);
    if (rig.state.drive_fault[0] == 0) ++held;
  }
  // Held back for the 0.2 s enable timeout (50 ticks at 250 Hz), then reported again.
  EXPECT_NEAR(held, 50, 2);
  EXPECT_EQ(rig.state.drive_fault[0], 0x2310u);
  EXPECT_EQ(rig.state.drive_fault[1], 0u);
}

TEST(PlantDrivesBus, SilencedNodeGoesStaleThenItsHeartbeatIsLost) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.silent_joint = 1;
  s.faults.silent_after_s = 0.1;
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  safety::Guard guard = staleness_guard(rig.period_s, 10);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  std::int64_t frozen = 0;
  bool heartbeat_lost = false;
  for (std::uint64_t k = 0; k < 150; ++k) {  // 0.6 s
    const BusStatus st = rig.tick(tau);
    guard_ok(guard, rig, st, k);
    if (k >= 30) {
      EXPECT_NE(st, BusStatus::kOk) << k;
      if (frozen == 0) frozen = rig.state.stamp_ns[1];
      EXPECT_EQ(rig.state.stamp_ns[1], frozen) << "joint 2 refreshed at tick " << k;
    }
    if (rig.state.drive_fault[1] == hal::kDriveFaultHeartbeatLost) heartbeat_lost = true;
    EXPECT_EQ(rig.state.drive_fault[0], 0u);
  }
  EXPECT_TRUE(heartbeat_lost);  // 2.5 x 100 ms after the last heartbeat
  ASSERT_TRUE(guard.faulted());
  EXPECT_EQ(guard.fault().cause, safety::FaultCause::kStaleFeedback);  // 10 ticks come first
  EXPECT_EQ(guard.fault().joint, 1);
  EXPECT_GT(rig.drives->counters().frames_suppressed, 0u);
}

// The drives' events (JointBus::take_events), which the loop passes to the event log: the EMCY
// of a drive fault with its code, error register and bytes, at the tick its fault is reported;
// the EMCY 0000h of the fault reset; each once.
TEST(PlantDrivesBus, EmcyOfAFaultAndOfItsResetAreEventsOfTheirJoint) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.fault_joint = 1;
  s.faults.fault_after_s = 0.1;
  s.faults.fault_code = 0x2310;  // continuous over-current
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  std::array<hal::BusEvent, 8> ev{};
  ASSERT_EQ(rig.bus->take_events(ev.data(), ev.size()), 0u);  // a clean start says nothing
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  std::vector<hal::BusEvent> seen;
  int fault_tick = -1, event_tick = -1;
  for (int k = 0; k < 50; ++k) {
    const std::int64_t before = rig_now();
    rig.tick(tau);
    const std::size_t n = rig.bus->take_events(ev.data(), ev.size());
    if (n > 0 && event_tick < 0) {
      event_tick = k;
      EXPECT_GE(ev[0].stamp_ns, before);  // stamped with its frame's arrival
      EXPECT_LE(ev[0].stamp_ns, rig_now());
    }
    seen.insert(seen.end(), ev.begin(), ev.begin() + static_cast<std::ptrdiff_t>(n));
    if (fault_tick < 0 && rig.state.drive_fault[1] != 0) fault_tick = k;
  }
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].kind, hal::BusEventKind::kEmcy);
  EXPECT_EQ(seen[0].joint, 1u);
  EXPECT_EQ(seen[0].code, 0x2310);
  EXPECT_EQ(seen[0].error_register, 0x01);  // the emulator's generic error bit
  EXPECT_EQ(seen[0].manufacturer, (std::array<std::uint8_t, 5>{}));
  EXPECT_EQ(event_tick, fault_tick);  // the event and the fault in the same read()
  EXPECT_NEAR(fault_tick, 25, 2);     // 0.1 s at 250 Hz

  ASSERT_TRUE(rig.bus->request_fault_reset());
  seen.clear();
  for (int k = 0; k < 30; ++k) {
    rig.tick(tau);
    const std::size_t n = rig.bus->take_events(ev.data(), ev.size());
    seen.insert(seen.end(), ev.begin(), ev.begin() + static_cast<std::ptrdiff_t>(n));
  }
  ASSERT_EQ(seen.size(), 1u);  // EMCY 0000h: error reset (CiA 301)
  EXPECT_EQ(seen[0].kind, hal::BusEventKind::kEmcy);
  EXPECT_EQ(seen[0].joint, 1u);
  EXPECT_EQ(seen[0].code, 0);
  EXPECT_EQ(rig.bus->events_lost(), 0u);
}

// A heartbeat lost is one event (not one per tick) with how long the drive has been silent; a
// heartbeat again is "back"; a boot-up while running is "restarted"; another NMT state in the
// heartbeat is reported once per change. Taking them allocates nothing.
TEST(PlantDrivesBus, HeartbeatLostBackRestartAndNmtStateAreEventsOnce) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.silent_joint = 1;
  s.faults.silent_after_s = 0.1;
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  std::vector<hal::BusEvent> seen;
  const auto run = [&](int ticks) {
    NoAllocationScope scope;
    std::array<hal::BusEvent, 8> got{};
    std::array<hal::BusEvent, 64> all{};
    std::size_t count = 0;
    for (int k = 0; k < ticks; ++k) {
      rig.tick(tau);
      const std::size_t n = rig.bus->take_events(got.data(), got.size());
      for (std::size_t i = 0; i < n && count < all.size(); ++i) all[count++] = got[i];
    }
    EXPECT_EQ(scope.allocations(), 0u);
    seen.insert(seen.end(), all.begin(), all.begin() + static_cast<std::ptrdiff_t>(count));
  };
  run(150);  // 0.6 s: silent from 0.1 s, lost 2.5 x 100 ms after its last heartbeat
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].kind, hal::BusEventKind::kHeartbeatLost);
  EXPECT_EQ(seen[0].joint, 1u);
  EXPECT_GE(seen[0].value, 250u);  // ms since the last heartbeat, past the consumer time
  EXPECT_LE(seen[0].value, 250u + 8u);

  // The drive's heartbeats again (sent here by hand: the emulated one stays silent).
  const auto from_drive = [&](canopen::NmtState st) {
    ASSERT_TRUE(rig.inject(canopen::encode_heartbeat(2, st), 0));
  };
  seen.clear();
  from_drive(canopen::NmtState::kOperational);
  run(1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].kind, hal::BusEventKind::kHeartbeatBack);
  EXPECT_EQ(seen[0].joint, 1u);

  seen.clear();
  from_drive(canopen::NmtState::kPreOperational);
  run(1);
  from_drive(canopen::NmtState::kPreOperational);  // the same state again: no second event
  run(1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].kind, hal::BusEventKind::kNmtState);
  EXPECT_EQ(seen[0].nmt_state, 0x7F);

  seen.clear();
  from_drive(canopen::NmtState::kBootUp);
  run(1);
  from_drive(canopen::NmtState::kBootUp);
  run(1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].kind, hal::BusEventKind::kRestarted);
  EXPECT_EQ(rig.state.drive_fault[1], hal::kDriveFaultRestarted);
}

// The CAN controller's state from the kernel's error frames (linux/can/error.h): each change of
// an interface's state is one event naming the interface, and bus-off is also a bus error.
TEST(PlantDrivesBus, ControllerStateChangesAreEventsOfTheirInterface) {
  PlantRig rig({cia402_joint("a", 1, "mem1"), cia402_joint("b", 2, "mem1")}, settings_with_rated(),
               paper_plant({0.1, 0.1}, false));
  rig.start_and_freeze();
  ASSERT_EQ(rig.bus->interface_names(), (std::vector<std::string>{"mem1"}));
  const auto error_frame = [&](std::uint32_t cls, std::uint8_t controller) {
    hal::can::CanFrame f{};
    f.id = cls;
    f.len = 8;
    f.flags = hal::can::kErrorFrame;
    f.data[1] = controller;
    ASSERT_TRUE(rig.inject(f, 1));  // mem1 of the transport
  };
  std::array<hal::BusEvent, 8> ev{};
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  const auto next = [&](hal::BusStatus* status = nullptr) {
    const hal::BusStatus st = rig.tick(tau);
    if (status != nullptr) *status = st;
    return rig.bus->take_events(ev.data(), ev.size());
  };
  error_frame(hal::can::kErrController, hal::can::kCtrlTxPassive);
  ASSERT_EQ(next(), 1u);
  EXPECT_EQ(ev[0].kind, hal::BusEventKind::kLinkState);
  EXPECT_EQ(ev[0].link, 0u);
  EXPECT_EQ(ev[0].value, static_cast<std::uint32_t>(hal::can::LinkState::kErrorPassive));
  error_frame(hal::can::kErrController, hal::can::kCtrlTxPassive);  // the same state: nothing
  EXPECT_EQ(next(), 0u);
  error_frame(hal::can::kErrBusOff, 0);
  hal::BusStatus st = hal::BusStatus::kOk;
  ASSERT_EQ(next(&st), 1u);
  EXPECT_EQ(ev[0].value, static_cast<std::uint32_t>(hal::can::LinkState::kBusOff));
  EXPECT_EQ(st, hal::BusStatus::kBusError);
  error_frame(hal::can::kErrRestarted, 0);
  ASSERT_EQ(next(&st), 1u);
  EXPECT_EQ(ev[0].value, static_cast<std::uint32_t>(hal::can::LinkState::kErrorActive));
}

// The bus keeps 64 events for the loop; more, untaken, are dropped and counted.
TEST(PlantDrivesBus, EventsBeyondTheQueueAreCountedAsLost) {
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant({0.1, 0.1}, false));
  rig.start_and_freeze();
  for (int i = 0; i < 70; ++i) {
    canopen::EmcyMessage m;
    m.error_code = static_cast<std::uint16_t>(0xFF00 + i);
    ASSERT_TRUE(rig.inject(canopen::encode_emcy(1, m), 0));
  }
  rig.tick(Eigen::VectorXd::Zero(2));
  std::array<hal::BusEvent, 100> ev{};
  ASSERT_EQ(rig.bus->take_events(ev.data(), ev.size()), 64u);
  EXPECT_EQ(ev[0].code, 0xFF00);  // oldest first
  EXPECT_EQ(ev[63].code, 0xFF00 + 63);
  EXPECT_EQ(rig.bus->events_lost(), 6u);
  EXPECT_EQ(rig.bus->take_events(ev.data(), ev.size()), 0u);
}

TEST(PlantDrivesBus, StopSilencesEveryDrive) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.stop_after_s = 0.1;
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  safety::Guard guard = staleness_guard(rig.period_s, 10);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  std::uint64_t stale_ticks = 0;
  for (std::uint64_t k = 0; k < 60; ++k) {
    const BusStatus st = rig.tick(tau);
    if (st == BusStatus::kPartialFeedback) ++stale_ticks;
    guard_ok(guard, rig, st, k);
  }
  EXPECT_NEAR(static_cast<double>(stale_ticks), 35, 3);
  ASSERT_TRUE(guard.faulted());
  EXPECT_EQ(guard.fault().cause, safety::FaultCause::kStaleFeedback);
  EXPECT_EQ(guard.fault().joint, 0);  // the first joint checked
}

TEST(PlantDrivesBus, DroppedRepliesAreExactlyTheTicksWithoutFeedback) {
  auto joints = two_cia402();
  for (auto& j : joints) j.cia402.pdo = cia402::PdoLayout::minimal();  // one TPDO per drive
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.drop_fraction = 0.3;
  s.faults.seed = 7;
  PlantRig rig(joints, s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  rig.tick(tau);  // the start-up SYNC's replies (before dropping began)
  std::int64_t last[2] = {rig.state.stamp_ns[0], rig.state.stamp_ns[1]};
  std::uint64_t missing = 0, partial = 0;
  const int ticks = 2000;
  for (int k = 0; k < ticks; ++k) {
    const BusStatus st = rig.tick(tau);
    bool miss = false;
    for (int j = 0; j < 2; ++j) {
      if (rig.state.stamp_ns[j] == last[j]) {
        ++missing;
        miss = true;
      }
      last[j] = rig.state.stamp_ns[j];
    }
    EXPECT_EQ(st == BusStatus::kPartialFeedback, miss) << k;
    if (miss) ++partial;
  }
  // Every dropped TPDO (except those of the last SYNC, read by no tick yet) is one joint-tick
  // without feedback, and nothing else is missing.
  const std::uint64_t dropped = rig.drives->counters().replies_dropped;
  EXPECT_LE(dropped - missing, 2u);
  EXPECT_NEAR(static_cast<double>(missing) / (2.0 * ticks), 0.3, 0.04);  // ~ 4 sigma
  EXPECT_GT(partial, 0u);
  EXPECT_EQ(rig.state.drive_fault[0], 0u);
}

TEST(PlantDrivesBus, DelayedRepliesOpenAGapThenLagByTheDelay) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.delay_s = 0.010;  // 2.5 ticks: due at the third tick after their SYNC
  s.faults.delay_after_s = 0.1;
  PlantRig rig(two_cia402(), s, paper_plant({0.2, 0.3}));
  rig.start_and_freeze();
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  std::vector<double> q_at_sync;  // joint 1, after each write
  std::vector<BusStatus> status;
  std::vector<double> q_read;
  for (int k = 0; k < 80; ++k) {
    status.push_back(rig.tick(tau));
    q_read.push_back(rig.state.q[0]);
    q_at_sync.push_back(rig.drives->plant().q()[0]);
  }
  // Gravity makes the arm move, so the lag is visible. Before the delay: the reading at tick k
  // is the plant at SYNC k-1; with it, at SYNC k-3 (ticks k-1 and k-2 had nothing new).
  int gap = 0;
  for (int k = 15; k < 40; ++k) gap += status[k] == BusStatus::kPartialFeedback ? 1 : 0;
  EXPECT_EQ(gap, 2);
  for (int k = 5; k < 20; ++k) EXPECT_NEAR(q_read[k], q_at_sync[k - 1], kCountRad) << k;
  for (int k = 45; k < 80; ++k) {
    EXPECT_EQ(status[k], BusStatus::kOk) << k;
    EXPECT_NEAR(q_read[k], q_at_sync[k - 3], kCountRad) << k;
  }
  EXPECT_GT(std::abs(q_at_sync[79] - q_at_sync[70]), 100 * kCountRad);
}

TEST(PlantDrivesBus, DrivesStopWhenTheHostHeartbeatStopsAndARestartResetsThem) {
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  Eigen::VectorXd tau(2);
  tau << 5.0, 0.0;
  for (int k = 0; k < 100; ++k) ASSERT_EQ(rig.tick(tau), BusStatus::kOk);  // 0.4 s: no timeout
  EXPECT_EQ(rig.drives->cia402(0)->power_state(), cia402::State::kOperationEnabled);
  // The host stops producing (as if ctraccd died): after 300 ms the consumers fire.
  rig.idle(0.4);
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(rig.drives->cia402(j)->power_state(), cia402::State::kFault) << j;
    EXPECT_EQ(rig.drives->cia402(j)->error_code(), 0x8130) << j;
    EXPECT_EQ(rig.drives->cia402(j)->nmt_state(), canopen::NmtState::kPreOperational) << j;
  }
  EXPECT_EQ(rig.drives->torque_Nm()[0], 0.0);
  // The host, back, reads the EMCY.
  EXPECT_EQ(rig.bus->read(rig.state), BusStatus::kDriveFault);
  EXPECT_EQ(rig.state.drive_fault[0], 0x8130u);
  EXPECT_EQ(rig.state.drive_fault[1], 0x8130u);
  // The JointBus has no reset: a stop() + start() with fault_reset re-enables the drives (EMCY
  // 0000h clears the code).
  rig.bus->stop();
  rig.bus->start();
  EXPECT_EQ(rig.bus->read(rig.state), BusStatus::kOk);
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(rig.drives->cia402(j)->power_state(), cia402::State::kOperationEnabled) << j;
    EXPECT_EQ(rig.drives->cia402(j)->error_code(), 0) << j;
    EXPECT_EQ(rig.state.drive_fault[j], 0u) << j;
  }
}

TEST(PlantDrivesBus, CleanStopDisablesTheDrivesWithoutAFault) {
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(2, 1.0);
  for (int k = 0; k < 20; ++k) rig.tick(tau);
  rig.bus->stop();  // shutdown by PDO and SDO, then the heartbeat stops
  rig.idle(0.5);
  for (std::size_t j = 0; j < 2; ++j) {
    // Shutdown first, so the heartbeat loss only reports (EMCY 8130h) without a Fault.
    EXPECT_EQ(rig.drives->cia402(j)->power_state(), cia402::State::kReadyToSwitchOn) << j;
    EXPECT_EQ(rig.drives->torque_Nm()[static_cast<Eigen::Index>(j)], 0.0);
  }
}

TEST(PlantDrivesBus, MitFaultAndCommandTimeout) {
  sim::DriveEmulatorSettings s;
  s.faults.fault_joint = 0;
  s.faults.fault_after_s = 0.1;
  s.mit_timeout_s = 0.05;
  PlantRig rig({mit_joint("a", 1), mit_joint("b", 2)}, s, paper_plant({0.1, 0.1}, false));
  rig.start_and_freeze();
  safety::Guard guard = staleness_guard(rig.period_s, 10);
  Eigen::VectorXd tau(2);
  tau << 20.0, 20.0;
  for (std::uint64_t k = 0; k < 60; ++k) guard_ok(guard, rig, rig.tick(tau), k);
  // The faulted actuator left motor mode and went quiet: stale feedback, no drive code (the
  // MIT protocol reports none).
  EXPECT_FALSE(rig.drives->mit(0)->motor_mode());
  EXPECT_EQ(rig.drives->torque_Nm()[0], 0.0);
  EXPECT_EQ(rig.state.drive_fault[0], 0u);
  ASSERT_TRUE(guard.faulted());
  EXPECT_EQ(guard.fault().cause, safety::FaultCause::kStaleFeedback);
  EXPECT_EQ(guard.fault().joint, 0);
  // Joint 2 still follows; without commands its torque drops to zero after 50 ms.
  EXPECT_GT(std::abs(rig.drives->torque_Nm()[1]), 19.0);
  rig.idle(0.1);
  EXPECT_EQ(rig.drives->torque_Nm()[1], 0.0);
  EXPECT_EQ(rig.drives->mit(1)->counters().timeouts, 1u);
}

TEST(PlantDrivesBus, ATickThroughHostAndEmulationAllocatesNothing) {
  // One CiA 402 drive and one MIT actuator, with dropped and delayed replies.
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.drop_fraction = 0.1;
  s.faults.delay_s = 0.006;
  s.faults.delay_after_s = 0.05;  // not the start-up SYNC: the rig sends delayed frames late
  PlantRig rig({cia402_joint("shoulder", 1), mit_joint("elbow", 2)}, s, paper_plant({0.1, 0.1}));
  rig.start_and_freeze();
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(2, 2.0);
  rig.tick(tau);
  NoAllocationScope scope;
  for (int k = 0; k < 500; ++k) rig.tick(tau);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(rig.drives->counters().queue_overflows, 0u);
  EXPECT_GT(rig.drives->counters().replies_delayed, 0u);
}

// Leaving power through the brakes (hal.socketcan with safety.disable_action: brake): the host
// writes 605Ah/605Ch at start; request_power(false) takes both drives from Operation enabled to
// Switched on (disable operation) with zero torque and no fault reported; their brakes close
// after the configured delay and hold the arm under gravity; request_power(true) walks them
// back to Operation enabled, the brakes open and the torque flows again. What a drive does
// while its brake closes is its 605Ch: 1 keeps the last torque (the emulated slow-down),
// 0 switches the power stage off at once. Without brakes the same arm falls.
struct PowerOff {
  double while_closing = 0.0;  // largest |Δq| of joint 1 from the power-off to the close, rad
  double after_closed = 0.0;   // largest |Δq| of joint 1 after the brake has closed, rad
};

PowerOff power_off(bool brakes, std::int16_t disable_operation_code, PlantRig** keep = nullptr) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.brakes = brakes;
  s.brake_delay_s = 0.02;
  std::vector<hal::SocketCanJointOptions> joints = two_cia402();
  for (auto& j : joints) {
    j.cia402.quick_stop_option_code = 2;
    j.cia402.disable_operation_option_code = disable_operation_code;
  }
  static std::unique_ptr<PlantRig> rig;
  const Eigen::Vector2d q0(0.5, -0.5);
  rig = std::make_unique<PlantRig>(joints, s, paper_plant(q0));
  rig->start_and_freeze();
  EXPECT_EQ(rig->drives->cia402(0)->quick_stop_option_code(), 2);
  EXPECT_EQ(rig->drives->cia402(1)->disable_operation_option_code(), disable_operation_code);
  // The host holds the arm at q0 and brings it to rest, as the daemon does before a disable:
  // gravity G(q) from the plant's own URDF plus a PD term on the plant's true state, 2 s. At
  // rest the torque is the gravity's, which is what a drive that slows down keeps.
  model::Dynamics dynamics(
      model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf", {}));
  Eigen::VectorXd tau(2);
  for (int k = 0; k < 500; ++k) {
    const sim::Plant& plant = rig->drives->plant();
    dynamics.gravity(plant.q(), tau);
    tau += 100.0 * (q0 - plant.q()) - 10.0 * plant.dq();
    EXPECT_EQ(rig->tick(tau), BusStatus::kOk);
  }
  // Near rest: the drives' torque steps of 1 per mille (0.25 N·m on joint 1) leave a small
  // limit cycle of this PD.
  EXPECT_LT(rig->drives->plant().dq().norm(), 0.02) << "at rest before the power-off";
  EXPECT_GT(std::abs(tau[0]), 1.0) << "an arm that gravity pulls on";
  const Eigen::VectorXd holding = rig->drives->torque_Nm();
  // The power-off, the brakes closing and holding: host and emulation allocate nothing.
  NoAllocationScope scope;
  EXPECT_TRUE(rig->bus->request_power(false));
  const double q_at_power_off = rig->drives->plant().q()[0];
  const bool slows_down = brakes && disable_operation_code == 1;
  PowerOff r;
  double q_at_close = 0.0;
  for (int k = 0; k < 125; ++k) {  // 0.5 s
    EXPECT_EQ(rig->tick(tau), BusStatus::kOk) << "tick " << k;
    EXPECT_EQ(rig->state.drive_fault[0], 0u);
    EXPECT_EQ(rig->state.drive_fault[1], 0u);
    if (k >= 2) {
      EXPECT_EQ(rig->drives->cia402(0)->power_state(), cia402::State::kSwitchedOn) << k;
    }
    // Slowing down, the drive keeps its torque until the brake is closed (20 ms, 5 ticks),
    // then none; otherwise the power stage is off as soon as it is in Switched on.
    if (k >= (slows_down ? 8 : 2)) {
      EXPECT_EQ(rig->drives->torque_Nm()[0], 0.0) << k;
    }
    if (slows_down && k >= 2 && k <= 4) {
      EXPECT_EQ(rig->drives->torque_Nm()[0], holding[0]) << "held while closing, tick " << k;
      EXPECT_EQ(rig->drives->torque_Nm()[1], holding[1]) << "held while closing, tick " << k;
    }
    // Past the brake delay (20 ms) and the statusword's way: measure from tick 10 on.
    const double q = rig->drives->plant().q()[0];
    if (k <= 10) r.while_closing = std::max(r.while_closing, std::abs(q - q_at_power_off));
    if (k == 10) q_at_close = q;
    if (k > 10) r.after_closed = std::max(r.after_closed, std::abs(q - q_at_close));
  }
  EXPECT_EQ(scope.allocations(), 0u);
  if (keep != nullptr) *keep = rig.get();
  return r;
}

TEST(PlantDrivesBus, DisableOperationOptionCodeSaysWhetherTheArmDropsWhileTheBrakeCloses) {
  // 605Ch = 1: the gravity torque held while the brake closes: the arm stays put (to the
  // host's rounding of the torque to per mille and what is left of its velocity). Measured:
  // 1.5e-4 to 2.5e-4 rad, against 7.8e-3 rad with 605Ch = 0.
  const PowerOff slow = power_off(true, 1);
  EXPECT_LT(slow.while_closing, 1e-3);
  EXPECT_EQ(slow.after_closed, 0.0);
  // 605Ch = 0: the power stage off at once: the arm falls under gravity for the brake's 20 ms
  // (and the statusword's way), then the brake holds it exactly.
  const PowerOff at_once = power_off(true, 0);
  EXPECT_GT(at_once.while_closing, 4e-3);
  EXPECT_LT(at_once.while_closing, 0.05) << "the brake closed after 20 ms, not later";
  EXPECT_EQ(at_once.after_closed, 0.0);
  std::cout << "joint 1 while the brakes close: 605Ch = 1 " << slow.while_closing
            << " rad, 605Ch = 0 " << at_once.while_closing << " rad\n";
}

TEST(PlantDrivesBus, PowerOffClosesTheBrakesAndHoldsTheArmPowerOnReleasesThem) {
  PlantRig* rig = nullptr;
  EXPECT_EQ(power_off(true, 1, &rig).after_closed, 0.0) << "a closed brake holds the joint exactly";
  ASSERT_NE(rig, nullptr);
  // Power on: Switched on -> Operation enabled (transition 4), zero torque until then.
  EXPECT_TRUE(rig->bus->request_power(true));
  const Eigen::VectorXd tau = Eigen::Vector2d(1.0, 0.5);
  int ticks_to_operation = -1;
  for (int t = 0; t < 20; ++t) {
    EXPECT_EQ(rig->tick(tau), BusStatus::kOk) << t;
    if (ticks_to_operation < 0 &&
        rig->drives->cia402(0)->power_state() == cia402::State::kOperationEnabled &&
        rig->drives->cia402(1)->power_state() == cia402::State::kOperationEnabled) {
      ticks_to_operation = t;
    }
  }
  EXPECT_GE(ticks_to_operation, 0);
  EXPECT_LE(ticks_to_operation, 4);
  EXPECT_NE(rig->drives->torque_Nm()[0], 0.0);  // the torque flows, the brake open
  // The plant's log: each brake closed at power-on (unpowered), opened at the start's enable,
  // closed at the power-off and opened at the power-on.
  std::vector<sim::PlantDrives::Event> events(256);
  const std::size_t n = rig->drives->take_events(events);
  int closed = 0, opened = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (events[i].kind == sim::PlantEvent::kBrakeClosed) ++closed;
    if (events[i].kind == sim::PlantEvent::kBrakeOpened) ++opened;
  }
  EXPECT_EQ(closed, 4);
  EXPECT_EQ(opened, 4);
  // A bus with an MIT joint cannot leave power through brakes.
  PlantRig mixed({cia402_joint("a", 1), mit_joint("b", 2)}, settings_with_rated(),
                 paper_plant({0.1, 0.1}));
  mixed.start_and_freeze();
  EXPECT_FALSE(mixed.bus->request_power(false));
}

TEST(PlantDrivesBus, WithoutBrakesTheUnpoweredArmFalls) {
  // The paper's arm from (0.5, -0.5) under gravity, no torque: joint 1 swings by far more than
  // 0.05 rad in half a second.
  EXPECT_GT(power_off(false, 1).after_closed, 0.05);
  EXPECT_GT(power_off(false, 0).after_closed, 0.05);
}

}  // namespace

}  // namespace ctracc::test

namespace ctracc::test {
namespace {

namespace sdo = hal::protocol::canopen;

// Runs a transfer through the bus's SDO service while the loop ticks; returns the ticks it took
// (-1: it did not end within `max_ticks`).
int run_service(PlantRig& rig, const sdo::SdoClientTransfer& request, std::size_t joint,
                sdo::SdoClientTransfer& result, bool& timed_out, int max_ticks = 200) {
  hal::SdoService* service = rig.bus->sdo_service();
  EXPECT_NE(service, nullptr);
  EXPECT_TRUE(service->submit_sdo(joint, request, 0.05));
  EXPECT_FALSE(service->submit_sdo(joint, request, 0.05)) << "one transfer at a time";
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  for (int k = 1; k <= max_ticks; ++k) {
    EXPECT_EQ(rig.tick(tau), BusStatus::kOk) << k;  // the cyclic exchange goes on
    if (service->collect_sdo(result, timed_out)) return k;
  }
  return -1;
}

// ctraccctl sdo's path: a segmented upload, a download and a missing object through the loop's
// read()/write(), one request per tick, while the drives keep their cyclic exchange; a silent
// drive times out after the answer timeout, aborted with 05040000h; nothing allocates.
TEST(PlantDrivesBus, SdoServiceRunsTransfersThroughTheCyclicExchange) {
  PlantRig rig(two_cia402(), settings_with_rated(), paper_plant({0.1, 0.1}, false));
  rig.start_and_freeze();
  sdo::SdoClientTransfer t, result;
  bool timed_out = true;
  t.begin_upload(0x1008, 0);
  // Initiate + 4 segments, one request per write(), each answered by the next read(); the
  // sixth write() finds the transfer done.
  EXPECT_EQ(run_service(rig, t, 1, result, timed_out), 6);
  EXPECT_FALSE(timed_out);
  ASSERT_EQ(result.size(), 27u) << result.failure();
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(result.data()), result.size()),
            "ctracc-plantd CiA 402 drive");

  const std::uint8_t ms[2] = {0xFA, 0x00};  // 250 ms
  t.begin_download(0x1017, 0, ms, 2);
  EXPECT_GT(run_service(rig, t, 0, result, timed_out), 0);
  EXPECT_FALSE(result.aborted_by_server());
  EXPECT_EQ(rig.drives->cia402(0)->producer_heartbeat_ms(), 250);
  EXPECT_EQ(rig.drives->cia402(1)->producer_heartbeat_ms(), 100);  // the other one untouched

  t.begin_upload(0x2345, 0);
  EXPECT_GT(run_service(rig, t, 0, result, timed_out), 0);
  EXPECT_TRUE(result.aborted_by_server());
  EXPECT_EQ(result.abort_code(), sdo::kAbortNoObject);

  // Only CiA 402 joints, only one at a time, and a withdrawn request never runs.
  hal::SdoService* service = rig.bus->sdo_service();
  EXPECT_FALSE(service->submit_sdo(2, t, 0.05));
  ASSERT_TRUE(service->submit_sdo(0, t, 0.05));
  EXPECT_TRUE(service->cancel_sdo());
  const std::uint64_t requests = rig.drives->cia402(0)->counters().sdo_requests;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < 5; ++k) rig.tick(zero);
  EXPECT_EQ(rig.drives->cia402(0)->counters().sdo_requests, requests);
  EXPECT_FALSE(service->collect_sdo(result, timed_out));

  // No allocation on the loop's side of a whole transfer.
  t.begin_upload(0x1009, 0);
  ASSERT_TRUE(service->submit_sdo(1, t, 0.05));
  {
    NoAllocationScope scope;
    for (int k = 0; k < 10; ++k) rig.tick(zero);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  ASSERT_TRUE(service->collect_sdo(result, timed_out));
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(result.data()), result.size()), "emulated");
}

TEST(PlantDrivesBus, SdoServiceTimesOutOnASilentDrive) {
  sim::DriveEmulatorSettings s = settings_with_rated();
  s.faults.silent_joint = 1;
  s.faults.silent_after_s = 0.1;
  PlantRig rig(two_cia402(), s, paper_plant({0.1, 0.1}, false));
  rig.start_and_freeze();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < 30; ++k) rig.tick(zero);  // past 0.1 s: node 2 is silent
  sdo::SdoClientTransfer t, result;
  t.begin_upload(0x1008, 0);
  hal::SdoService* service = rig.bus->sdo_service();
  ASSERT_TRUE(service->submit_sdo(1, t, 0.05));  // 50 ms = 12.5 ticks at 250 Hz
  bool timed_out = false;
  int ticks = 0;
  for (; ticks < 100 && !service->collect_sdo(result, timed_out); ++ticks) rig.tick(zero);
  EXPECT_TRUE(timed_out);
  EXPECT_GE(ticks, 13);  // sent at tick 1, due 50 ms later
  EXPECT_LE(ticks, 15);
}

}  // namespace
}  // namespace ctracc::test
