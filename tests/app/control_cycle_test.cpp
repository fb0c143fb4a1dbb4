// The tick (read -> reference -> control -> safety -> write -> telemetry push) allocates nothing,
// takes no lock and cannot throw: proved with the allocation and lock counters, over normal
// ticks and over a latched fault, with the daemon's own components.

#include "ctracc/app/control_cycle.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "allocation_counter.hpp"
#include "ctracc/config/config.hpp"
#include "ctracc/model/dynamics.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/sim/simulated_joint_bus.hpp"
#include "ctracc/telemetry/log_writer.hpp"
#include "ctracc/traj/sinusoid_reference.hpp"

namespace {

class WriterSink final : public ctracc::app::RecordSink {
 public:
  explicit WriterSink(ctracc::telemetry::LogWriter& w) : w_(w) {}
  bool push(std::span<const double> r) noexcept override { return w_.push_record(r); }

 private:
  ctracc::telemetry::LogWriter& w_;
};

struct Rig {
  Rig()
      : config(ctracc::config::load_config_file(CTRACC_SOURCE_DIR
                                                "/tests/fixtures/config/daemon_sim.yaml")) {
    ctracc::model::Chain truth = ctracc::model::load_urdf_file(config.hal.sim.urdf);
    ctracc::sim::Plant plant(std::move(truth), config.hal.sim.plant);
    Eigen::VectorXd q0(2), dq0(2), a0(2);
    reference.sample(0.0, q0, dq0, a0);
    plant.reset(q0, Eigen::VectorXd::Zero(2));
    bus = std::make_unique<ctracc::sim::SimulatedJointBus>(
        std::move(plant),
        ctracc::sim::SimulatedJointBusOptions{1e-3, ctracc::sim::TimeSource::kPlantTime});
    bus->start();
    controller = std::make_unique<ctracc::control::Ctracc>(config.nominal, config.controller);
    guard = std::make_unique<ctracc::safety::Guard>(2, config.safety.guard);
    ctracc::telemetry::LogWriterOptions lo;
    lo.path = ::testing::TempDir() + "/ctracc_cycle_test.csv";
    writer = std::make_unique<ctracc::telemetry::LogWriter>(lo, 2);
    writer->start();
    sink = std::make_unique<WriterSink>(*writer);
    cycle = std::make_unique<ctracc::app::ControlCycle>(*bus, reference, *controller, *guard,
                                                        sink.get());
  }
  ~Rig() {
    writer->stop();
    std::filesystem::remove(::testing::TempDir() + "/ctracc_cycle_test.csv");
  }
  ctracc::app::CycleResult tick(std::uint64_t k, double scale = 1.0, double teach_weight = 0.0) {
    ctracc::app::CycleCommand c;
    c.reference_time_s = 1e-3 * static_cast<double>(k);
    c.log_time_s = c.reference_time_s;
    c.dt_s = 1e-3;
    c.now_ns = bus->now_ns();
    c.tick = k;
    c.torque_scale = scale;
    c.teach_weight = teach_weight;
    c.teach = &config.teach.torque;
    return cycle->run(c);
  }

