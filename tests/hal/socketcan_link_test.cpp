// The real SocketCAN transport on vcan0: two sockets talking, receive filters, non-blocking drain,
// error frames injected on the virtual bus, kernel timestamps. Skips where vcan0 does not exist;
// with CTRACC_REQUIRE_VCAN=1 (the vcan VM harness) a missing vcan0 is a failure.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <net/if.h>
#include <time.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/hal/can/socketcan_transport.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/hal/socketcan_bus.hpp"
#include "ctracc/sim/plant_drives.hpp"
#include "emulated_drives.hpp"

namespace ctracc::hal::can {
namespace {

using ::testing::HasSubstr;

constexpr const char* kIface = "vcan0";

bool require_vcan() {
  const char* v = std::getenv("CTRACC_REQUIRE_VCAN");
  return v != nullptr && std::string(v) == "1";
}

#define REQUIRE_VCAN0()                                                                         \
  do {                                                                                          \
    if (::if_nametoindex(kIface) == 0) {                                                        \
      if (require_vcan()) FAIL() << "CTRACC_REQUIRE_VCAN=1 but interface vcan0 does not exist"; \
      GTEST_SKIP() << "vcan0 does not exist (ip link add dev vcan0 type vcan; ip link set "     \
                      "vcan0 up); set CTRACC_REQUIRE_VCAN=1 to make this a failure";            \
    }                                                                                           \
  } while (0)

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

SocketCanTransport::Options options(std::vector<IdFilter> filters = {}) {
  SocketCanTransport::Options o;
  o.interfaces = {{kIface, std::move(filters)}};
  return o;
}

// Drains `t` until `count` data frames arrived or a second passed.
std::vector<CanFrame> drain(SocketCanTransport& t, std::size_t count,
                            std::uint32_t* events = nullptr) {
  std::vector<CanFrame> got;
  std::array<CanFrame, 32> buf{};
  const std::int64_t deadline = now_ns() + 1'000'000'000;
  while (got.size() < count && now_ns() < deadline) {
    t.wait_readable(10'000'000);
    const ReceiveResult r = t.receive(buf);
    if (events != nullptr) *events |= r.events;
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.received));
  }
  return got;
}

TEST(SocketCanLink, SendAndReceiveBetweenTwoSockets) {
  REQUIRE_VCAN0();
  SocketCanTransport a(options()), b(options());
  EXPECT_EQ(b.interface_name(0), kIface);
  EXPECT_GT(b.receive_buffer_bytes(0), 0);

  std::array<CanFrame, 3> tx{
      make_frame(0x181, std::array<std::uint8_t, 6>{1, 2, 3, 4, 5, 6}),
      make_frame(0x1ABCDE, std::array<std::uint8_t, 8>{8, 7, 6, 5, 4, 3, 2, 1}),
      make_frame(0x080, std::array<std::uint8_t, 0>{})};
  tx[1].flags = kExtendedId;
  const std::int64_t before = now_ns();
  const SendResult s = a.send(tx);
  ASSERT_EQ(s.status, TransportStatus::kOk);
  ASSERT_EQ(s.sent, 3u);

  const std::vector<CanFrame> rx = drain(b, 3);
  ASSERT_EQ(rx.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(rx[i].id, tx[i].id) << i;
    EXPECT_EQ(rx[i].len, tx[i].len) << i;
    EXPECT_EQ(rx[i].flags, tx[i].flags) << i;
    for (std::size_t k = 0; k < tx[i].len; ++k) EXPECT_EQ(rx[i].data[k], tx[i].data[k]) << i;
    // Kernel timestamp mapped to CLOCK_MONOTONIC: between the send and now.
    EXPECT_GE(rx[i].stamp_ns, before - 2'000'000) << i;
    EXPECT_LE(rx[i].stamp_ns, now_ns() + 2'000'000) << i;
  }
  EXPECT_NE(b.timestamp_source(0), TimestampSource::kNone);
  EXPECT_EQ(a.counters(0).frames_sent, 3u);
  EXPECT_EQ(b.counters(0).frames_received, 3u);
  // The sender does not receive its own frames (CAN_RAW_RECV_OWN_MSGS off).
  std::array<CanFrame, 4> buf{};
  EXPECT_EQ(a.receive(buf).received, 0u);
}

