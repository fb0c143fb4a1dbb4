// The daemon's tick (app::ControlCycle: read, reference, CTRACC, guard, write) over the SocketCAN
// bus against ctracc-plantd's emulation, in memory and on a deterministic clock, next to the
// same tick on the in-process simulated plant (`hal: {type: sim}`, what `ctracc sim` runs). The
// plant, controller and trajectory are the configuration's; the CAN path adds what real drives
// add (feedback sampled at the SYNC, one period old; drive units and their quantisation), so it
// must track about as well, and without a fault.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "ctracc/app/control_cycle.hpp"
#include "ctracc/app/plantd_setup.hpp"
#include "ctracc/app/reference_factory.hpp"
#include "ctracc/config/config.hpp"
#include "ctracc/sim/simulated_joint_bus.hpp"
#include "plant_drives_rig.hpp"

namespace ctracc::test {
namespace {

struct Tracking {
  Eigen::VectorXd max_error;
  bool fault = false;
  std::string fault_text;
  int ticks = 0;
};

// Runs `seconds` of the paper trajectory from its start through `bus` and the cycle.
template <class Now>
Tracking track(const config::Config& c, hal::JointBus& bus, double seconds, Now now_ns,
               const std::function<void()>& before_tick) {
  const auto n = static_cast<Eigen::Index>(c.dof());
  control::Ctracc controller(c.nominal, c.controller);
  safety::Guard guard(c.dof(), c.safety.guard);
  auto reference = app::make_trajectory(c.trajectory, c.dof(), Eigen::VectorXd::Zero(n));
  app::ControlCycle cycle(bus, *reference, controller, guard, nullptr);
  Tracking t;
  t.max_error = Eigen::VectorXd::Zero(n);
  const double dt = 1.0 / c.loop.rate_hz;
  for (int k = 0; k < static_cast<int>(seconds * c.loop.rate_hz); ++k) {
    before_tick();
    app::CycleCommand cmd;
    cmd.reference_time_s = k * dt;
    cmd.log_time_s = k * dt;
    cmd.dt_s = dt;
    cmd.now_ns = now_ns();
    cmd.tick = static_cast<std::uint64_t>(k);
    const app::CycleResult r = cycle.run(cmd);
    ++t.ticks;
    if (!r.guard_ok) {
      t.fault = true;
      const safety::FaultRecord& f = guard.fault();
      t.fault_text = std::string(safety::to_string(f.cause)) + " joint " +
                     std::to_string(f.joint + 1) + " at " + std::to_string(k * dt) + " s";
      break;
    }
    if (k * dt >= 0.2) {  // after the first transient
      t.max_error = t.max_error.cwiseMax((cycle.qd() - cycle.state().q).cwiseAbs());
    }
  }
  return t;
}

Tracking over_can(const config::Config& c, double seconds) {
  app::PlantdSetup plantd = app::make_plantd(c, {});
  sim::PlantDrivesPeer peer(*plantd.drives, &rig_now);
  auto transport = std::make_unique<hal::can::MemoryTransport>(
      hal::can::MemoryTransport::Options{plantd.interfaces, 4096});
  hal::can::MemoryTransport* link = transport.get();
  link->set_peer(&peer);
  plantd.drives->power_on(rig_now());
  hal::SocketCanBusOptions o = c.hal.socketcan;
  o.response_timeout_s = 0.05;
  hal::SocketCanBus bus(o, std::move(transport), &rig_now);
  bus.start();
  // With brakes (safety.disable_action: brake) the drives start unpowered; the daemon's
  // `enable` powers them, as here.
  if (!o.enable_at_start) {
    EXPECT_TRUE(bus.request_power(true));
  }
  freeze_clock();
  const double dt = 1.0 / c.loop.rate_hz;
  Tracking t = track(
      c, bus, seconds, [] { return rig_now(); },
      [&] {
        advance_s(dt);
        peer.poll(*link);
      });
  bus.stop();
  run_clock();
  return t;
}

Tracking in_process(const config::Config& c, double seconds) {
  model::Chain truth = model::load_urdf_file(c.hal.sim.urdf, c.robot.chain);
  truth.gravity = c.robot.gravity;
  sim::Plant plant(std::move(truth), c.hal.sim.plant);
  const auto n = static_cast<Eigen::Index>(c.dof());
  auto reference = app::make_trajectory(c.trajectory, c.dof(), Eigen::VectorXd::Zero(n));
  Eigen::VectorXd q0(n), dq(n), ddq(n);
  reference->sample(0.0, q0, dq, ddq);
  plant.reset(q0, Eigen::VectorXd::Zero(n));
  sim::SimulatedJointBusOptions o;
  o.period_s = 1.0 / c.loop.rate_hz;
  o.time_source = sim::TimeSource::kPlantTime;
  sim::SimulatedJointBus bus(std::move(plant), o);
  bus.start();
  return track(
      c, bus, seconds, [&] { return bus.now_ns(); }, [] {});
}

void compare(const std::string& file, double seconds) {
  const config::Config c = config::load_config_file(file);
  const Tracking can = over_can(c, seconds);
  const Tracking sim = in_process(c, seconds);
  std::cout << file << ": max |qd - q| over CAN " << can.max_error.transpose()
            << " rad, in process " << sim.max_error.transpose() << " rad\n";
  ASSERT_FALSE(sim.fault) << sim.fault_text;
  ASSERT_FALSE(can.fault) << can.fault_text;
  EXPECT_EQ(can.ticks, sim.ticks);
  for (Eigen::Index j = 0; j < can.max_error.size(); ++j) {
    EXPECT_NEAR(can.max_error[j], sim.max_error[j], 0.1 * sim.max_error[j] + 0.005)
        << "joint " << j + 1;
  }
}

const std::string kFixtures = CTRACC_SOURCE_DIR "/tests/fixtures/config/";

TEST(ClosedLoopOverCan, Cia402At250HzTracksLikeTheInProcessPlant) {
  compare(kFixtures + "socketcan_cia402.yaml", 6.0);
}

TEST(ClosedLoopOverCan, MitAt250HzTracksLikeTheInProcessPlant) {
  compare(kFixtures + "socketcan_mit.yaml", 6.0);
}

// The shipped example: the tuned gains at 1 kHz over two CiA 402 drives (docs/PAPER.md's
// 0.016 / 0.062 rad in process).
TEST(ClosedLoopOverCan, TheSocketCanExampleAt1kHzTracksLikeTheInProcessPlant) {
  compare(CTRACC_SOURCE_DIR "/config/paper/two_link_socketcan.yaml", 6.3);
}

}  // namespace
}  // namespace ctracc::test
