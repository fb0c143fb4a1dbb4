// SocketCanBus against the emulated drives (sim::PlantDrives, what ctracc-plantd runs) on an
// in-memory transport: the CiA 402 start-up sequence (NMT, SDO configuration, PDO mapping, power
// state machine), per-tick frames, feedback in SI units, EMCY / statusword / heartbeat faults,
// malformed frames, MIT actuators, stop, the configuration errors, and no allocation in
// read()/write(). The drives' faults are the emulation's injections (sim::InjectedFaults) or
// its own behaviour (raise_fault, power_cycle).
#include "ctracc/hal/socketcan_bus.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <string>

#include "allocation_counter.hpp"
#include "codec_test_support.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/protocol/emcy.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/sim/plant_drives.hpp"
#include "ctracc/sim/plant_drives_peer.hpp"
#include "emulated_drives.hpp"

namespace ctracc::hal {
namespace {

using ::testing::HasSubstr;

using test_support::literal;
namespace cia402 = protocol::cia402;
namespace canopen = protocol::canopen;

constexpr double kPi = std::numbers::pi;
constexpr double kCountsPerJointRev = 4096.0 * 10;  // cia_joint: 4096 counts, gear 10

// The bus's clock: CLOCK_MONOTONIC plus an offset the test advances (time still flows, so the
// start-up timeouts expire as on a real bus); once frozen, the frozen instant plus the offset
// plus 100 ns per reading (deterministic ticks; a wait for an answer still ends).
std::atomic<std::int64_t> g_offset{0};
std::atomic<std::int64_t> g_frozen_at{0};  // 0: the clock runs
std::atomic<std::int64_t> g_frozen_reads{0};
std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::int64_t fake_now() noexcept {
  const std::int64_t frozen = g_frozen_at.load();
  if (frozen != 0) return frozen + g_offset.load() + 100 * g_frozen_reads++;
  return monotonic_ns() + g_offset.load();
}
void advance_ms(double ms) {
  g_offset += static_cast<std::int64_t>(ms * 1e6);
}
void freeze_clock() {
  g_frozen_reads = 0;
  g_frozen_at = monotonic_ns();
}
void run_clock() {
  if (g_frozen_at.load() == 0) return;
  g_offset += g_frozen_at.load() + 100 * g_frozen_reads.load() - monotonic_ns();
  g_frozen_at = 0;
}

SocketCanJointOptions cia_joint(const char* name, std::uint8_t node, const char* iface = "can0") {
  SocketCanJointOptions j;
  j.name = name;
  j.interface = iface;
  j.node_id = node;
  j.protocol = DriveProtocol::kCia402;
  j.units.counts_per_rev = 4096;
  j.units.gear_ratio = 10;
  return j;
}

SocketCanJointOptions mit_joint(const char* name, std::uint8_t id, const char* iface = "can1") {
  SocketCanJointOptions j;
  j.name = name;
  j.interface = iface;
  j.node_id = id;
  j.protocol = DriveProtocol::kMit;
  return j;
}

// The drive side before it powers on: the drives' own joint options (by default the host's;
// a drive's stored PDO mapping is its joint's cia402.pdo), the emulation's settings and fault
// injections, and the plant's initial state (at rest at 0 by default).
struct DriveSide {
  std::vector<SocketCanJointOptions> joints;
  sim::DriveEmulatorSettings settings;
  Eigen::VectorXd q0, dq0;
};

// A bus and the emulated drives around a coaxial plant (emulated_drives.hpp); the transport is
// owned by the bus, `link` observes it. The drives answer inside the host's send() and run their
// timers (heartbeats, consumers, the fault schedule) at every tick.
struct Rig {
  std::unique_ptr<sim::PlantDrives> drives;
  std::unique_ptr<sim::PlantDrivesPeer> peer;
  can::MemoryTransport* link = nullptr;
  std::unique_ptr<SocketCanBus> bus;

