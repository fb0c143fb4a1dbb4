// SocketCanBus against scripted drives on an in-memory transport: the CiA 402 start-up sequence
// (NMT, SDO configuration, PDO mapping, power state machine), per-tick frames, feedback in SI
// units, EMCY / statusword / heartbeat faults, malformed frames, MIT actuators, stop, the
// configuration errors, and no allocation in read()/write().
#include "ctracc/hal/socketcan_bus.hpp"

#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include "allocation_counter.hpp"
#include "codec_test_support.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "fake_drives.hpp"

namespace ctracc::hal {
namespace {

using test_support::FakeBus;
using test_support::FakeCia402Drive;
using test_support::FakeMitMotor;
using test_support::literal;
namespace ds = protocol::cia402;
namespace co = protocol::canopen;

constexpr double kPi = std::numbers::pi;

// The bus's clock: CLOCK_MONOTONIC plus an offset the test advances (time still flows, so the
// start-up timeouts expire as on a real bus).
std::atomic<std::int64_t> g_offset{0};
std::int64_t fake_now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec + g_offset.load();
}
void advance_ms(double ms) {
  g_offset += static_cast<std::int64_t>(ms * 1e6);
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

// A bus with its fake drives; the transport is owned by the bus, `link` observes it.
struct Rig {
  FakeBus fake{&fake_now};
  can::MemoryTransport* link = nullptr;
  std::unique_ptr<SocketCanBus> bus;

  explicit Rig(SocketCanBus::Options o, std::vector<std::string> ifaces = {"can0", "can1"}) {
    o.response_timeout_s = 0.05;
    auto t = std::make_unique<can::MemoryTransport>(can::MemoryTransport::Options{ifaces, 4096});
    link = t.get();
    link->set_peer(&fake);
    fake.set_link(link);
    bus = std::make_unique<SocketCanBus>(std::move(o), std::move(t), &fake_now);
  }
  FakeCia402Drive& add_drive(std::uint8_t node, std::uint8_t iface = 0) {
    FakeCia402Drive d;
    d.node = node;
    d.iface = iface;
    fake.drives.push_back(std::move(d));
    return fake.drives.back();
  }
  FakeMitMotor& add_motor(std::uint8_t id, std::uint8_t iface = 1) {
    FakeMitMotor m;
    m.id = id;
    m.iface = iface;
    fake.motors.push_back(m);
    return fake.motors.back();
  }
  // One tick: advance time, read, write.
  BusStatus tick(JointState& s, const Eigen::VectorXd& tau, double dt_ms = 1.0) {
    advance_ms(dt_ms);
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

TEST(SocketCanBus, StartConfiguresAndEnablesEveryDrive) {
  Rig rig(two_cia_one_mit());
  rig.add_drive(1);
  rig.add_drive(2).rated_mNm = 1500;
  rig.add_motor(3);
  rig.bus->start();

  for (const FakeCia402Drive& d : rig.fake.drives) {
    EXPECT_EQ(d.sm.state(), ds::State::kOperationEnabled) << int(d.node);
    EXPECT_EQ(d.nmt, co::NmtState::kOperational);
    EXPECT_EQ(d.mode, 10);
    EXPECT_EQ(d.producer_ms, 100);
    EXPECT_EQ(d.consumer[0], 0x007F012Cu);  // host node 127, 300 ms
    EXPECT_GT(d.host_heartbeats, 0);        // produced while starting
    // The TPDO1 mapping went out exactly as the CiA 301 procedure says.
    const auto seq = ds::pdo_configuration_sdos(ds::make_pdo_map(d.layout.tpdos[0], true, d.node));
    std::size_t matched = 0;
    for (const auto& w : d.writes) {
      if (matched < seq.size() && w.index == seq[matched].index &&
          w.subindex == seq[matched].subindex && w.value == seq[matched].value) {
        ++matched;
      }
    }
    EXPECT_EQ(matched, seq.size()) << int(d.node);
  }
  EXPECT_TRUE(rig.fake.motors[0].motor_mode);
  EXPECT_DOUBLE_EQ(rig.bus->rated_torque_Nm(0), 2.0);
  EXPECT_DOUBLE_EQ(rig.bus->rated_torque_Nm(1), 1.5);
  const auto lines = rig.bus->describe();
  ASSERT_GE(lines.size(), 5u);
  EXPECT_NE(lines[0].find("can0"), std::string::npos);
  EXPECT_NE(lines[2].find("TPDO2"), std::string::npos);
}

TEST(SocketCanBus, TicksCarryTorqueOutAndFeedbackInSIUnits) {
  Rig rig(two_cia_one_mit());
  FakeCia402Drive& d1 = rig.add_drive(1);
  FakeCia402Drive& d2 = rig.add_drive(2);
  FakeMitMotor& m3 = rig.add_motor(3);
  d1.position = 4096 * 10 / 4;  // a quarter joint revolution
  d2.position = -2048;
  d1.velocity = 4096;      // one motor rev/s
  d1.torque_actual = 250;  // per mille of 2 N·m, times gear 10
  m3.position_rad = 1.25;
  m3.velocity_rad_s = -3.0;
  rig.bus->start();

  JointState s(3);
  Eigen::VectorXd tau(3);
  tau << 4.0, -3.0, 1.0;
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);  // feedback of the start-up SYNC
  EXPECT_NEAR(s.q[0], kPi / 2, 1e-12);
  EXPECT_NEAR(s.q[1], -(-2048.0 / 4096 * 2 * kPi / 10) + 0.5, 1e-12);
  EXPECT_NEAR(s.dq[0], 2 * kPi / 10, 1e-12);
  EXPECT_NEAR(s.tau[0], 0.25 * 2.0 * 10, 1e-12);
  EXPECT_NEAR(s.q[2], 1.25 / 2, 25.0 / 65535);
  EXPECT_NEAR(s.dq[2], -1.5, 130.0 / 4095);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_GT(s.stamp_ns[k], 0) << k;
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(s.drive_fault[k], 0u) << k;

  // The write of that tick: 4 N·m = 4 / (10 * 2 N·m) = 200 per mille; -3 N·m reversed = +150.
  EXPECT_EQ(d1.target_torque, 200);
  EXPECT_EQ(d2.target_torque, 150);
  EXPECT_EQ(d1.last_rpdo_controlword, ds::cw::kEnableOperation);
  EXPECT_NEAR(m3.torque_cmd_Nm, 0.5, 36.0 / 4095);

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
  rig.add_drive(1);
  rig.add_drive(2);
  rig.add_motor(3);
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
  Rig rig(o);
  rig.add_drive(1);
  rig.add_drive(2).silent = true;
  try {
    rig.bus->start();
    FAIL() << "started with a silent node";
  } catch (const HalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("joint 'b' (node 2 on can0)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1000h:00"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no answer within 0.05 s"), std::string::npos) << msg;
  }
  // Node 1 had been enabled; the failed start took it back (shutdown: transition 8 at the SYNC).
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kReadyToSwitchOn);
  JointState s(2);
  EXPECT_EQ(rig.bus->read(s), BusStatus::kNotStarted);
}

TEST(SocketCanBus, SdoAbortIsReportedWithItsCode) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 4)};
  Rig rig(o);
  FakeCia402Drive& d = rig.add_drive(4);
  d.abort_index = 0x6060;
  d.abort_code = 0x06090030;
  try {
    rig.bus->start();
    FAIL();
  } catch (const HalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("node 4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("6060h:00 = 10"), std::string::npos) << msg;
    EXPECT_NE(msg.find("06090030h"), std::string::npos) << msg;
    EXPECT_NE(msg.find("invalid value"), std::string::npos) << msg;
  }
}

TEST(SocketCanBus, WrongDeviceTypeAndModeDisplay) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  {
    Rig rig(o);
    rig.add_drive(1).device_type = 0x00000191;  // profile 401 (I/O module)
    EXPECT_THROW(rig.bus->start(), HalError);
  }
  {
    Rig rig(o);
    rig.add_drive(1).ignore_mode_display = true;
    try {
      rig.bus->start();
      FAIL();
    } catch (const HalError& e) {
      EXPECT_NE(std::string(e.what()).find("6061h"), std::string::npos) << e.what();
    }
  }
}