TEST(SocketCanLink, FiltersPassOnlyConfiguredIdentifiers) {
  REQUIRE_VCAN0();
  SocketCanTransport a(options());
  SocketCanTransport b(options({{0x181, kStandardIdMask, false},
                                {0x581, kStandardIdMask, false},
                                {0x700, 0x780, false}}));  // 0x700..0x77F
  std::vector<CanFrame> tx;
  for (std::uint32_t id : {0x181u, 0x182u, 0x581u, 0x601u, 0x705u, 0x77Fu, 0x780u}) {
    tx.push_back(make_frame(id, std::array<std::uint8_t, 1>{static_cast<std::uint8_t>(id)}));
  }
  CanFrame ext = make_frame(0x181, std::array<std::uint8_t, 1>{0});
  ext.flags = kExtendedId;  // same number, 29-bit: must not pass an 11-bit filter
  tx.push_back(ext);
  CanFrame rtr = make_frame(0x181, std::array<std::uint8_t, 0>{});
  rtr.flags = kRemote;  // remote frame: excluded
  tx.push_back(rtr);
  ASSERT_EQ(a.send(tx).sent, tx.size());
  // Marker frame last so we know everything before it was delivered.
  const CanFrame marker = make_frame(0x581, std::array<std::uint8_t, 1>{0xEE});
  ASSERT_EQ(a.send(std::span<const CanFrame>(&marker, 1)).sent, 1u);
  const std::vector<CanFrame> rx = drain(b, 5);
  ASSERT_EQ(rx.size(), 5u);
  EXPECT_EQ(rx[0].id, 0x181u);
  EXPECT_EQ(rx[1].id, 0x581u);
  EXPECT_EQ(rx[2].id, 0x705u);
  EXPECT_EQ(rx[3].id, 0x77Fu);
  EXPECT_EQ(rx[4].id, 0x581u);
  EXPECT_EQ(rx[4].data[0], 0xEE);
  for (const CanFrame& f : rx) EXPECT_FALSE(f.is_extended() || f.is_remote());
}