  explicit Rig(SocketCanBus::Options o, const std::function<void(DriveSide&)>& tweak = {},
               std::vector<std::string> ifaces = {"can0", "can1"}) {
    o.response_timeout_s = 0.05;
    const auto n = static_cast<Eigen::Index>(o.joints.size());
    DriveSide side;
    side.joints = o.joints;
    side.settings.rated_torque_Nm.assign(o.joints.size(), 2.0);  // 6076h = 2000 mN·m
    side.q0 = Eigen::VectorXd::Zero(n);
    side.dq0 = Eigen::VectorXd::Zero(n);
    if (tweak) tweak(side);
    if (n > 0) {
      sim::PlantDrivesOptions d;
      d.joints = side.joints;
      d.interfaces = ifaces;
      d.settings = side.settings;
      d.max_step_s = 1e-3;
      drives = std::make_unique<sim::PlantDrives>(test_support::coaxial_plant(side.q0, side.dq0),
                                                  std::move(d));
      peer = std::make_unique<sim::PlantDrivesPeer>(*drives, &fake_now);
    }
    auto t = std::make_unique<can::MemoryTransport>(can::MemoryTransport::Options{ifaces, 4096});
    link = t.get();
    if (drives) {
      link->set_peer(peer.get());
      drives->power_on(fake_now());
      flush();  // the boot-up messages
    }
    bus = std::make_unique<SocketCanBus>(std::move(o), std::move(t), &fake_now);
  }
  ~Rig() {
    bus.reset();
    run_clock();
  }
  const sim::Cia402DriveEmulator& cia(std::size_t joint) const { return *drives->cia402(joint); }
  const sim::MitActuatorEmulator& mit(std::size_t joint) const { return *drives->mit(joint); }
  // Time passes for the drives: timers run, due frames go out.
  void flush() { peer->poll(*link); }
  // A frame from another node on the bus (a second NMT master, a service tool) to the drives;
  // their answers reach the host.
  void from_another_node(const can::CanFrame& f) { peer->on_frame(f, *link); }
  // A frame written by hand onto the host's receive side.
  void inject(can::CanFrame f, std::uint8_t iface = 0) {
    f.interface = iface;
    f.stamp_ns = fake_now();
    link->inject(f);
  }
  // One tick: advance time, the drives' timers, read, write.
  BusStatus tick(JointState& s, const Eigen::VectorXd& tau, double dt_ms = 1.0) {
    advance_ms(dt_ms);
    flush();
    const BusStatus r = bus->read(s);
    bus->write(tau);
    return r;
  }
};

SocketCanBus::Options two_cia_one_mit() {
  SocketCanBus::Options o;
  o.joints = {cia_joint("shoulder", 1), cia_joint("elbow", 2), mit_joint("wrist", 3)};
  o.joints[1].units.direction = -1;
  o.joints[1].units.offset_rad = 0.5;
  o.joints[2].units.gear_ratio = 2;
  return o;
}

std::string map_text(const cia402::PdoConfig& c, bool transmit, std::uint8_t node) {
  return cia402::describe(cia402::make_pdo_map(c, transmit, node));
}

// The drives store the compact mapping; the host configures the full one (the default) through
// the CiA 301 procedure, so what they use after the start is what the host wrote.
TEST(SocketCanBus, StartConfiguresAndEnablesEveryDrive) {
  Rig rig(two_cia_one_mit(), [](DriveSide& d) {
    d.settings.rated_torque_Nm = {2.0, 1.5, 1.0};
    for (std::size_t k : {0u, 1u}) d.joints[k].cia402.pdo = cia402::PdoLayout::compact();
  });
  rig.bus->start();

  const cia402::PdoLayout full = cia402::PdoLayout::full();
  for (std::size_t k : {0u, 1u}) {
    const sim::Cia402DriveEmulator& d = rig.cia(k);
    const std::uint8_t node = d.node_id();
    EXPECT_EQ(d.power_state(), cia402::State::kOperationEnabled) << int(node);
    EXPECT_EQ(d.nmt_state(), canopen::NmtState::kOperational);
    EXPECT_EQ(d.mode_of_operation(), 10);
    EXPECT_EQ(d.mode_display(), 10);
    EXPECT_EQ(d.producer_heartbeat_ms(), 100);
    EXPECT_EQ(d.consumer_heartbeat(1), 0x007F012Cu);  // host node 127, 300 ms
    EXPECT_GT(d.counters().heartbeats_received, 0u);  // produced while starting
    for (std::size_t n = 0; n < sim::Cia402DriveEmulator::kPdos; ++n) {
      if (n < full.tpdos.size()) {
        ASSERT_NE(d.tpdo(n), nullptr) << int(node) << " TPDO" << n + 1;
        EXPECT_EQ(cia402::describe(*d.tpdo(n)), map_text(full.tpdos[n], true, node));
      } else {
        EXPECT_EQ(d.tpdo(n), nullptr) << int(node) << " TPDO" << n + 1;
      }
      if (n < full.rpdos.size()) {
        ASSERT_NE(d.rpdo(n), nullptr) << int(node) << " RPDO" << n + 1;
        EXPECT_EQ(cia402::describe(*d.rpdo(n)), map_text(full.rpdos[n], false, node));
      } else {
        EXPECT_EQ(d.rpdo(n), nullptr) << int(node) << " RPDO" << n + 1;
      }
    }
  }
  EXPECT_TRUE(rig.mit(2).motor_mode());
  EXPECT_DOUBLE_EQ(rig.bus->rated_torque_Nm(0), 2.0);
  EXPECT_DOUBLE_EQ(rig.bus->rated_torque_Nm(1), 1.5);
  const auto lines = rig.bus->describe();
  ASSERT_GE(lines.size(), 5u);
  EXPECT_THAT(lines[0], HasSubstr("can0"));
  EXPECT_THAT(lines[2], HasSubstr("TPDO2"));
}

// The feedback is the plant's state as the drives sampled it at the SYNC: the expected SI values
// are computed from the drive units the emulators sent (their last actual values).
TEST(SocketCanBus, TicksCarryTorqueOutAndFeedbackInSIUnits) {
  Rig rig(two_cia_one_mit(), [](DriveSide& d) {
    d.q0 = Eigen::Vector3d(kPi / 2, 0.5 + 0.1 * kPi, 0.625);  // a quarter joint revolution, ...
    d.dq0 = Eigen::Vector3d(2 * kPi / 10, 0.0, -1.5);         // one motor rev/s; wrist -3 rad/s
  });
  rig.bus->start();
  const sim::Cia402DriveEmulator& d1 = rig.cia(0);
  const sim::Cia402DriveEmulator& d2 = rig.cia(1);
  const sim::MitActuatorEmulator& m3 = rig.mit(2);
  // What the start-up SYNC's TPDOs and the last MIT reply carried.
  const std::int32_t p1 = d1.position_actual();
  const std::int32_t v1 = d1.velocity_actual();
  const std::int32_t p2 = d2.position_actual();
  const double m3_position = m3.reported_position_rad();
  const double m3_velocity = m3.reported_velocity_rad_s();
  // No torque yet: joint 1 keeps its velocity, joint 2 is where it started.
  EXPECT_NEAR(p1, 10240, 410);  // a quarter revolution, plus at most 0.1 s of the start
  EXPECT_EQ(v1, 4096);          // one motor rev/s
  EXPECT_EQ(p2, -2048);         // (0.5 + pi/10 - 0.5) reversed: -0.05 joint rev
  EXPECT_EQ(d1.torque_actual(), 0);
  EXPECT_NEAR(m3_position, 1.25, 0.3);  // gear 2; -3 rad/s during the start
  EXPECT_DOUBLE_EQ(m3_velocity, -3.0);

  JointState s(3);
  Eigen::VectorXd tau(3);
  tau << 4.0, -3.0, 1.0;
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);  // feedback of the start-up SYNC
  EXPECT_NEAR(s.q[0], p1 / kCountsPerJointRev * 2 * kPi, 1e-12);
  EXPECT_NEAR(s.q[1], -(p2 / kCountsPerJointRev * 2 * kPi) + 0.5, 1e-12);
  EXPECT_NEAR(s.q[1], 0.5 + 0.1 * kPi, 1e-12);
  EXPECT_NEAR(s.dq[0], 2 * kPi / 10, 1e-12);
  EXPECT_NEAR(s.tau[0], 0.0, 1e-12);
  EXPECT_NEAR(s.q[2], m3_position / 2, 25.0 / 65535);
  EXPECT_NEAR(s.dq[2], -1.5, 130.0 / 4095);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_GT(s.stamp_ns[k], 0) << k;
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(s.drive_fault[k], 0u) << k;