TEST(SocketCanBus, FaultAtStartNeedsPermissionToReset) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  {
    Rig rig(o);
    FakeCia402Drive& d = rig.add_drive(1);
    d.sm.raise_fault();
    d.sm.fault_reaction_done();
    d.error_code = 0x3210;  // DC link over-voltage
    try {
      rig.bus->start();
      FAIL();
    } catch (const HalError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("Fault"), std::string::npos) << msg;
      EXPECT_NE(msg.find("3210h"), std::string::npos) << msg;
      EXPECT_NE(msg.find("fault_reset"), std::string::npos) << msg;
    }
  }
  o.joints[0].cia402.fault_reset = true;
  Rig rig(o);
  FakeCia402Drive& d = rig.add_drive(1);
  d.sm.raise_fault();
  d.sm.fault_reaction_done();
  rig.bus->start();
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kOperationEnabled);
}

TEST(SocketCanBus, MappingMismatchIsFoundAtStart) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.configure_pdos = false;  // trust the drive's stored mapping ...
  Rig rig(o);
  rig.add_drive(1).layout = ds::PdoLayout::compact();  // ... which is another one
  try {
    rig.bus->start();
    FAIL();
  } catch (const HalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("joint 'a' (node 1 on can0): no TPDO1 0x181"), std::string::npos) << msg;
    EXPECT_NE(msg.find("PDO mapping"), std::string::npos) << msg;
  }
  EXPECT_GT(rig.bus->counters().malformed_frames, 0u);  // the 8-byte TPDO1 was rejected
  for (const auto& w : rig.fake.drives[0].writes)
    EXPECT_FALSE(w.index >= 0x1400 && w.index <= 0x1A03);
}