TEST(SocketCanLink, NonBlockingDrainWithoutAllocation) {
  REQUIRE_VCAN0();
  SocketCanTransport a(options()), b(options());
  std::array<CanFrame, 16> buf{};
  {
    // Empty queue: returns at once with nothing.
    test::NoAllocationScope scope;
    const auto t0 = std::chrono::steady_clock::now();
    const ReceiveResult r = b.receive(buf);
    const auto dt = std::chrono::steady_clock::now() - t0;
    EXPECT_EQ(r.received, 0u);
    EXPECT_EQ(r.status, TransportStatus::kOk);
    EXPECT_LT(dt, std::chrono::milliseconds(20));
    EXPECT_EQ(scope.allocations(), 0u);
  }
  std::vector<CanFrame> tx;
  for (int i = 0; i < 100; ++i) {
    tx.push_back(make_frame(0x200 + static_cast<std::uint32_t>(i),
                            std::array<std::uint8_t, 2>{static_cast<std::uint8_t>(i), 0x55}));
  }
  {
    test::NoAllocationScope scope;
    const SendResult s = a.send(tx);  // one batch (batch_size 64 -> two sendmmsg calls)
    EXPECT_EQ(s.sent, tx.size());
    EXPECT_EQ(scope.allocations(), 0u);
  }
  b.wait_readable(100'000'000);
  std::size_t total = 0;
  int calls = 0;
  bool saw_more = false;
  {
    test::NoAllocationScope scope;
    for (; calls < 50 && total < tx.size(); ++calls) {
      const ReceiveResult r = b.receive(buf);
      for (std::size_t k = 0; k < r.received; ++k) {
        EXPECT_EQ(buf[k].id, 0x200 + total + k);
      }
      saw_more |= r.more;
      total += r.received;
      if (r.received == 0) break;
    }
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_EQ(total, tx.size());
  EXPECT_TRUE(saw_more);  // 16-frame span: the first calls stop with frames still queued
}

TEST(SocketCanLink, InjectedErrorFramesAreDecodedNotDelivered) {
  REQUIRE_VCAN0();
  // vcan passes frames with CAN_ERR_FLAG to sockets whose CAN_RAW_ERR_FILTER matches (this is how
  // can-utils' error simulators work); a real controller would generate them itself.
  SocketCanTransport a(options()), b(options());
  CanFrame bus_off = make_frame(kErrBusOff | kErrController,
                                std::array<std::uint8_t, 8>{0, kCtrlTxPassive, 0, 0, 0, 0, 0, 0});
  bus_off.flags = kErrorFrame;
  ASSERT_EQ(a.send(std::span<const CanFrame>(&bus_off, 1)).sent, 1u);
  const CanFrame data = make_frame(0x123, std::array<std::uint8_t, 1>{1});
  ASSERT_EQ(a.send(std::span<const CanFrame>(&data, 1)).sent, 1u);
  std::uint32_t events = 0;
  const std::vector<CanFrame> rx = drain(b, 1, &events);
  ASSERT_EQ(rx.size(), 1u);  // only the data frame is handed out
  EXPECT_EQ(rx[0].id, 0x123u);
  EXPECT_EQ(events, kEventBusOff | kEventErrorPassive);
  EXPECT_EQ(b.link_state(0), LinkState::kBusOff);
  EXPECT_EQ(b.counters(0).bus_off, 1u);
  std::array<CanFrame, 4> buf{};
  EXPECT_EQ(b.receive(buf).status, TransportStatus::kBusOff);

  CanFrame restarted = make_frame(kErrRestarted, std::array<std::uint8_t, 8>{});
  restarted.flags = kErrorFrame;
  ASSERT_EQ(a.send(std::span<const CanFrame>(&restarted, 1)).sent, 1u);
  const std::int64_t deadline = now_ns() + 1'000'000'000;
  while (b.link_state(0) != LinkState::kErrorActive && now_ns() < deadline) {
    b.wait_readable(10'000'000);
    b.receive(buf);
  }
  EXPECT_EQ(b.link_state(0), LinkState::kErrorActive);
  EXPECT_EQ(b.counters(0).restarted, 1u);
}

TEST(SocketCanLink, ErrorMaskZeroSuppressesErrorFrames) {
  REQUIRE_VCAN0();
  SocketCanTransport::Options quiet = options();
  quiet.error_mask = 0;
  SocketCanTransport a(options()), b(quiet);
  CanFrame bus_off = make_frame(kErrBusOff, std::array<std::uint8_t, 8>{});
  bus_off.flags = kErrorFrame;
  const CanFrame data = make_frame(0x124, std::array<std::uint8_t, 0>{});
  ASSERT_EQ(a.send(std::span<const CanFrame>(&bus_off, 1)).sent, 1u);
  ASSERT_EQ(a.send(std::span<const CanFrame>(&data, 1)).sent, 1u);
  const std::vector<CanFrame> rx = drain(b, 1);
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_EQ(b.counters(0).error_frames, 0u);
  EXPECT_EQ(b.link_state(0), LinkState::kErrorActive);
}

TEST(SocketCanLink, CanFdFramesWhenEnabled) {
  REQUIRE_VCAN0();
  SocketCanTransport::Options fd = options();
  fd.fd_frames = true;
  SocketCanTransport a(fd), b(fd);
  CanFrame f =
      make_frame(0x300, std::array<std::uint8_t, 12>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  f.flags = kFd | kBitRateSwitch;
  const SendResult s = a.send(std::span<const CanFrame>(&f, 1));
  if (s.status == TransportStatus::kIoError || s.status == TransportStatus::kInvalidFrame) {
    GTEST_SKIP() << "vcan0 does not carry CAN FD frames (ip link set vcan0 mtu 72)";
  }
  ASSERT_EQ(s.sent, 1u);
  const std::vector<CanFrame> rx = drain(b, 1);
  ASSERT_EQ(rx.size(), 1u);
  EXPECT_TRUE(rx[0].is_fd());
  EXPECT_EQ(rx[0].len, 12);
  EXPECT_EQ(rx[0].data[11], 12);
  EXPECT_TRUE((rx[0].flags & kBitRateSwitch) != 0);

  // A classic-only transport refuses FD frames without a system call.
  SocketCanTransport classic(options());
  EXPECT_EQ(classic.send(std::span<const CanFrame>(&f, 1)).status, TransportStatus::kInvalidFrame);
}

TEST(SocketCanLink, UnknownInterfaceIsAClearError) {
  REQUIRE_VCAN0();
  SocketCanTransport::Options o;
  o.interfaces = {{kIface, {}}, {"ctraccnx0", {}}};
  EXPECT_THAT([&] { SocketCanTransport t(o); },
              ::testing::ThrowsMessage<HalError>(HasSubstr("'ctraccnx0' does not exist")))
      << "opened a nonexistent interface";
}

// The emulated drives of ctracc-plantd (sim::PlantDrives around a coaxial plant, as in the bus
// unit tests), served from a second socket on vcan0 by a thread: the whole SocketCanBus path
// through the kernel (filters, batches, timestamps). The joints are so heavy (10^9 kg·m²) that
// the torques of the test move them by less than 10^-8 rad: the positions the drives report stay
// the initial ones to the count.
class VcanDrives {
 public:
  VcanDrives(std::vector<SocketCanJointOptions> joints, const Eigen::VectorXd& q0)
      : sock_(options()),
        drives_(hal::test_support::coaxial_plant(q0, Eigen::VectorXd::Zero(q0.size()), 1e9),
                plant_options(std::move(joints))) {
    drives_.power_on(now_ns());
  }
  ~VcanDrives() { stop(); }
  // Read only once stop() has returned.
  const sim::PlantDrives& drives() const { return drives_; }
  void run() {
    running_ = true;
    thread_ = std::thread([this] {
      std::array<CanFrame, 64> in{}, out{};
      while (running_) {
        sock_.wait_readable(1'000'000);
        const ReceiveResult r = sock_.receive(in);
        for (std::size_t k = 0; k < r.received; ++k) {
          in[k].interface = 0;
          drives_.on_frame(in[k], in[k].stamp_ns != 0 ? in[k].stamp_ns : now_ns());
        }
        const std::int64_t now = now_ns();
        drives_.poll(now);
        for (std::size_t n = drives_.take_due(now, out); n > 0; n = drives_.take_due(now, out))
          sock_.send(std::span<const CanFrame>(out.data(), n));
      }
    });
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

 private:
  static sim::PlantDrivesOptions plant_options(std::vector<SocketCanJointOptions> joints) {
    sim::PlantDrivesOptions o;
    o.joints = std::move(joints);
    o.interfaces = {kIface};
    o.settings.rated_torque_Nm.assign(o.joints.size(), 2.0);  // 6076h = 2000 mN·m
    o.max_step_s = 1e-3;
    return o;
  }
  SocketCanTransport sock_;
  sim::PlantDrives drives_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

TEST(SocketCanLink, SocketCanBusAgainstDrivesOnVcan) {
  REQUIRE_VCAN0();
  SocketCanBus::Options o;
  for (std::uint8_t n : {1, 2}) {
    SocketCanJointOptions j;
    j.name = "j" + std::to_string(n);
    j.interface = kIface;
    j.node_id = n;
    j.units.counts_per_rev = 4000;
    o.joints.push_back(j);
  }
  SocketCanJointOptions w;
  w.name = "wrist";
  w.interface = kIface;
  w.node_id = 3;
  w.protocol = DriveProtocol::kMit;
  w.mit.master_id = 0x010;  // not 0x000: CANopen drives share the bus
  o.joints.push_back(w);
  o.response_timeout_s = 1.0;  // slow virtual machines
  // Two CiA 402 drives and an MIT actuator: 958 bits per tick. 200 Hz, not faster: the drives'
  // thread integrates the plant at every SYNC, and in the one-vCPU VM under ASan it answered
  // within a 2 ms tick only 33 times in 200 (the scripted drives it replaced did no dynamics).
  o.loop_rate_hz = 200;
  // The drives at 1000 and 2000 counts (of 4000 per revolution), the actuator at 0.75 rad.
  VcanDrives drives(o.joints, Eigen::Vector3d(0.5 * 3.14159265358979, 3.14159265358979, 0.75));
  drives.run();
  SocketCanBus bus(o);
  ASSERT_NO_THROW(bus.start());

  JointState s(3);
  Eigen::VectorXd tau(3);
  tau << 1.0, -1.0, 0.5;
  int ok = 0;
  for (int k = 0; k < 200; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (bus.read(s) == BusStatus::kOk) ++ok;
    EXPECT_NE(bus.write(tau), BusStatus::kBusError);
  }
  EXPECT_GT(ok, 150);
  EXPECT_NEAR(s.q[0], 1000.0 / 4000 * 2 * 3.14159265358979, 1e-9);
  EXPECT_NEAR(s.q[1], 2000.0 / 4000 * 2 * 3.14159265358979, 1e-9);
  EXPECT_NEAR(s.q[2], 0.75, 25.0 / 65535);
  EXPECT_GT(s.stamp_ns[0], 0);
  const BusCounters c = bus.counters();
  EXPECT_EQ(c.malformed_frames, 0u);
  EXPECT_GT(c.frames_received, 400u);
  bus.stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  drives.stop();
  const sim::Cia402DriveEmulator& d1 = *drives.drives().cia402(0);
  const sim::MitActuatorEmulator& m3 = *drives.drives().mit(2);
  EXPECT_EQ(d1.position_actual(), 1000);
  EXPECT_EQ(drives.drives().cia402(1)->position_actual(), 2000);
  // 1 N·m at rated 2 N·m, gear 1: 500 per mille; then shutdown and zero torque on stop.
  EXPECT_EQ(d1.power_state(), protocol::cia402::State::kReadyToSwitchOn);
  EXPECT_GT(d1.counters().rpdos, 150u);
  EXPECT_EQ(d1.target_torque(), 0);
  EXPECT_EQ(d1.applied_torque_per_mille(), 0);
  EXPECT_FALSE(m3.motor_mode());
  EXPECT_GT(m3.counters().commands, 150u);
}

}  // namespace
}  // namespace ctracc::hal::can