  // The write of that tick: 4 N·m = 4 / (10 * 2 N·m) = 200 per mille; -3 N·m reversed = +150.
  EXPECT_EQ(d1.target_torque(), 200);
  EXPECT_EQ(d1.applied_torque_per_mille(), 200);
  EXPECT_EQ(d2.applied_torque_per_mille(), 150);
  EXPECT_EQ(d1.controlword(), cia402::cw::kEnableOperation);
  EXPECT_NEAR(m3.torque_Nm(), 0.5, 36.0 / 4095);
  // The drive reports the torque it applies (6077h) at the next SYNC: 250 per mille would be
  // 5 N·m; 200 per mille is the 4 N·m sent.
  EXPECT_EQ(d1.torque_actual(), 200);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  EXPECT_NEAR(s.tau[0], 0.2 * 2.0 * 10, 1e-12);

  // Frame order of one tick: RPDOs, the MIT command, then SYNC on can0.
  rig.link->clear_sent();
  rig.bus->write(tau);
  const auto& sent = rig.link->sent();
  ASSERT_GE(sent.size(), 4u);
  EXPECT_EQ(sent[0].id, 0x201u);
  EXPECT_EQ(sent[1].id, 0x202u);
  EXPECT_EQ(sent[2].id, 0x003u);
  EXPECT_EQ(sent[2].interface, 1);
  EXPECT_EQ(sent[3].id, 0x080u);
  EXPECT_TRUE(test_support::same_frame(sent[0], literal(0x201, {0x0F, 0x00, 0xC8, 0x00})));
}

TEST(SocketCanBus, ReadAndWriteDoNotAllocate) {
  Rig rig(two_cia_one_mit());
  rig.bus->start();
  JointState s(3);
  Eigen::VectorXd tau = Eigen::VectorXd::Constant(3, 0.5);
  rig.tick(s, tau);
  test::NoAllocationScope scope;
  int ok = 0;
  for (int k = 0; k < 500; ++k) {
    if (rig.tick(s, tau) == BusStatus::kOk) ++ok;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(ok, 500);
}

TEST(SocketCanBus, SilentNodeIsNamedAndTheOthersAreDisabled) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  Rig rig(o, [](DriveSide& d) {
    d.settings.faults.silent_joint = 1;
    d.settings.faults.silent_from_power_on = true;
  });
  EXPECT_THAT([&] { rig.bus->start(); },
              ::testing::ThrowsMessage<HalError>(
                  ::testing::AllOf(HasSubstr("joint 'b' (node 2 on can0)"), HasSubstr("1000h:00"),
                                   HasSubstr("no answer within 0.05 s"))))
      << "started with a silent node";
  // Node 1 had been enabled; the failed start took it back (shutdown: transition 8 at the SYNC).
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kReadyToSwitchOn);
  JointState s(2);
  EXPECT_EQ(rig.bus->read(s), BusStatus::kNotStarted);
}

TEST(SocketCanBus, SdoAbortIsReportedWithItsCode) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 4)};
  Rig rig(o, [](DriveSide& d) {
    d.settings.faults.sdo_abort_joint = 0;
    d.settings.faults.sdo_abort_index = 0x6060;
    d.settings.faults.sdo_abort_code = 0x06090030;
  });
  EXPECT_THAT([&] { rig.bus->start(); }, ::testing::ThrowsMessage<HalError>(::testing::AllOf(
                                             HasSubstr("node 4"), HasSubstr("6060h:00 = 10"),
                                             HasSubstr("06090030h"), HasSubstr("invalid value"))));
  EXPECT_EQ(rig.cia(0).counters().sdo_aborts, 1u);
  EXPECT_EQ(rig.cia(0).mode_of_operation(), 0);
}