TEST(SocketCanBus, ResetCommunicationWaitsForBootUp) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.reset_communication = true;
  Rig rig(o);
  rig.add_drive(1);
  rig.bus->start();
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kOperationEnabled);
  JointState s(1);
  EXPECT_EQ(rig.tick(s, Eigen::VectorXd::Zero(1)), BusStatus::kOk);  // the boot-up is not a fault
}

TEST(SocketCanBus, EmcyAndStatuswordFaultsReachJointState) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  Rig rig(o);
  rig.add_drive(1);
  rig.add_drive(2);
  rig.bus->start();
  JointState s(2);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(2);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);

  rig.fake.fault(rig.fake.drives[0], 0x2310);  // EMCY + statusword fault
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[0], 0x2310u);
  EXPECT_EQ(s.drive_fault[1], 0u);
  // The drive's torque is off once it is in Fault, whatever we send.
  EXPECT_EQ(rig.fake.drives[0].target_torque, 0);
  // EMCY "error reset" clears the code; the statusword still says Fault.
  rig.fake.emit(0, co::encode_emcy(1, co::EmcyMessage{}));
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultStatusword);
  // A drive that leaves Operation enabled without a fault (e.g. STO): reported too.
  rig.fake.drives[1].sm.apply_controlword(ds::cw::kQuickStop);
  rig.tick(s, tau);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[1], kDriveFaultNotEnabled);
}

TEST(SocketCanBus, FaultResetOnRequestWalksTheDriveBackAndARebootIsReportedAtOnce) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  Rig rig(o);
  rig.add_drive(1);
  rig.add_drive(2);
  EXPECT_FALSE(rig.bus->request_fault_reset());  // not started: nothing to reset
  rig.bus->start();
  JointState s(2);
  const Eigen::VectorXd tau = Eigen::Vector2d(0.5, 0.5);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  rig.fake.fault(rig.fake.drives[0], 0x2310);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  ASSERT_EQ(s.drive_fault[0], 0x2310u);

  // The scripted drive takes the controlwords of the RPDO: fault reset (its EMCY code stays
  // until an EMCY 0000h, which this fake does not send by itself), shutdown, switch on, enable.
  rig.fake.emit(0, co::encode_emcy(1, co::EmcyMessage{}));
  // The request and the recovery ticks run on the loop thread: nothing allocated.
  test::NoAllocationScope scope;
  EXPECT_TRUE(rig.bus->request_fault_reset());
  BusStatus st = BusStatus::kDriveFault;
  int ticks = 0;
  int reported = 0;
  for (; ticks < 20 && !(st == BusStatus::kOk && rig.fake.drives[0].target_torque != 0); ++ticks) {
    st = rig.tick(s, tau);
    if (s.drive_fault[0] != 0) ++reported;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(reported, 0) << "the old fault was reported while the drive was on its way back";
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kOperationEnabled);
  EXPECT_LE(ticks, 8);
  EXPECT_EQ(st, BusStatus::kOk);

  // Again, but the drive reboots on its way: its configuration is gone, reported at once.
  rig.fake.fault(rig.fake.drives[1], 0x3210);
  rig.tick(s, tau);
  ASSERT_EQ(s.drive_fault[1], 0x3210u);
  EXPECT_TRUE(rig.bus->request_fault_reset());
  rig.fake.heartbeat(rig.fake.drives[1], co::NmtState::kBootUp);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_NE(s.drive_fault[1], 0u);
  EXPECT_EQ(s.drive_fault[0], 0u);
}

