// systemd/ctracc-scope.service checked by systemd's own tool (systemd-analyze verify and its
// exposure score) and for what it must say: its own user in group ctracc, loopback only.

#include <gmock/gmock.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "../app/run_command.hpp"
#include "unit_file.hpp"

namespace ctracc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

const std::string kSystemd = CTRACC_SOURCE_DIR "/systemd/";
const std::string kScope = CTRACC_BINARY_DIR "/src/scope/ctracc-scope";

TEST(ScopeSystemd, UnitSettings) {
  auto s = unit_file_settings(read_whole_file(kSystemd + "ctracc-scope.service"));
  EXPECT_EQ(s["Service.ExecStart"],
            "/usr/bin/ctracc-scope --socket /run/ctracc/ctracc.sock --listen 127.0.0.1:9880");
  EXPECT_EQ(s["Service.User"], "ctracc-scope");
  EXPECT_EQ(s["Service.SupplementaryGroups"], "ctracc");  // the control socket is 0660 ctracc
  EXPECT_EQ(s["Service.IPAddressAllow"], "localhost");
  EXPECT_EQ(s["Service.CapabilityBoundingSet"], "");
  EXPECT_EQ(s["Service.RestartPreventExitStatus"], "2");
  const std::string users = read_whole_file(kSystemd + "ctracc.sysusers.conf");
  EXPECT_THAT(users, HasSubstr("\nu     ctracc-scope -"));
  EXPECT_THAT(users, HasSubstr("\nm     ctracc-scope ctracc\n"));
}

TEST(ScopeSystemd, SystemdAnalyzeVerifiesTheUnit) {
  if (run_command("command -v systemd-analyze").status != 0) GTEST_SKIP() << "no systemd-analyze";
  if (access(kScope.c_str(), X_OK) != 0) GTEST_SKIP() << "ctracc-scope not built";
  const std::string dir = ::testing::TempDir() + "/scope_unit_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string unit =
      unit_copy_running(read_whole_file(kSystemd + "ctracc-scope.service"), "/usr/bin/ctracc-scope",
                        kScope, dir, "ctracc-scope.service");
  ASSERT_NE(unit, "") << "no ExecStart=/usr/bin/ctracc-scope";
  const CommandResult v = run_command("cd " + dir + " && systemd-analyze verify --man=no " + unit);
  EXPECT_EQ(v.status, 0) << v.out << v.err;
  EXPECT_THAT((v.out + v.err), Not(HasSubstr("ctracc-scope.service"))) << v.out << v.err;
  std::string report;
  const double exposure = unit_exposure(unit, &report);
  ASSERT_GE(exposure, 0.0) << report;
  EXPECT_LE(exposure, 1.5) << report;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ctracc::test