TEST(SocketCanBus, WrongDeviceTypeAndModeDisplay) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  {
    Rig rig(o, [](DriveSide& d) {
      d.settings.faults.device_type_joint = 0;
      d.settings.faults.device_type = 0x00000191;  // profile 401 (I/O module)
    });
    EXPECT_THROW(rig.bus->start(), HalError);
  }
  {
    Rig rig(o, [](DriveSide& d) { d.settings.faults.mode_stuck_joint = 0; });
    EXPECT_THAT([&] { rig.bus->start(); }, ::testing::ThrowsMessage<HalError>(HasSubstr("6061h")));
    EXPECT_EQ(rig.cia(0).mode_of_operation(), 10);
    EXPECT_EQ(rig.cia(0).mode_display(), 0);
  }
}

// A drive already in Fault when the host starts (raised after its boot-up, EMCY included).
TEST(SocketCanBus, FaultAtStartNeedsPermissionToReset) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  {
    Rig rig(o);
    rig.drives->raise_fault(0, 0x3210, fake_now());  // DC link over-voltage
    rig.flush();
    EXPECT_THAT([&] { rig.bus->start(); },
                ::testing::ThrowsMessage<HalError>(::testing::AllOf(
                    HasSubstr("Fault"), HasSubstr("3210h"), HasSubstr("fault_reset"))));
    EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kFault);
  }
  o.joints[0].cia402.fault_reset = true;
  Rig rig(o);
  rig.drives->raise_fault(0, 0x3210, fake_now());
  rig.flush();
  rig.bus->start();
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kOperationEnabled);
  EXPECT_EQ(rig.cia(0).error_code(), 0u);
}

TEST(SocketCanBus, MappingMismatchIsFoundAtStart) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.configure_pdos = false;  // trust the drive's stored mapping ...
  Rig rig(o, [](DriveSide& d) {
    d.joints[0].cia402.pdo = cia402::PdoLayout::compact();  // ... which is another one
  });
  EXPECT_THAT(
      [&] { rig.bus->start(); },
      ::testing::ThrowsMessage<HalError>(::testing::AllOf(
          HasSubstr("joint 'a' (node 1 on can0): no TPDO1 0x181"), HasSubstr("PDO mapping"))));
  EXPECT_GT(rig.bus->counters().malformed_frames, 0u);  // the 8-byte TPDO1 was rejected
  // The host did not touch the mapping: the drive still has its stored one.
  const cia402::PdoLayout compact = cia402::PdoLayout::compact();
  for (std::size_t n = 0; n < compact.tpdos.size(); ++n) {
    ASSERT_NE(rig.cia(0).tpdo(n), nullptr) << n;
    EXPECT_EQ(cia402::describe(*rig.cia(0).tpdo(n)), map_text(compact.tpdos[n], true, 1));
  }
  for (std::size_t n = 0; n < compact.rpdos.size(); ++n) {
    ASSERT_NE(rig.cia(0).rpdo(n), nullptr) << n;
    EXPECT_EQ(cia402::describe(*rig.cia(0).rpdo(n)), map_text(compact.rpdos[n], false, 1));
  }
}

TEST(SocketCanBus, ResetCommunicationWaitsForBootUp) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.reset_communication = true;
  Rig rig(o);
  rig.bus->start();
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kOperationEnabled);
  JointState s(1);
  EXPECT_EQ(rig.tick(s, Eigen::VectorXd::Zero(1)), BusStatus::kOk);  // the boot-up is not a fault
}

TEST(SocketCanBus, EmcyAndStatuswordFaultsReachJointState) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  Rig rig(o);
  rig.bus->start();
  JointState s(2);
  const Eigen::VectorXd tau = Eigen::Vector2d(0.5, 0.5);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  EXPECT_NE(rig.cia(0).applied_torque_per_mille(), 0);

  rig.drives->raise_fault(0, 0x2310, fake_now());  // EMCY + statusword fault
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[0], 0x2310u);
  EXPECT_EQ(s.drive_fault[1], 0u);
  // The drive's torque is off once it is in Fault, whatever we send.
  EXPECT_EQ(rig.cia(0).applied_torque_per_mille(), 0);
  EXPECT_NE(rig.cia(1).applied_torque_per_mille(), 0);
  // EMCY "error reset" (the cause is gone) clears the code; the statusword still says Fault.
  // The emulated drive sends EMCY 0000h only with a fault reset, so this one is written by hand.
  rig.inject(canopen::encode_emcy(1, canopen::EmcyMessage{}));
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultStatusword);
  // A drive that leaves Operation enabled without a fault: a service tool on the bus writes a
  // quick stop (6040h = 0002h) into drive 2, which ends in Switch on disabled.
  rig.from_another_node(
      canopen::encode_sdo_request(2, canopen::sdo_download(0x6040, 0, 0x0002, 2)));
  EXPECT_EQ(rig.cia(1).power_state(), cia402::State::kSwitchOnDisabled);
  rig.tick(s, tau);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[1], kDriveFaultNotEnabled);
}

