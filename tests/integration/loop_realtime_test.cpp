// The daemon's loop thread, in process: after start, a second of tracking at 1 kHz allocates
// nothing and takes no lock anywhere in the process but the event log's thread (the test thread
// only sleeps meanwhile; the log writer thread runs too). With a fault latched and reacted to,
// the same. The event log's thread formats the fault's and the state change's events (it
// allocates and locks, off the loop: docs/OPERATIONS.md, "Events").

#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "allocation_counter.hpp"
#include "ctracc/app/daemon.hpp"

namespace {

TEST(LoopRealtime, NoAllocationAndNoLockWhileTrackingAndFaulted) {
  ctracc::app::DaemonOptions options;
  options.config_path = CTRACC_SOURCE_DIR "/tests/fixtures/config/daemon_feedback_stops.yaml";
  options.enable_on_start = true;
  const std::string log = ::testing::TempDir() + "/ctracc_loop_rt.csv";
  options.log_path = log;
  options.state_dir = ::testing::TempDir() + "/ctracc_loop_rt_state";
  ctracc::app::Daemon daemon(ctracc::app::load_daemon_config(options), options);
  daemon.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // past any first-tick effects

  const pid_t events = ctracc::test::find_thread("ctracc-events");
  ASSERT_GT(events, 0);
  const auto allocations =
      ctracc::test::process_allocation_count() - ctracc::test::allocations_of_thread(events);
  const auto locks = ctracc::test::process_lock_count() - ctracc::test::locks_of_thread(events);
  const auto ticks = daemon.published_ticks();
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // feedback stops at 1.5 s
  const auto allocations_after =
      ctracc::test::process_allocation_count() - ctracc::test::allocations_of_thread(events);
  const auto locks_after =
      ctracc::test::process_lock_count() - ctracc::test::locks_of_thread(events);
  const auto ticks_after = daemon.published_ticks();

  EXPECT_GT(ticks_after - ticks, 1000u);
  EXPECT_EQ(allocations_after - allocations, 0u);
  EXPECT_EQ(locks_after - locks, 0u);
  EXPECT_EQ(daemon.view().state, ctracc::app::DaemonState::kFaulted);
  EXPECT_EQ(daemon.view().fault.cause, ctracc::safety::FaultCause::kStaleFeedback);
  daemon.stop();
  std::filesystem::remove(log);
}

}  // namespace