  ctracc::config::Config config;
  ctracc::traj::SinusoidReference reference;
  std::unique_ptr<ctracc::sim::SimulatedJointBus> bus;
  std::unique_ptr<ctracc::control::Ctracc> controller;
  std::unique_ptr<ctracc::safety::Guard> guard;
  std::unique_ptr<ctracc::telemetry::LogWriter> writer;
  std::unique_ptr<WriterSink> sink;
  std::unique_ptr<ctracc::app::ControlCycle> cycle;
};

// noexcept is part of a member function's type: these overloads tell which one it has.
template <class C, class R, class... A>
constexpr bool declared_noexcept(R (C::*)(A...) noexcept) {
  return true;
}
template <class C, class R, class... A>
constexpr bool declared_noexcept(R (C::*)(A...)) {
  return false;
}

TEST(ControlCycle, EveryTickFunctionIsNoexcept) {
  static_assert(declared_noexcept(&ctracc::app::ControlCycle::run));
  static_assert(declared_noexcept(&ctracc::hal::JointBus::read));
  static_assert(declared_noexcept(&ctracc::hal::JointBus::write));
  static_assert(declared_noexcept(&ctracc::control::Ctracc::update));
  static_assert(declared_noexcept(&ctracc::safety::Guard::filter));
  static_assert(declared_noexcept(&ctracc::telemetry::LogWriter::push_record));
  static_assert(!declared_noexcept(&ctracc::control::Ctracc::set_theta));  // the check can fail
}

TEST(ControlCycle, NoAllocationNoLockOverNormalTicksAndAFault) {
  Rig rig;
  rig.tick(0);  // first tick outside: nothing is lazily set up in the tick anyway
  ctracc::test::NoAllocationScope scope;
  const auto locks_before = ctracc::test::thread_lock_count();
  std::uint64_t k = 1;
  for (; k < 2000; ++k) {
    const auto r = rig.tick(k);
    ASSERT_TRUE(r.guard_ok);
    ASSERT_EQ(r.control_status, ctracc::control::Ctracc::Status::kOk);
  }
  rig.bus->set_feedback_stopped(true);  // the drives stop answering: a stale-feedback fault
  for (; k < 2200; ++k) rig.tick(k);
  EXPECT_TRUE(rig.guard->faulted());
  EXPECT_EQ(rig.guard->fault().cause, ctracc::safety::FaultCause::kStaleFeedback);
  for (; k < 2300; ++k) rig.tick(k, 0.0);  // disabled ticks too
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(ctracc::test::thread_lock_count() - locks_before, 0u);
}

// Teach: the torque is G₀(q) − D q̇ (walls aside) with G₀ from an independent copy of the
// nominal model; the reference shown to the guard is the measured state; a weight in between
// mixes the law's torque (taken from a twin cycle on the same state) and the teach torque.
TEST(ControlCycle, TeachTorqueIsGravityLessDampingAndBlendsWithTheLaw) {
  Rig teach;
  ctracc::model::Dynamics nominal(teach.config.nominal);
  for (std::uint64_t k = 0; k < 3; ++k) teach.tick(k, 1.0, 1.0);
  const ctracc::hal::JointState& s = teach.cycle->state();
  Eigen::VectorXd g(2);
  nominal.gravity(s.q, g);
  const Eigen::VectorXd want = g - teach.config.teach.torque.damping_Nms.cwiseProduct(s.dq);
  EXPECT_GT(g.norm(), 1.0);  // the arm is loaded by gravity where it starts
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(teach.cycle->tau_requested()[i], want[i], 1e-9) << i;
    EXPECT_DOUBLE_EQ(teach.cycle->qd()[i], s.q[i]);  // no reference: no tracking error
    EXPECT_DOUBLE_EQ(teach.cycle->dqd()[i], s.dq[i]);
  }
  EXPECT_FALSE(teach.guard->faulted());
  // Three twins on the same first state: the law alone, half and half, teach alone.
  Rig a, b;
  a.tick(0, 1.0, 0.0);
  b.tick(0, 1.0, 0.5);
  Rig c;
  c.tick(0, 1.0, 1.0);
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(b.cycle->tau_requested()[i],
                0.5 * a.cycle->tau_requested()[i] + 0.5 * c.cycle->tau_requested()[i], 1e-9);
  }
  EXPECT_GT((a.cycle->tau_requested() - c.cycle->tau_requested()).norm(), 1e-3);  // they differ
}

TEST(ControlCycle, TeachTicksAllocateNothing) {
  Rig rig;
  rig.tick(0);
  ctracc::test::NoAllocationScope scope;
  for (std::uint64_t k = 1; k < 500; ++k) rig.tick(k, 1.0, k < 250 ? 0.5 : 1.0);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_FALSE(rig.guard->faulted());
}

// The state of the tick goes into the telemetry record's last column, and the guard's
// post-mortem record is that same record followed by the torque asked for: a dump reads like the
// log (docs/OPERATIONS.md, "Requests and replies": dump).
class CaptureSink final : public ctracc::app::RecordSink {
 public:
  bool push(std::span<const double> r) noexcept override {
    last.assign(r.begin(), r.end());  // the test's sink may allocate; the daemon's does not
    return true;
  }
  std::vector<double> last;
};

TEST(ControlCycle, TheRecordCarriesTheStateAndThePostmortemIsTheRecordAndTauRequested) {
  Rig rig;
  CaptureSink capture;
  ctracc::app::ControlCycle cycle(*rig.bus, rig.reference, *rig.controller, *rig.guard, &capture);
  const ctracc::telemetry::TickRecordLayout layout(2);
  ctracc::app::CycleCommand c;
  c.dt_s = 1e-3;
  for (std::uint64_t k = 0; k < 20; ++k) {
    c.reference_time_s = 1e-3 * static_cast<double>(k);
    c.log_time_s = c.reference_time_s + 100.0;  // another time axis than the reference's
    c.now_ns = rig.bus->now_ns();
    c.tick = k;
    c.state = k < 10 ? ctracc::app::DaemonState::kMoving : ctracc::app::DaemonState::kTracking;
    cycle.run(c);
    ASSERT_EQ(capture.last.size(), layout.width());
    EXPECT_EQ(capture.last[layout.state_index()], k < 10 ? 2.0 : 3.0) << k;
  }
  rig.guard->emergency_stop(20, 0.02);
  ASSERT_EQ(rig.guard->postmortem_size(), 20u);
  const auto last = rig.guard->postmortem_record(19);
  ASSERT_EQ(last.size(), layout.width() + 2);
  for (std::size_t i = 0; i < layout.width(); ++i) {
    EXPECT_EQ(last[i], capture.last[i]) << "column " << layout.column_names()[i];
  }
  EXPECT_DOUBLE_EQ(last[0], 100.019);  // the log's time axis
  EXPECT_EQ(last[layout.width()], cycle.tau_requested()[0]);
  EXPECT_EQ(last[layout.width() + 1], cycle.tau_requested()[1]);
  EXPECT_NE(last[layout.index(ctracc::telemetry::Quantity::kDqd, 0)], 0.0);  // the sinusoid's
  EXPECT_NE(last[layout.index(ctracc::telemetry::Quantity::kRho, 0)], 0.0);
  EXPECT_EQ(rig.guard->postmortem_record(0)[layout.state_index()], 2.0);  // moving
}

}  // namespace
