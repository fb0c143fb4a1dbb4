// The numeric options of ctraccd and ctraccctl, as a user types them: nan, inf, negative,
// overflowing and trailing junk are usage errors (exit 2, the option named), never "run forever"
// or "daemon not running".

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "../app/run_command.hpp"
#include "socket_test_support.hpp"

namespace {

using ::testing::HasSubstr;

const std::string kCtraccd = CTRACC_BINARY_DIR "/src/app/ctraccd";
const std::string kCtl = CTRACC_BINARY_DIR "/src/app/ctraccctl";
const std::string kConfig = CTRACC_SOURCE_DIR "/tests/fixtures/config/daemon_sim.yaml";

// --duration -1, nan or inf meant "run forever" (daemon_duration_s > 0 is false for them).
// --check-config makes the run cheap: before the fix it passed (exit 0) with any of them.
TEST(CliNumbers, CtraccdDurationMustBeAFiniteNumberOfSecondsAtLeastZero) {
  const std::pair<const char*, const char*> bad[] = {
      {"nan", "--duration: 'nan' is not a finite number of seconds"},
      {"inf", "--duration: 'inf' is not a finite number of seconds"},
      {"-inf", "--duration: '-inf' is not a finite number of seconds"},
      {"1e400", "--duration: '1e400' is not a finite number of seconds"},
      {"-1", "--duration: '-1' is negative (0 runs until stopped)"},
      {"-0.5", "--duration: '-0.5' is negative (0 runs until stopped)"},
      {"5s", "--duration: '5s' is not a number of seconds"},
      {"0x10", "--duration: '0x10' is not a number of seconds"},
      {"' 5'", "--duration: ' 5' is not a number of seconds"},
      {"''", "--duration: '' is not a number of seconds"},
  };
  for (const auto& [value, message] : bad) {
    const auto r =
        ctracc::test::run_command(kCtraccd + " --check-config " + kConfig + " --duration " + value);
    EXPECT_EQ(r.status, 2) << value << ": " << r.out << r.err;
    EXPECT_THAT(r.err, HasSubstr(message)) << value << ": " << r.err;
  }
  for (const char* good : {"0", "2.5", "+3", "1e3"}) {
    const auto r =
        ctracc::test::run_command(kCtraccd + " --check-config " + kConfig + " --duration " + good);
    EXPECT_EQ(r.status, 0) << good << ": " << r.err;
  }
}

// --timeout nan exited 3 ("not running") instead of 2 (usage); inf was taken.
TEST(CliNumbers, CtraccctlTimeoutMustBeAFinitePositiveNumberOfSeconds) {
  ctracc::test::TempDirectory dir;
  const std::string socket = " --socket " + dir.file("none.sock");
  const std::pair<const char*, const char*> bad[] = {
      {"nan", "--timeout: 'nan' is not a finite number of seconds"},
      {"inf", "--timeout: 'inf' is not a finite number of seconds"},
      {"1e400", "--timeout: '1e400' is not a finite number of seconds"},
      {"0", "--timeout: '0' must be more than 0 s"},
      {"-2", "--timeout: '-2' must be more than 0 s"},
      {"-0", "--timeout: '-0' must be more than 0 s"},
      {"2x", "--timeout: '2x' is not a number of seconds"},
      {"''", "--timeout: '' is not a number of seconds"},
  };
  for (const auto& [value, message] : bad) {
    const auto r = ctracc::test::run_command(kCtl + socket + " --timeout " + value + " status");
    EXPECT_EQ(r.status, 2) << value << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr(message)) << value << ": " << r.err;
  }
  // A good timeout reaches the connect: no daemon there is exit 3.
  const auto r = ctracc::test::run_command(kCtl + socket + " --timeout 0.5 status");
  EXPECT_EQ(r.status, 3) << r.err;
}

}  // namespace
