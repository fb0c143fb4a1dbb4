#pragma once
// The host-side SocketCanBus against sim::PlantDrives (the emulation ctracc-plantd runs) over the
// in-memory transport: the same frames as over vcan, answered inside the host's send(), on a
// clock the test advances (CLOCK_MONOTONIC plus an offset, so start-up timeouts still expire).

#include <time.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "ctracc/hal/can/memory_transport.hpp"
#include "ctracc/hal/socketcan_bus.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/sim/plant_drives.hpp"
#include "ctracc/sim/plant_drives_peer.hpp"

namespace ctracc::test {

inline std::atomic<std::int64_t> g_clock_offset_ns{0};
inline std::atomic<std::int64_t> g_frozen_at_ns{0};  // 0: the clock runs
inline std::atomic<std::int64_t> g_frozen_reads{0};

inline std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// CLOCK_MONOTONIC plus the offset; once frozen, the frozen instant plus the offset plus 100 ns
/// per reading (so that the ticks are deterministic while a wait that expects an answer still
/// times out eventually).
inline std::int64_t rig_now() noexcept {
  const std::int64_t frozen = g_frozen_at_ns.load();
  if (frozen != 0) return frozen + g_clock_offset_ns.load() + 100 * g_frozen_reads++;
  return monotonic_ns() + g_clock_offset_ns.load();
}

inline void advance_s(double s) {
  g_clock_offset_ns += static_cast<std::int64_t>(s * 1e9);
}
inline void freeze_clock() {
  g_frozen_reads = 0;
  g_frozen_at_ns = monotonic_ns();
}
inline void run_clock() {
  if (g_frozen_at_ns.load() == 0) return;
  g_clock_offset_ns += g_frozen_at_ns.load() + 100 * g_frozen_reads.load() - monotonic_ns();
  g_frozen_at_ns = 0;
}

/// The paper's "actual" two-link arm (config/urdf/two_link_paper.urdf), optionally without
/// gravity, with the plant's default friction (none) and RK4 sub-steps.
inline sim::Plant paper_plant(const Eigen::Vector2d& q0, bool gravity = true) {
  model::Chain chain =
      model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf", {});
  if (!gravity) chain.gravity.setZero();
  sim::PlantOptions o;
  o.friction.coulomb_Nm = Eigen::VectorXd::Zero(2);
  o.friction.viscous_Nms = Eigen::VectorXd::Zero(2);
  o.substeps = 10;
  sim::Plant p(std::move(chain), o);
  p.reset(q0, Eigen::VectorXd::Zero(2));
  return p;
}

/// A CiA 402 joint: 4096 counts per motor revolution, gear 100, full PDO layout.
inline hal::SocketCanJointOptions cia402_joint(const char* name, std::uint8_t node,
                                               const char* iface = "mem0") {
  hal::SocketCanJointOptions j;
  j.name = name;
  j.interface = iface;
  j.node_id = node;
  j.protocol = hal::DriveProtocol::kCia402;
  j.units.counts_per_rev = 4096;
  j.units.gear_ratio = 100;
  j.cia402.fault_reset = true;
  return j;
}

/// An MIT joint behind an external gear of 20 (±360 N·m, ±0.625 rad per wrap of the reply).
inline hal::SocketCanJointOptions mit_joint(const char* name, std::uint8_t id,
                                            const char* iface = "mem1") {
  hal::SocketCanJointOptions j;
  j.name = name;
  j.interface = iface;
  j.node_id = id;
  j.protocol = hal::DriveProtocol::kMit;
  j.mit.master_id = 0x7F0;
  j.units.gear_ratio = 20;
  return j;
}

/// SocketCanBus + PlantDrives on one MemoryTransport with interfaces mem0 and mem1. The drives
/// answer inside the host's send() and in idle()/tick() polls only: frames they delay are sent at
/// the next of those, not by themselves. start() runs on the real clock, the ticks on a frozen
/// one (start_and_freeze()).
struct PlantRig {
  std::unique_ptr<sim::PlantDrives> drives;
  std::unique_ptr<sim::PlantDrivesPeer> peer;
  hal::can::MemoryTransport* link = nullptr;
  std::unique_ptr<hal::SocketCanBus> bus;
  hal::JointState state{2};
  double period_s = 0.004;  // 250 Hz

  PlantRig(std::vector<hal::SocketCanJointOptions> joints, sim::DriveEmulatorSettings settings,
           sim::Plant plant, hal::SocketCanBusOptions host = {}) {
    state = hal::JointState(joints.size());
    sim::PlantDrivesOptions o;
    o.joints = joints;
    o.interfaces = {"mem0", "mem1"};
    o.settings = std::move(settings);
    o.max_step_s = period_s;
    drives = std::make_unique<sim::PlantDrives>(std::move(plant), std::move(o));
    peer = std::make_unique<sim::PlantDrivesPeer>(*drives, &rig_now);
    auto transport = std::make_unique<hal::can::MemoryTransport>(
        hal::can::MemoryTransport::Options{{"mem0", "mem1"}, 4096});
    link = transport.get();
    link->set_peer(peer.get());
    drives->power_on(rig_now());
    peer->poll(*link);  // the boot-up messages
    host.joints = std::move(joints);
    host.loop_rate_hz = 1.0 / period_s;
    host.response_timeout_s = 0.05;
    bus = std::make_unique<hal::SocketCanBus>(std::move(host), std::move(transport), &rig_now);
  }

  ~PlantRig() {
    bus.reset();
    run_clock();
  }
  void start_and_freeze() {
    run_clock();
    bus->start();
    freeze_clock();
  }
  /// One loop tick as the daemon runs it: time passes, read, write.
  hal::BusStatus tick(const Eigen::VectorXd& tau) {
    advance_s(period_s);
    peer->poll(*link);
    const hal::BusStatus s = bus->read(state);
    bus->write(tau);
    return s;
  }
  /// A frame arriving at the host from the bus on transport interface `interface`, now (what a
  /// drive the emulator does not play, or the kernel's error frames, would send).
  bool inject(hal::can::CanFrame f, std::uint8_t interface) {
    f.interface = interface;
    f.stamp_ns = rig_now();
    return link->inject(f);
  }
  /// Time passes without the host (it stopped ticking).
  void idle(double s) {
    for (double t = 0; t < s; t += period_s) {
      advance_s(period_s);
      peer->poll(*link);
    }
  }
};

}  // namespace ctracc::test