TEST(SocketCanBus, FaultResetOnRequestWalksTheDriveBackAndARebootIsReportedAtOnce) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  Rig rig(o);
  EXPECT_FALSE(rig.bus->request_fault_reset());  // not started: nothing to reset
  rig.bus->start();
  JointState s(2);
  const Eigen::VectorXd tau = Eigen::Vector2d(0.5, 0.5);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  rig.drives->raise_fault(0, 0x2310, fake_now());
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  ASSERT_EQ(s.drive_fault[0], 0x2310u);

  // The drive takes the controlwords of the RPDO: fault reset (announced with EMCY 0000h by
  // the drive itself), shutdown, switch on, enable operation.
  // The request and the recovery ticks run on the loop thread: nothing allocated.
  test::NoAllocationScope scope;
  EXPECT_TRUE(rig.bus->request_fault_reset());
  BusStatus st = BusStatus::kDriveFault;
  int ticks = 0;
  int reported = 0;
  for (; ticks < 20 && !(st == BusStatus::kOk && rig.cia(0).applied_torque_per_mille() != 0);
       ++ticks) {
    st = rig.tick(s, tau);
    if (s.drive_fault[0] != 0) ++reported;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(reported, 0) << "the old fault was reported while the drive was on its way back";
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kOperationEnabled);
  EXPECT_EQ(rig.cia(0).error_code(), 0u);
  EXPECT_LE(ticks, 8);
  EXPECT_EQ(st, BusStatus::kOk);

  // Again, but the drive reboots on its way (a power cycle: boot-up, pre-operational, its
  // configuration gone): reported at once.
  rig.drives->raise_fault(1, 0x3210, fake_now());
  rig.tick(s, tau);
  ASSERT_EQ(s.drive_fault[1], 0x3210u);
  EXPECT_TRUE(rig.bus->request_fault_reset());
  EXPECT_TRUE(rig.drives->power_cycle(1, fake_now()));
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_NE(s.drive_fault[1], 0u);
  EXPECT_EQ(s.drive_fault[0], 0u);
}

// The host's heartbeat (50 ms) reaches the drive's consumer; the drive's own (1017h = 100 ms)
// (the first one 100 ms after its boot-up) is muted by the injection for 0.35 s from 0.15 s
// after the start-up SYNC, then produced again.
TEST(SocketCanBus, HostHeartbeatAndDriveHeartbeatMonitoring) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.host_heartbeat_period_s = 0.05;
  Rig rig(o, [](DriveSide& d) {
    d.settings.faults.mute_heartbeat_joint = 0;
    d.settings.faults.mute_heartbeat_after_s = 0.15;
    d.settings.faults.mute_heartbeat_for_s = 0.35;
  });
  rig.bus->start();
  freeze_clock();  // from here on the ticks are exactly 1 ms apart
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  const std::uint64_t before = rig.cia(0).counters().heartbeats_received;
  const std::uint64_t drive_before = rig.cia(0).counters().heartbeats;
  for (int k = 0; k < 100; ++k) rig.tick(s, tau, 1.0);  // 100 ms
  const std::uint64_t produced = rig.cia(0).counters().heartbeats_received - before;
  EXPECT_GE(produced, 2u);
  EXPECT_LE(produced, 3u);
  EXPECT_EQ(rig.cia(0).counters().heartbeats - drive_before, 1u);  // 100 ms after boot-up
  EXPECT_EQ(s.drive_fault[0], 0u);
  // No heartbeat from the drive for longer than 2.5 x 100 ms; its TPDOs still come.
  const std::uint64_t tpdos = rig.cia(0).counters().tpdos;
  for (int k = 0; k < 300; ++k) rig.tick(s, tau, 1.0);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultHeartbeatLost);
  EXPECT_EQ(rig.cia(0).counters().tpdos - tpdos, 2 * 300u);  // TPDO1 and TPDO2 at each SYNC
  EXPECT_TRUE(rig.cia(0).heartbeat_muted());
  // The mute ends 0.5 s after the start-up SYNC (100 ticks on): that tick has the heartbeat.
  int k = 0;
  for (; k < 150 && rig.tick(s, tau, 1.0) != BusStatus::kOk; ++k) {
  }
  EXPECT_FALSE(rig.cia(0).heartbeat_muted());
  EXPECT_GE(k, 98);
  EXPECT_LE(k, 100);
  EXPECT_EQ(s.drive_fault[0], 0u);
  // Pre-operational (PDOs stop; a second NMT master commands it), shown by the next heartbeat.
  rig.from_another_node(canopen::encode_nmt(canopen::NmtCommand::kEnterPreOperational, 1));
  EXPECT_EQ(rig.cia(0).nmt_state(), canopen::NmtState::kPreOperational);
  for (k = 0; k < 150 && s.drive_fault[0] != kDriveFaultNotOperational; ++k) rig.tick(s, tau);
  EXPECT_LE(k, 101);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultNotOperational);
  // And then a boot-up message (the drive restarted: a power cycle).
  EXPECT_TRUE(rig.drives->power_cycle(0, fake_now()));
  rig.tick(s, tau);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultRestarted);
}

TEST(SocketCanBus, MalformedFramesAreCountedAndIgnored) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  Rig rig(o, [](DriveSide& d) { d.q0[0] = 1000 / kCountsPerJointRev * 2 * kPi; });
  rig.bus->start();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  rig.tick(s, tau);
  const double q = s.q[0];
  EXPECT_NEAR(q, 1000 / kCountsPerJointRev * 2 * kPi, 1e-12);
  const auto before = rig.bus->counters().malformed_frames;
  rig.inject(literal(0x181, {0x37, 0x02, 0xFF, 0xFF, 0xFF}));     // TPDO1, wrong DLC
  rig.inject(literal(0x123, {1, 2, 3}));                          // unknown identifier
  rig.inject(literal(0x581, {0xE0, 0x41, 0x60, 0, 0, 0, 0, 0}));  // bad SDO specifier
  rig.inject(literal(0x081, {0x10, 0x23}));                       // EMCY, wrong DLC
  rig.inject(literal(0x701, {0x85}));                             // heartbeat, bad state
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);  // the real TPDOs of the tick still arrived
  EXPECT_EQ(rig.bus->counters().malformed_frames - before, 5u);
  EXPECT_DOUBLE_EQ(s.q[0], q);
  EXPECT_EQ(s.drive_fault[0], 0u);
}

