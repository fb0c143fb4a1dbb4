// The SDO service's hand-over between a control thread and the loop thread (the daemon's
// ctraccctl sdo path): while one thread ticks the bus as the loop does, another submits,
// collects and withdraws transfers to an emulated drive. Every transfer ends with the right
// data, none is lost or run twice, and the cyclic exchange is never disturbed. Run under
// ThreadSanitizer by scripts/test.
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "ctracc/hal/can/memory_transport.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/sdo_transfer.hpp"
#include "ctracc/hal/sdo_service.hpp"
#include "ctracc/hal/socketcan_bus.hpp"
#include "ctracc/sim/cia402_drive_emulator.hpp"

namespace ctracc::test {
namespace {

namespace canopen = hal::protocol::canopen;

std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// One emulated CiA 402 drive answering inside the host's send() (the loop thread only).
struct EmulatorPeer final : hal::can::MemoryTransport::Peer, sim::DriveFrameSink {
  sim::Cia402DriveEmulator drive{[] {
    sim::Cia402DriveEmulatorOptions o;
    o.node_id = 1;
    o.rated_torque_mNm = 2000;
    return o;
  }()};
  hal::can::MemoryTransport* link = nullptr;
  void on_frame(const hal::can::CanFrame& f, hal::can::MemoryTransport& l) noexcept override {
    link = &l;
    const std::int64_t now = now_ns();
    if (f.id == canopen::kSyncId) {
      if (drive.sync_apply(now, *this)) drive.sync_transmit(*this);
    } else {
      drive.on_frame(f, now, *this);
    }
    drive.poll(now, *this);
  }
  void emit(const hal::can::CanFrame& f, Kind) noexcept override {
    if (link != nullptr) link->inject(f);
  }
  void event(sim::DriveEvent, std::uint32_t) noexcept override {}
};

TEST(SdoServiceThreads, ControlThreadAndLoopThreadHandTransfersOver) {
  EmulatorPeer peer;
  auto transport = std::make_unique<hal::can::MemoryTransport>(
      hal::can::MemoryTransport::Options{{"mem0"}, 4096});
  hal::can::MemoryTransport& link = *transport;
  link.set_peer(&peer);
  peer.link = &link;
  peer.drive.power_on(now_ns(), peer);
  hal::SocketCanBusOptions o;
  hal::SocketCanJointOptions j;
  j.name = "j1";
  j.interface = "mem0";
  j.node_id = 1;
  j.units.counts_per_rev = 4096;
  o.joints = {j};
  o.loop_rate_hz = 1000;
  hal::SocketCanBus bus(o, std::move(transport));
  bus.start();

  std::atomic<bool> stop{false};
  std::atomic<int> faults{0}, ticks{0};
  std::thread loop([&] {
    hal::JointState state(1);
    const Eigen::VectorXd tau = Eigen::VectorXd::Zero(1);
    while (!stop.load()) {
      if (bus.read(state) != hal::BusStatus::kOk && ticks.load() > 0) ++faults;
      bus.write(tau);
      ++ticks;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });

  hal::SdoService& service = *bus.sdo_service();
  const auto run = [&](const canopen::SdoClientTransfer& t, canopen::SdoClientTransfer& result) {
    if (!service.submit_sdo(0, t, 0.5)) return false;
    bool timed_out = false;
    while (!service.collect_sdo(result, timed_out)) std::this_thread::yield();
    return !timed_out;
  };
  int done = 0, cancelled = 0;
  for (int k = 0; k < 150; ++k) {
    canopen::SdoClientTransfer t, result;
    t.begin_upload(0x1008, 0);
    ASSERT_TRUE(run(t, result)) << k;
    ASSERT_EQ(std::string(reinterpret_cast<const char*>(result.data()), result.size()),
              "ctracc-plantd CiA 402 drive")
        << k;
    const std::uint8_t ms[2] = {static_cast<std::uint8_t>(k), 0};
    t.begin_download(0x1017, 0, ms, 2, k % 2 == 1);  // expedited and segmented in turn
    ASSERT_TRUE(run(t, result)) << k;
    EXPECT_EQ(result.abort_code(), 0u) << k;
    t.begin_upload(0x1017, 0);
    ASSERT_TRUE(run(t, result)) << k;
    EXPECT_EQ(result.value(), static_cast<std::uint32_t>(k)) << k;
    done += 3;
    // Withdrawn before the loop takes it, or taken and then collected: never both, never lost.
    t.begin_upload(0x1009, 0);
    ASSERT_TRUE(service.submit_sdo(0, t, 0.5));
    // Every other time the loop has had ticks to take it first (counts not asserted: a
    // starved loop thread may take none).
    if (k % 2 == 1) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    if (service.cancel_sdo()) {
      ++cancelled;
    } else {
      bool timed_out = false;
      while (!service.collect_sdo(result, timed_out)) std::this_thread::yield();
      EXPECT_EQ(std::string(reinterpret_cast<const char*>(result.data()), result.size()),
                "emulated");
    }
  }
  stop = true;
  loop.join();
  bus.stop();
  EXPECT_EQ(done, 450);
  EXPECT_EQ(faults.load(), 0) << "the cyclic exchange was disturbed";
  std::printf("%d transfers over %d ticks; %d of 150 withdrawn before the loop took them\n", done,
              ticks.load(), cancelled);
}

}  // namespace
}  // namespace ctracc::test