TEST(SocketCanBus, HostHeartbeatAndDriveHeartbeatMonitoring) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.host_heartbeat_period_s = 0.05;
  Rig rig(o);
  FakeCia402Drive& d = rig.add_drive(1);
  d.mute_heartbeat = true;  // scripted by hand below
  rig.bus->start();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  const int before = rig.fake.drives[0].host_heartbeats;
  for (int k = 0; k < 100; ++k) {
    rig.tick(s, tau, 1.0);  // 100 ms
    if (k % 50 == 0) rig.fake.heartbeat(d, co::NmtState::kOperational);
  }
  const int produced = rig.fake.drives[0].host_heartbeats - before;
  EXPECT_GE(produced, 2);
  EXPECT_LE(produced, 3);
  EXPECT_EQ(s.drive_fault[0], 0u);
  // No heartbeat from the drive for longer than 2.5 x 100 ms.
  for (int k = 0; k < 300; ++k) rig.tick(s, tau, 1.0);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultHeartbeatLost);
  rig.fake.heartbeat(d, co::NmtState::kOperational);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  EXPECT_EQ(s.drive_fault[0], 0u);
  // Pre-operational (PDOs stop) and then a boot-up message (the drive restarted).
  rig.fake.heartbeat(d, co::NmtState::kPreOperational);
  rig.tick(s, tau);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultNotOperational);
  rig.fake.heartbeat(d, co::NmtState::kBootUp);
  rig.tick(s, tau);
  EXPECT_EQ(s.drive_fault[0], kDriveFaultRestarted);
}

TEST(SocketCanBus, MalformedFramesAreCountedAndIgnored) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  Rig rig(o);
  rig.add_drive(1).position = 1000;
  rig.bus->start();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  rig.tick(s, tau);
  const double q = s.q[0];
  const auto before = rig.bus->counters().malformed_frames;
  rig.fake.emit(0, literal(0x181, {0x37, 0x02, 0xFF, 0xFF, 0xFF}));     // TPDO1, wrong DLC
  rig.fake.emit(0, literal(0x123, {1, 2, 3}));                          // unknown identifier
  rig.fake.emit(0, literal(0x581, {0xE0, 0x41, 0x60, 0, 0, 0, 0, 0}));  // bad SDO specifier
  rig.fake.emit(0, literal(0x081, {0x10, 0x23}));                       // EMCY, wrong DLC
  rig.fake.emit(0, literal(0x701, {0x85}));                             // heartbeat, bad state
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);  // the real TPDOs of the tick still arrived
  EXPECT_EQ(rig.bus->counters().malformed_frames - before, 5u);
  EXPECT_DOUBLE_EQ(s.q[0], q);
  EXPECT_EQ(s.drive_fault[0], 0u);
}