// The joint turns at 1 rev/s (40960 counts/s); the host derives the velocity from the positions
// of two TPDOs and their receive stamps (the clock frozen: 2 ms between SYNCs).
TEST(SocketCanBus, VelocityDerivedFromPositionWithMinimalLayout) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.pdo = cia402::PdoLayout::minimal();
  Rig rig(o, [](DriveSide& d) { d.dq0[0] = 2 * kPi; });
  rig.bus->start();
  freeze_clock();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  rig.tick(s, tau, 2.0);  // the start-up SYNC's TPDO
  const std::int32_t p1 = rig.cia(0).position_actual();
  rig.tick(s, tau, 2.0);
  const std::int64_t t1 = s.stamp_ns[0];
  EXPECT_NEAR(s.q[0], p1 / kCountsPerJointRev * 2 * kPi, 1e-12);
  const std::int32_t p2 = rig.cia(0).position_actual();
  EXPECT_EQ(rig.tick(s, tau, 2.0), BusStatus::kOk);
  const std::int64_t t2 = s.stamp_ns[0];
  EXPECT_NEAR(static_cast<double>(t2 - t1), 2e6, 2e4);
  EXPECT_NEAR(p2 - p1, 81.92, 1.0);  // 2 ms of 40960 counts/s
  EXPECT_NEAR(s.dq[0], (p2 - p1) / kCountsPerJointRev * 2 * kPi / ((t2 - t1) * 1e-9), 1e-9);
  EXPECT_TRUE(std::isnan(s.tau[0]));  // not mapped
  // The TPDO of the last write, then none: partial feedback, stamp unchanged.
  advance_ms(2.0);
  EXPECT_EQ(rig.bus->read(s), BusStatus::kOk);
  const std::int64_t t3 = s.stamp_ns[0];
  EXPECT_GT(t3, t2);
  EXPECT_EQ(rig.bus->read(s), BusStatus::kPartialFeedback);
  EXPECT_EQ(s.stamp_ns[0], t3);
  // Two SYNCs, so two position TPDOs, in one drain: the older one was late.
  rig.bus->write(tau);
  advance_ms(1.0);
  rig.bus->write(tau);
  rig.bus->read(s);
  EXPECT_GE(rig.bus->counters().late_replies, 1u);
}

// The actuator turns at 25 rad/s and more (2 N·m on 0.5 kg·m²) from 12 rad: past the reply's
// +12.5 rad wrap within the first ticks, 20 rad further after 0.8 s.
TEST(SocketCanBus, MitUnwrapsAcrossTheRange) {
  SocketCanBus::Options o;
  o.joints = {mit_joint("w", 5, "can0")};
  Rig rig(o,
          [](DriveSide& d) {
            d.q0[0] = 12.0;
            d.dq0[0] = 25.0;
          },
          {"can0"});
  rig.bus->start();
  freeze_clock();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(1, 2.0);
  double reported = 0.0;  // what the reply the last read drained carried
  for (int k = 0; k < 200; ++k) {
    reported = rig.mit(0).reported_position_rad();
    rig.tick(s, tau, 4.0);
  }
  EXPECT_GT(reported, 32.0);
  EXPECT_NEAR(s.q[0], reported, 2 * 25.0 / 65535);
  EXPECT_NEAR(rig.mit(0).torque_Nm(), 2.0, 36.0 / 4095);
}

TEST(SocketCanBus, MitSilentMotorIsNamed) {
  SocketCanBus::Options o;
  o.joints = {mit_joint("w", 5, "can0")};
  Rig rig(o,
          [](DriveSide& d) {
            d.settings.faults.silent_joint = 0;
            d.settings.faults.silent_from_power_on = true;
          },
          {"can0"});
  EXPECT_THAT([&] { rig.bus->start(); },
              ::testing::ThrowsMessage<HalError>(
                  HasSubstr("joint 'w' (MIT motor 5 on can0): no reply to enter motor mode")));
}

TEST(SocketCanBus, StopZeroesTorqueDisablesAndIsSafeTwice) {
  Rig rig(two_cia_one_mit());
  rig.bus->start();
  JointState s(3);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(3, 3.0);
  rig.tick(s, tau);
  EXPECT_NE(rig.cia(0).applied_torque_per_mille(), 0);
  rig.bus->stop();
  for (std::size_t k : {0u, 1u}) {
    EXPECT_EQ(rig.cia(k).power_state(), cia402::State::kReadyToSwitchOn) << k;
    EXPECT_EQ(rig.cia(k).target_torque(), 0) << k;
    EXPECT_EQ(rig.cia(k).applied_torque_per_mille(), 0) << k;
  }
  EXPECT_FALSE(rig.mit(2).motor_mode());
  // Zero within one step: the 12-bit code nearest below 0 N·m (truncating map, as pack_cmd).
  EXPECT_NEAR(rig.mit(2).torque_Nm(), 0.0, 36.0 / 4095);
  rig.bus->stop();
  EXPECT_EQ(rig.bus->read(s), BusStatus::kNotStarted);
  EXPECT_EQ(rig.bus->write(tau), BusStatus::kNotStarted);
  // And it starts again.
  rig.bus->start();
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kOperationEnabled);
}

