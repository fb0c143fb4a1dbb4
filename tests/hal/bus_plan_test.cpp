// plan_bus(): the dispatch table against the CAN-IDs of CiA 301's pre-defined connection set
// (TPDO1 180h + node, TPDO2 280h + node, EMCY 080h + node, SDO server 580h + node, heartbeat
// 700h + node) and the MIT master id, the receive filters, the worst-case bus load per
// interface as a closed form of the frame lengths, CAN-ID collisions naming both owners, and
// that SocketCanBus runs the very same plan.
#include "ctracc/hal/bus_plan.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <set>
#include <string>

#include "ctracc/hal/bus_load.hpp"
#include "ctracc/hal/can/memory_transport.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/hal/socketcan_bus.hpp"

namespace ctracc::hal {
namespace {

using ::testing::HasSubstr;

SocketCanJointOptions cia(const char* name, std::uint8_t node, const char* iface) {
  SocketCanJointOptions j;
  j.name = name;
  j.interface = iface;
  j.node_id = node;
  j.protocol = DriveProtocol::kCia402;
  j.units.counts_per_rev = 4096;
  return j;
}

SocketCanJointOptions mit(const char* name, std::uint8_t id, const char* iface) {
  SocketCanJointOptions j;
  j.name = name;
  j.interface = iface;
  j.node_id = id;
  j.protocol = DriveProtocol::kMit;
  return j;
}

// Joint 0: node 3, full layout, on can0. Joint 1: MIT motor 5 replying to 010h, on can1.
// Joint 2: node 4, compact layout, unnamed, on can0.
SocketCanBusOptions mixed() {
  SocketCanBusOptions o;
  o.joints = {cia("a", 3, "can0"), mit("m", 5, "can1"), cia("", 4, "can0")};
  o.joints[1].mit.master_id = 0x010;
  o.joints[2].cia402.pdo = protocol::cia402::PdoLayout::compact();
  return o;
}

void expect_entry(const InterfacePlan& ifc, std::uint32_t id, FrameKind kind, unsigned joint,
                  unsigned pdo = 0) {
  const DispatchEntry& e = ifc.by_id.at(id);
  EXPECT_EQ(e.kind, kind) << ifc.name << " id " << std::hex << id;
  EXPECT_EQ(e.joint, joint) << ifc.name << " id " << std::hex << id;
  EXPECT_EQ(e.pdo, pdo) << ifc.name << " id " << std::hex << id;
}

TEST(BusPlan, DispatchTableHoldsExactlyTheFramesTheDrivesSend) {
  const BusPlan p = plan_bus(mixed());
  ASSERT_EQ(p.interfaces.size(), 2u);
  ASSERT_EQ(p.joints.size(), 3u);
  const InterfacePlan& can0 = p.interfaces[0];
  const InterfacePlan& can1 = p.interfaces[1];
  EXPECT_EQ(can0.name, "can0");
  EXPECT_EQ(can1.name, "can1");
  EXPECT_EQ(p.joints[0].interface, 0u);
  EXPECT_EQ(p.joints[1].interface, 1u);
  EXPECT_EQ(p.joints[2].interface, 0u);
  EXPECT_EQ(p.joints[2].options.name, "joint3");
  EXPECT_EQ(p.joints[0].where, "joint 'a' (node 3 on can0)");
  EXPECT_EQ(p.joints[1].where, "joint 'm' (MIT motor 5 on can1)");

  expect_entry(can0, 0x183, FrameKind::kTpdo, 0, 0);
  expect_entry(can0, 0x283, FrameKind::kTpdo, 0, 1);
  expect_entry(can0, 0x083, FrameKind::kEmcy, 0);
  expect_entry(can0, 0x583, FrameKind::kSdoResponse, 0);
  expect_entry(can0, 0x703, FrameKind::kHeartbeat, 0);
  expect_entry(can0, 0x184, FrameKind::kTpdo, 2, 0);
  expect_entry(can0, 0x084, FrameKind::kEmcy, 2);
  expect_entry(can0, 0x584, FrameKind::kSdoResponse, 2);
  expect_entry(can0, 0x704, FrameKind::kHeartbeat, 2);
  // What the host itself sends is not received: RPDOs, SDO requests, SYNC, NMT, its heartbeat.
  for (std::uint32_t id : {0x203u, 0x603u, 0x080u, 0x000u, 0x77Fu, 0x284u}) {
    EXPECT_EQ(can0.by_id.at(id).kind, FrameKind::kNone) << std::hex << id;
  }
  const std::set<std::uint32_t> ids0(can0.receive_ids.begin(), can0.receive_ids.end());
  EXPECT_EQ(ids0, (std::set<std::uint32_t>{0x183, 0x283, 0x083, 0x583, 0x703, 0x184, 0x084, 0x584,
                                           0x704}));
  EXPECT_EQ(ids0.size(), can0.receive_ids.size());  // each filter once
  const auto used = std::count_if(can0.by_id.begin(), can0.by_id.end(), [](const DispatchEntry& e) {
    return e.kind != FrameKind::kNone;
  });
  EXPECT_EQ(static_cast<std::size_t>(used), ids0.size());
  EXPECT_TRUE(can0.has_cia402);

  expect_entry(can1, 0x010, FrameKind::kMitReply, 0);
  EXPECT_EQ(can1.receive_ids, (std::vector<std::uint32_t>{0x010}));
  EXPECT_FALSE(can1.has_cia402);
  for (int motor = 0; motor < 256; ++motor) {
    EXPECT_EQ(can1.mit_by_motor[motor], motor == 5 ? 1 : InterfacePlan::kNoMotor) << motor;
    EXPECT_EQ(can0.mit_by_motor[motor], InterfacePlan::kNoMotor) << motor;
  }

  EXPECT_TRUE(p.joints[0].velocity_mapped);
  EXPECT_TRUE(p.joints[0].torque_mapped);
  EXPECT_FALSE(p.joints[2].velocity_mapped);  // compact: velocity derived from position
  EXPECT_TRUE(p.joints[2].torque_mapped);
  EXPECT_DOUBLE_EQ(p.joints[0].heartbeat_timeout_s, 2.5 * 0.1);  // 2.5 x the 0.1 s default
  EXPECT_EQ(p.joints[0].rpdos.size(), 1u);
  EXPECT_EQ(p.joints[0].tpdos.size(), 2u);
  EXPECT_EQ(p.joints[0].tpdos[1].cob_id, 0x283u);
}

TEST(BusPlan, BusLoadIsTheSumOfWorstCaseFrameLengths) {
  const BusPlan p = plan_bus(mixed());
  const auto bits = [](unsigned bytes) { return double(classic_frame_bits_worst_case(bytes)); };
  // can0 at 1 kHz: joint a (RPDO 4 bytes, TPDO1 6, TPDO2 6, heartbeat 1 byte at 10 Hz), joint 3
  // (RPDO 4, TPDO1 8, heartbeat at 10 Hz), SYNC (0 bytes), host heartbeat (1 byte at 20 Hz).
  const double can0 = bits(4) + bits(6) + bits(6) + 0.01 * bits(1) + bits(4) + bits(8) +
                      0.01 * bits(1) + bits(0) + 0.02 * bits(1);
  EXPECT_NEAR(p.interfaces[0].load.load.bits_per_tick, can0, 1e-9);
  EXPECT_NEAR(can0, 612.6, 1e-9);  // 95 + 115 + 115 + 95 + 135 + 55 + 0.04 x 65
  EXPECT_NEAR(p.interfaces[0].load.load.frames_per_tick, 6.04, 1e-12);
  EXPECT_NEAR(p.interfaces[0].load.load.utilization, 612.6e-6 * 1000, 1e-9);
  EXPECT_TRUE(p.interfaces[0].load.ok);
  // can1: the MIT command (8 bytes) and its reply (6 bytes); no SYNC, no heartbeat.
  EXPECT_NEAR(p.interfaces[1].load.load.bits_per_tick, bits(8) + bits(6), 1e-9);

  // A slower bus that cannot carry it is reported in the plan, not thrown.
  SocketCanBusOptions slow = mixed();
  slow.interfaces = {{"can0", 500e3, false}};
  const BusPlan q = plan_bus(slow);
  EXPECT_FALSE(q.interfaces[0].load.ok);
  EXPECT_NEAR(q.interfaces[0].load.load.utilization, 2 * 0.6126, 1e-9);
  EXPECT_THAT(q.interfaces[0].load.message, HasSubstr("does not fit"));
  EXPECT_TRUE(q.interfaces[1].load.ok);
}

TEST(BusPlan, ACollisionNamesBothOwners) {
  // MIT motor 129 = 081h, the EMCY identifier of CANopen node 1 on the same interface.
  SocketCanBusOptions o;
  o.joints = {cia("a", 1, "can0"), mit("m", 129, "can0")};
  o.joints[1].mit.master_id = 0x010;
  EXPECT_THAT([&] { (void)plan_bus(o); },
              ::testing::ThrowsMessage<HalError>(::testing::StrEq(
                  "SocketCAN bus: CAN-ID 081h on can0 is used by joint 'a' (node 1 on can0) EMCY "
                  "and by joint 'm' (MIT motor 129 on can0) command")))
      << "accepted a CAN-ID collision";
  // On its own interface the same motor is fine.
  o.joints[1].interface = "can1";
  EXPECT_NO_THROW((void)plan_bus(o));
}

TEST(BusPlan, TheBusRunsThePlan) {
  const BusPlan p = plan_bus(mixed());
  SocketCanBus bus(mixed(), std::make_unique<can::MemoryTransport>(
                                can::MemoryTransport::Options{{"can1", "can0"}, 16}));
  ASSERT_EQ(bus.plan().interfaces.size(), p.interfaces.size());
  for (std::size_t i = 0; i < p.interfaces.size(); ++i) {
    EXPECT_EQ(bus.plan().interfaces[i].receive_ids, p.interfaces[i].receive_ids);
    EXPECT_EQ(bus.plan().interfaces[i].load.message, p.interfaces[i].load.message);
  }
  EXPECT_EQ(bus.interfaces(), (std::vector<std::string>{"can0", "can1"}));
  EXPECT_EQ(bus.dof(), 3u);
  const std::vector<std::string> lines = bus.describe();
  ASSERT_EQ(lines.size(), 5u);  // two interfaces, three joints
  EXPECT_EQ(lines[0], p.interfaces[0].load.message);
  EXPECT_EQ(lines[3], "joint 'm' (MIT motor 5 on can1): mit, replies to 010h");
}

}  // namespace
}  // namespace ctracc::hal