TEST(SocketCanBus, VelocityDerivedFromPositionWithMinimalLayout) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  o.joints[0].cia402.pdo = ds::PdoLayout::minimal();
  Rig rig(o);
  rig.add_drive(1).layout = ds::PdoLayout::minimal();
  rig.bus->start();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
  rig.link->set_peer(nullptr);  // script the TPDOs by hand, with their receive stamps
  rig.bus->read(s);
  const auto tpdo = [&](std::int32_t pos, std::int64_t stamp) {
    can::CanFrame f = ds::encode_pdo(ds::make_pdo_map(ds::PdoLayout::minimal().tpdos[0], true, 1),
                                     ds::ObjectValues{0, 0, 0x0237, pos, 0, 0, 0, 0, 0});
    f.stamp_ns = stamp;
    rig.link->inject(f);
  };
  tpdo(0, 5'000'000'000);
  rig.bus->read(s);
  tpdo(4096, 5'002'000'000);  // one motor revolution in 2 ms: 0.1 joint rev = 0.2 pi rad
  EXPECT_EQ(rig.bus->read(s), BusStatus::kOk);
  EXPECT_NEAR(s.dq[0], 0.2 * kPi / 0.002, 1e-9);
  EXPECT_EQ(s.stamp_ns[0], 5'002'000'000);
  EXPECT_TRUE(std::isnan(s.tau[0]));  // not mapped
  // No TPDO this tick: partial feedback, stamp unchanged.
  EXPECT_EQ(rig.bus->read(s), BusStatus::kPartialFeedback);
  EXPECT_EQ(s.stamp_ns[0], 5'002'000'000);
  // Two position TPDOs in one drain: the older one was late.
  tpdo(4096, 5'003'000'000);
  tpdo(4096, 5'004'000'000);
  rig.bus->read(s);
  EXPECT_GE(rig.bus->counters().late_replies, 1u);
}

TEST(SocketCanBus, MitUnwrapsAcrossTheRange) {
  SocketCanBus::Options o;
  o.joints = {mit_joint("w", 5, "can0")};
  Rig rig(o, {"can0"});
  FakeMitMotor& m = rig.add_motor(5, 0);
  m.position_rad = 12.0;
  rig.bus->start();
  JointState s(1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(1, 2.0);
  for (int k = 0; k < 200; ++k) {
    rig.fake.motors[0].position_rad += 0.1;  // 20 rad further: past +12.5 rad
    rig.tick(s, tau);
  }
  EXPECT_NEAR(s.q[0], rig.fake.motors[0].position_rad - 0.1, 2 * 25.0 / 65535);
  EXPECT_NEAR(rig.fake.motors[0].torque_cmd_Nm, 2.0, 36.0 / 4095);
}

TEST(SocketCanBus, MitSilentMotorIsNamed) {
  SocketCanBus::Options o;
  o.joints = {mit_joint("w", 5, "can0")};
  Rig rig(o, {"can0"});
  rig.add_motor(5, 0).silent = true;
  try {
    rig.bus->start();
    FAIL();
  } catch (const HalError& e) {
    EXPECT_NE(
        std::string(e.what()).find("joint 'w' (MIT motor 5 on can0): no reply to enter motor mode"),
        std::string::npos)
        << e.what();
  }
}

TEST(SocketCanBus, StopZeroesTorqueDisablesAndIsSafeTwice) {
  Rig rig(two_cia_one_mit());
  rig.add_drive(1);
  rig.add_drive(2);
  rig.add_motor(3);
  rig.bus->start();
  JointState s(3);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(3, 3.0);
  rig.tick(s, tau);
  EXPECT_NE(rig.fake.drives[0].target_torque, 0);
  rig.bus->stop();
  for (const auto& d : rig.fake.drives) {
    EXPECT_EQ(d.sm.state(), ds::State::kReadyToSwitchOn);
    EXPECT_EQ(d.target_torque, 0);
  }
  EXPECT_FALSE(rig.fake.motors[0].motor_mode);
  // Zero within one step: the 12-bit code nearest below 0 N·m (truncating map, as pack_cmd).
  EXPECT_NEAR(rig.fake.motors[0].torque_cmd_Nm, 0.0, 36.0 / 4095);
  rig.bus->stop();
  EXPECT_EQ(rig.bus->read(s), BusStatus::kNotStarted);
  EXPECT_EQ(rig.bus->write(tau), BusStatus::kNotStarted);
  // And it starts again.
  rig.bus->start();
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kOperationEnabled);
}

TEST(SocketCanBus, BusAndSendErrors) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  Rig rig(o);
  rig.add_drive(1);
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
  for (std::uint8_t n = 1; n <= 6; ++n) rig.add_drive(n);
  try {
    rig.bus->start();
    FAIL();
  } catch (const HalError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos) << e.what();
  }
  // Half the rate fits.
  o.loop_rate_hz = 250;
  EXPECT_TRUE(plan_bus(o).interfaces[0].load.ok);
}

TEST(SocketCanBus, ConfigurationErrorsNameTheJoint) {
  const auto refuses = [](SocketCanBus::Options o, const std::string& needle) {
    try {
      SocketCanBus bus(std::move(o), std::make_unique<can::MemoryTransport>(
                                         can::MemoryTransport::Options{{"can0", "can1"}, 16}));
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const HalError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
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
// back to Operation enabled with no torque on the way. 605Ah / 605Ch are written at start as
// configured, with the bytes of an expedited 2-byte download (CiA 301: 2Bh, index LE, sub).
TEST(SocketCanBus, PowerOffDisablesOperationAndPowerOnEnablesAgain) {
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1), cia_joint("b", 2)};
  o.joints[0].cia402.quick_stop_option_code = 2;
  o.joints[0].cia402.disable_operation_option_code = 1;
  Rig rig(o);
  rig.add_drive(1);
  rig.add_drive(2);
  EXPECT_FALSE(rig.bus->request_power(false));  // not started
  rig.bus->start();
  const auto& writes = rig.fake.drives[0].writes;
  const auto written = [&](std::uint16_t index) {
    for (const auto& w : writes)
      if (w.index == index) return static_cast<long>(w.value);
    return -1L;
  };
  EXPECT_EQ(written(0x605A), 2);
  EXPECT_EQ(written(0x605C), 1);
  EXPECT_TRUE(
      test_support::same_frame(co::encode_sdo_request(1, co::sdo_download(0x605C, 0, 1, 2)),
                               literal(0x601, {0x2B, 0x5C, 0x60, 0x00, 0x01, 0x00, 0x00, 0x00})));
  for (const auto& w : rig.fake.drives[1].writes) EXPECT_NE(w.index, 0x605C) << "not configured";

  JointState s(2);
  const Eigen::VectorXd tau = Eigen::Vector2d(0.5, 0.5);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk);
  test::NoAllocationScope scope;
  EXPECT_TRUE(rig.bus->request_power(false));
  for (int t = 0; t < 5; ++t) {
    EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk) << "tick " << t;
    EXPECT_EQ(s.drive_fault[0], 0u);
    EXPECT_EQ(rig.fake.drives[0].target_torque, 0) << "no torque while unpowered";
  }
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kSwitchedOn);
  EXPECT_EQ(rig.fake.drives[1].sm.state(), ds::State::kSwitchedOn);
  EXPECT_TRUE(rig.bus->request_power(true));
  int ticks = 0;
  for (; ticks < 10 && rig.fake.drives[0].target_torque == 0; ++ticks) {
    EXPECT_EQ(rig.tick(s, tau), BusStatus::kOk) << "tick " << ticks;
    EXPECT_EQ(s.drive_fault[0], 0u);
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(rig.fake.drives[0].sm.state(), ds::State::kOperationEnabled);
  EXPECT_LE(ticks, 4);
  EXPECT_NE(rig.fake.drives[0].target_torque, 0);

  // A drive in Fault is not walked back by a power-on (that takes `reset`): reported at once.
  EXPECT_TRUE(rig.bus->request_power(false));
  rig.tick(s, tau);
  rig.fake.fault(rig.fake.drives[1], 0x2310);
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_TRUE(rig.bus->request_power(true));
  EXPECT_EQ(rig.tick(s, tau), BusStatus::kDriveFault);
  EXPECT_EQ(s.drive_fault[1], 0x2310u);
}

TEST(SocketCanBus, AnMitJointCannotLeavePowerThroughBrakes) {
  Rig rig(two_cia_one_mit());
  rig.add_drive(1);
  rig.add_drive(2);
  rig.add_motor(3);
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
    rig.add_drive(1);
    try {
      rig.bus->start();
      FAIL() << "started at the wrong bit rate";
    } catch (const HalError& e) {
      EXPECT_STREQ(e.what(),
                   "SocketCAN bus: can0 runs at 500000 bit/s, but hal.socketcan.interfaces gives "
                   "bitrate_bps 1000000 (set it with `ip link set can0 type can bitrate "
                   "1000000`; the daemon does not change the interface)");
    }
    EXPECT_TRUE(rig.link->sent().empty()) << "nothing sent before the check";
  }
  {
    Rig rig(with_reader(1000000, "bus-off", true));
    rig.add_drive(1);
    try {
      rig.bus->start();
      FAIL() << "started on a bus-off controller";
    } catch (const HalError& e) {
      EXPECT_NE(std::string(e.what()).find("can0: the CAN controller is bus-off"),
                std::string::npos)
          << e.what();
    }
  }
  {
    Rig rig(with_reader(1000000, "error-active", true));
    rig.add_drive(1);
    rig.bus->start();
    const std::vector<std::string> lines = rig.bus->describe();
    ASSERT_GE(lines.size(), 2u);
    EXPECT_EQ(lines[1],
              "can0: 1000000 bit/s (sample point 87.5 %), error-active, tx errors 3, rx errors 0");
    EXPECT_EQ(rig.bus->link_report(), std::vector<std::string>{lines[1]});
  }
  {
    Rig rig(with_reader(0, "error-active", false));  // vcan: no bit timing
    rig.add_drive(1);
    rig.bus->start();
    EXPECT_EQ(rig.bus->describe()[1],
              "can0: no bit timing (a virtual interface, e.g. vcan, has none), error-active, tx "
              "errors 3, rx errors 0");
  }
  // An in-memory bus without a reader has no kernel interfaces to report.
  SocketCanBus::Options o;
  o.joints = {cia_joint("a", 1)};
  Rig rig(o);
  rig.add_drive(1);
  rig.bus->start();
  EXPECT_TRUE(rig.bus->link_report().empty());
}

}  // namespace
}  // namespace ctracc::hal