TEST(SocketCanBus, BusAndSendErrors) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  Rig rig(o);
  rig.bus->start();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  rig.tick(s, tau);
  rig.link->fail_next_sends(1, can::TransportStatus::kWouldBlock);
  EXPECT_EQ(rig.bus->write(tau), BusStatus::kBusError);
  EXPECT_GT(rig.bus->counters().send_errors, 0u);
  can::CanFrame bus_off = literal(can::kErrBusOff, {0, 0, 0, 0, 0, 0, 0, 0});
  bus_off.flags = can::kErrorFrame;
  rig.link->inject(bus_off);
  EXPECT_EQ(rig.bus->read(s), BusStatus::kBusError);
  EXPECT_EQ(rig.bus->counters().bus_errors, 1u);
  EXPECT_EQ(rig.bus->link_state(0), can::LinkState::kBusOff);
  Eigen::VectorXd wrong(2);
  wrong.setZero();
  EXPECT_EQ(rig.bus->write(wrong), BusStatus::kBusError);
  JointState wrong_state(3);
  EXPECT_EQ(rig.bus->read(wrong_state), BusStatus::kBusError);
}

TEST(SocketCanBus, BusLoadThatDoesNotFitRefusesToStart) {
  SocketCanBus::Options o;
  for (std::uint8_t n = 1; n <= 6; ++n) o.joints.push_back(cia_joint("j", n));
  const BusPlan plan = plan_bus(o);
  ASSERT_EQ(plan.interfaces.size(), 1u);
  EXPECT_FALSE(plan.interfaces[0].load.ok);
  Rig rig(o);
  EXPECT_THAT([&] { rig.bus->start(); },
              ::testing::ThrowsMessage<HalError>(HasSubstr("does not fit")));
  // Half the rate fits.
  o.loop_rate_hz = 250;
  EXPECT_TRUE(plan_bus(o).interfaces[0].load.ok);
}

TEST(SocketCanBus, ConfigurationErrorsNameTheJoint) {
  const auto refuses = [](SocketCanBus::Options o, const std::string& needle) {
    EXPECT_THAT(
        [&] {
          SocketCanBus bus(std::move(o), std::make_unique<can::MemoryTransport>(
                                             can::MemoryTransport::Options{{"can0", "can1"}, 16}));
        },
        ::testing::ThrowsMessage<HalError>(HasSubstr(needle)))
        << "accepted: " << needle;
  };
  SocketCanBus::Options o;
  refuses(o, "no joints");
  o.joints = {cia_joint("a", 1), cia_joint("b", 1)};
  refuses(o, "used by joint 'a' (node 1 on can0)");
  o.joints = {cia_joint("a", 127)};
  refuses(o, "host_node_id");
  o.joints = {cia_joint("a", 1), mit_joint("m", 3, "can0")};
  refuses(o, "NMT command");
  o.joints = {cia_joint("a", 0)};
  refuses(o, "node-ID must be 1..127");
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.pdo.rpdos[0].entries.pop_back();  // no target torque
  refuses(o, "target torque");
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.pdo.tpdos[0].entries[1].offset = 1;  // overlap
  refuses(o, "joint 'a' (node 1 on can0): TPDO1 of node 1: position_actual overlaps");
  o.joints = {cia_joint("a", 1)};
  o.host_heartbeat_period_s = 0;
  refuses(o, "host_heartbeat_timeout_s");
  o = {};
  o.joints = {cia_joint("a", 1)};
  o.joints[0].units.gear_ratio = 0;
  refuses(o, "joint 'a' (node 1 on can0): units: gear_ratio");
  o.joints = {mit_joint("m", 3)};
  o.joints[0].mit.ranges.t_max_Nm = -20;
  refuses(o, "MIT range torque");
  o.joints = {cia_joint("a", 1, "can7")};
  refuses(o, "no interface 'can7'");
}

