// The daemon's loop, in process, on a free-running simulated clock (the real loop and state
// machine, ticks back to back), while a control thread drives it at random (seeded): enable,
// move (also into a running move), track, hold, disable, estop, reset, reloads that change the
// controller and the limits (some of which make the tracking arm fault), status. Asserted
// throughout: the loop thread allocates nothing and takes no lock; no fault is ever lost (faulted
// <=> a fault record; a reload never clears a latch; an acknowledged estop is latched); every
// statistics snapshot is consistent. CTRACC_SOAK_TICKS sets the length (CI: 2e5; docs/TESTING.md:
// the 1e6 run).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>

#include "allocation_counter.hpp"
#include "ctracc/app/daemon.hpp"
#include "daemon_yaml.hpp"

namespace {

using ::testing::HasSubstr;

using ctracc::test::DaemonYaml;
using nlohmann::json;

std::uint64_t soak_ticks() {
  const char* env = std::getenv("CTRACC_SOAK_TICKS");
  return env != nullptr ? std::strtoull(env, nullptr, 10) : 200'000;
}

TEST(DaemonSoak, RandomCommandsReloadsAndFaultsLoseNothing) {
  const std::string dir = ::testing::TempDir() + "/ctracc_soak_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string config = dir + "/ctracc.yaml";
  // Three configurations a reload alternates between: two controllers (and teach torques), and
  // a tracking-error limit tight enough (5 mrad) that the tracking or moving arm faults.
  DaemonYaml a;
  a.telemetry_decimation = 50;
  DaemonYaml b = a;
  b.kv = 380;
  b.tracking_error_limit_rad = 0.45;
  b.extra_sections = "teach:\n  damping_Nms: 3\n  wall_margin_rad: 0.2\n";  // teach reloads
  DaemonYaml c = a;
  c.tracking_error_limit_rad = 0.005;
  const DaemonYaml* configs[3] = {&a, &b, &c};
  ctracc::test::write_daemon_yaml(config, a);

  ctracc::app::DaemonOptions options;
  options.config_path = config;
  options.free_running_clock = true;
  options.log_path = dir + "/log.csv";
  options.state_dir = dir;
  ctracc::app::Daemon daemon(ctracc::app::load_daemon_config(options), options);
  daemon.start();
  const pid_t loop_tid = ctracc::test::find_thread("ctracc-loop");
  ASSERT_GT(loop_tid, 0);
  while (daemon.published_ticks() < 200) std::this_thread::yield();  // past first-tick effects
  const std::uint64_t allocations0 = ctracc::test::allocations_of_thread(loop_tid);
  const std::uint64_t locks0 = ctracc::test::locks_of_thread(loop_tid);

  const std::uint64_t target = soak_ticks();
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> pick(0, 99);
  int enables = 0, estops = 0, resets = 0, reloads = 0, faults_seen = 0, disables = 0, moves = 0,
      tracks = 0, teaches = 0;
  std::string last_state = "disabled";
  const auto check_status = [&](const char* after) {
    const json s = daemon.handle({{"cmd", "status"}});
    ASSERT_TRUE(s.value("ok", false)) << s.dump();
    const std::string state = s["state"];
    // Faulted exactly when a fault record is there.
    ASSERT_EQ(state == "faulted", !s["fault"].is_null()) << after << ": " << s.dump();
    ASSERT_EQ(s["latency"]["wake_ns"]["count"], s["ticks"]) << s.dump();
    ASSERT_EQ(s["latency"]["compute_ns"]["count"], s["ticks"]) << s.dump();
    if (state == "faulted" && last_state != "faulted") ++faults_seen;
    last_state = state;
  };

  // At least this many commands, and the ticks asked for, whichever takes longer.
  constexpr int kMinCommands = 1500;
  for (int commands = 0;
       (daemon.published_ticks() < target || commands < kMinCommands) && daemon.loop_running();
       ++commands) {
    const int r = pick(rng);
    if (r < 10) {
      const json reply = daemon.handle({{"cmd", "enable"}});
      if (reply.value("ok", false)) ++enables;
    } else if (r < 16) {
      if (daemon.handle({{"cmd", "track"}}).value("ok", false)) ++tracks;
    } else if (r < 32) {
      // A move anywhere in [-1, 1] rad, sometimes while another one runs (it continues from
      // where the reference is).
      const json to = {pick(rng) / 50.0 - 1.0, pick(rng) / 50.0 - 1.0};
      if (daemon.handle({{"cmd", "move"}, {"to", to}}).value("ok", false)) ++moves;
    } else if (r < 34) {
      daemon.handle({{"cmd", "hold"}});
    } else if (r < 36) {
      // Teach starts from holding only, which random commands rarely leave the arm in.
      daemon.handle({{"cmd", "enable"}});
      if (daemon.handle({{"cmd", "teach"}}).value("ok", false)) ++teaches;
    } else if (r < 42) {
      daemon.handle({{"cmd", "disable"}});
      ++disables;
    } else if (r < 46) {
      const json reply = daemon.handle({{"cmd", "estop"}});
      ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
      ASSERT_EQ(reply["state"], "faulted") << reply.dump();
      ++estops;
    } else if (r < 58) {
      daemon.handle({{"cmd", "reset"}});
      ++resets;
    } else if (r < 82) {
      const std::string before = daemon.handle({{"cmd", "status"}})["state"];
      ctracc::test::write_daemon_yaml(config, *configs[pick(rng) % 3]);
      const json reply = daemon.reload();
      ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
      ++reloads;
      // A reload never clears a latch: faulted before, faulted after.
      if (before == "faulted") {
        const json after = daemon.handle({{"cmd", "status"}});
        ASSERT_EQ(after["state"], "faulted") << reply.dump() << after.dump();
        ASSERT_FALSE(after["fault"].is_null());
      }
    }
    check_status("after a command");
    if (::testing::Test::HasFatalFailure()) break;
    std::this_thread::sleep_for(std::chrono::microseconds(pick(rng) * 20));
  }
  const std::uint64_t allocations = ctracc::test::allocations_of_thread(loop_tid) - allocations0;
  const std::uint64_t locks = ctracc::test::locks_of_thread(loop_tid) - locks0;
  const std::uint64_t ticks = daemon.published_ticks();
  const std::string summary = daemon.stop();
  EXPECT_FALSE(daemon.loop_running());
  EXPECT_GE(ticks, target);
  EXPECT_EQ(allocations, 0u) << "the loop thread allocated";
  EXPECT_EQ(locks, 0u) << "the loop thread took a lock";
  // Everything happened, many times.
  EXPECT_GT(enables, 5);
  EXPECT_GT(estops, 5);
  EXPECT_GT(resets, 5);
  EXPECT_GT(reloads, 20);
  EXPECT_GT(disables, 5);
  EXPECT_GT(moves, 20);
  EXPECT_GT(tracks, 5);
  EXPECT_GT(teaches, 5);
  EXPECT_GT(faults_seen, 5);
  EXPECT_THAT(summary, HasSubstr("ctraccd stopped after"));
  std::cout << "soak: " << ticks << " ticks, " << enables << " enables, " << moves << " moves, "
            << tracks << " tracks, " << teaches << " teaches, " << disables << " disables, "
            << estops << " estops, " << resets << " resets, " << reloads << " reloads, "
            << faults_seen << " faults seen\n"
            << summary << '\n';
  std::filesystem::remove_all(dir);
}

}  // namespace