// Power off and on through the RPDO (request_power): "disable operation" 0007h (transition 5)
// with zero torque, the drive in Switched on reported as no fault; then the power state machine
// back to Operation enabled with no torque on the way but the law's torque in the very RPDO that
// enables operation, so that the drive applies it from its first tick in Operation enabled (a
// zero there would drop a gravity-loaded arm for a tick or two). 605Ah / 605Ch are written at start
// as configured (values other than the drive's power-on 2 and 1, so that they show), with the bytes
// of an expedited 2-byte download (CiA 301: 2Bh, index LE, sub); a joint without them gets
// neither write.
TEST(SocketCanBus, PowerOffDisablesOperationAndPowerOnEnablesAgain) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  o.joints[0].cia402.quick_stop_option_code = 1;
  o.joints[0].cia402.disable_operation_option_code = 0;
  Rig rig(o);
  EXPECT_FALSE(rig.bus->request_power(false));  // not started
  rig.bus->start();
  EXPECT_EQ(rig.cia(0).quick_stop_option_code(), 1);
  EXPECT_EQ(rig.cia(0).disable_operation_option_code(), 0);
  EXPECT_TRUE(test_support::same_frame(
      canopen::encode_sdo_request(1, canopen::sdo_download(0x605C, 0, 0, 2)),
      literal(0x601, {0x2B, 0x5C, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00})));
  EXPECT_EQ(rig.cia(1).quick_stop_option_code(), 2) << "not configured";
  EXPECT_EQ(rig.cia(1).disable_operation_option_code(), 1) << "not configured";
  // The same start-up otherwise: drive 1 got exactly the two writes more.
  EXPECT_EQ(rig.cia(0).counters().sdo_requests, rig.cia(1).counters().sdo_requests + 2);

  JointState s(2);
  const Eigen::VectorXd tau = Eigen::Vector2d(0.5, 0.5);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  test::NoAllocationScope scope;
  EXPECT_TRUE(rig.bus->request_power(false));
  for (int t = 0; t < 5; ++t) {
    EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk) << "tick " << t;
    EXPECT_EQ(s.drive_fault[0], 0u);
    EXPECT_EQ(rig.cia(0).applied_torque_per_mille(), 0) << "no torque while unpowered";
  }
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kSwitchedOn);
  EXPECT_EQ(rig.cia(1).power_state(), cia402::State::kSwitchedOn);
  EXPECT_TRUE(rig.bus->request_power(true));
  int ticks = 0;
  for (; ticks < 10 && rig.cia(0).applied_torque_per_mille() == 0; ++ticks) {
    EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk) << "tick " << ticks;
    EXPECT_EQ(s.drive_fault[0], 0u);
    // Never in Operation enabled without the law's torque.
    if (rig.cia(0).power_state() == cia402::State::kOperationEnabled) {
      EXPECT_NE(rig.cia(0).applied_torque_per_mille(), 0) << "tick " << ticks;
    }
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(rig.cia(0).power_state(), cia402::State::kOperationEnabled);
  EXPECT_LE(ticks, 4);
  EXPECT_NE(rig.cia(0).applied_torque_per_mille(), 0);

  // A drive in Fault is not walked back by a power-on (that takes `reset`): reported at once.
  EXPECT_TRUE(rig.bus->request_power(false));
  rig.tick(s, tau);
  rig.drives->raise_fault(1, 0x2310, fake_now());
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_TRUE(rig.bus->request_power(true));
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[1], 0x2310u);
}

TEST(SocketCanBus, AnMitJointCannotLeavePowerThroughBrakes) {
  Rig rig(two_cia_one_mit());
  rig.bus->start();
  EXPECT_FALSE(rig.bus->request_power(false));
}

}  // namespace
}  // namespace ctracc::hal

namespace ctracc::hal {
namespace {

// The kernel's view of the interfaces at start (a reader standing in for rtnetlink): a bit rate
// other than the configured one refuses the start, naming both and the command that sets it; a
// controller in bus-off too; vcan's missing bit timing is said, not refused.
TEST(SocketCanBus, InterfaceBitRateAndStateAreCheckedAtStart) {
  const auto with_reader = [](std::uint32_t bitrate, const char* state, bool timing) {
    SocketCanBus::Options o;
    o.joints = {cia_joint("a", 1)};
    o.interfaces = {{"can0", 1e6, false}};
    o.interface_reader = [=](const std::string& name) {
      can::CanInterfaceInfo i;
      i.name = name;
      i.bittiming_known = timing;
      i.bitrate_bps = bitrate;
      i.sample_point_permille = 875;
      i.state_known = true;
      i.state = state;
      i.counters_known = true;
      i.tx_errors = 3;
      return i;
    };
    return o;
  };
  {
    Rig rig(with_reader(500000, "error-active", true));
    EXPECT_THAT([&] { rig.bus->start(); },
                ::testing::ThrowsMessage<HalError>(::testing::StrEq(
                    "SocketCAN bus: can0 runs at 500000 bit/s, but hal.socketcan.interfaces gives "
                    "bitrate_bps 1000000 (set it with `ip link set can0 type can bitrate "
                    "1000000`; the daemon does not change the interface)")))
        << "started at the wrong bit rate";
    EXPECT_TRUE(rig.link->sent().empty()) << "nothing sent before the check";
  }
  {
    Rig rig(with_reader(1000000, "bus-off", true));
    EXPECT_THAT([&] { rig.bus->start(); }, ::testing::ThrowsMessage<HalError>(
                                               HasSubstr("can0: the CAN controller is bus-off")))
        << "started on a bus-off controller";
  }
  {
    Rig rig(with_reader(1000000, "error-active", true));
    rig.bus->start();
    const std::vector<std::string> lines = rig.bus->describe();
    ASSERT_GE(lines.size(), 2u);
    EXPECT_EQ(lines[1],
              "can0: 1000000 bit/s (sample point 87.5 %), error-active, tx errors 3, rx errors 0");
    EXPECT_EQ(rig.bus->link_report(), std::vector<std::string>{lines[1]});
  }
  {
    Rig rig(with_reader(0, "error-active", false));  // vcan: no bit timing
    rig.bus->start();
    EXPECT_EQ(rig.bus->describe()[1],
              "can0: no bit timing (a virtual interface, e.g. vcan, has none), error-active, tx "
              "errors 3, rx errors 0");
  }
  // An in-memory bus without a reader has no kernel interfaces to report.
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  Rig rig(o);
  rig.bus->start();
  EXPECT_TRUE(rig.bus->link_report().empty());
}

}  // namespace
}  // namespace ctracc::hal
