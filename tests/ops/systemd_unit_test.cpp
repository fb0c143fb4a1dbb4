// systemd/ctraccd.service and systemd/ctracc.sysusers.conf: checked by systemd's own tools
// (systemd-analyze verify and security, systemd-sysusers), and against the hardening that
// docs/OPERATIONS.md describes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../app/run_command.hpp"
#include "socket_test_support.hpp"
#include "unit_file.hpp"

namespace ctracc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

const std::string kUnit = CTRACC_SOURCE_DIR "/systemd/ctraccd.service";
const std::string kSysusers = CTRACC_SOURCE_DIR "/systemd/ctracc.sysusers.conf";
const std::string kBuiltDaemon = CTRACC_BINARY_DIR "/src/app/ctraccd";

bool have_tool(const std::string& name) {
  return run_command("command -v " + name + " >/dev/null").status == 0;
}

// A copy of the unit whose ExecStart= binary exists here: systemd-analyze verify refuses a
// missing one. The build tree's ctraccd when it has been built, /bin/true otherwise.
std::string unit_copy(const TempDirectory& dir, std::string* binary) {
  *binary = ::access(kBuiltDaemon.c_str(), X_OK) == 0 ? kBuiltDaemon : "/bin/true";
  const std::string path = unit_copy_running(read_whole_file(kUnit), "/usr/bin/ctraccd", *binary,
                                             dir.path(), "ctraccd.service");
  EXPECT_NE(path, "") << "no ExecStart=/usr/bin/ctraccd";
  return path;
}

TEST(SystemdUnit, HasTheSettingsOfTheIssue) {
  auto s = unit_file_settings(read_whole_file(kUnit));
  EXPECT_EQ(s["Service.Type"], "notify");
  EXPECT_EQ(s["Service.ExecStart"], "/usr/bin/ctraccd --config /etc/ctracc/ctracc.yaml");
  EXPECT_EQ(s["Service.ExecReload"], "/bin/kill -HUP $MAINPID");
  EXPECT_EQ(s["Service.WatchdogSec"], "2s");
  EXPECT_EQ(s["Service.Restart"], "on-failure");
  EXPECT_EQ(s["Service.User"], "ctracc");
  EXPECT_EQ(s["Service.DynamicUser"], "");
  EXPECT_EQ(s["Service.RuntimeDirectory"], "ctracc");
  EXPECT_EQ(s["Service.StateDirectory"], "ctracc");
  EXPECT_EQ(s["Service.LimitRTPRIO"], "95");
  EXPECT_EQ(s["Service.LimitMEMLOCK"], "infinity");
  EXPECT_EQ(s["Service.CapabilityBoundingSet"], "CAP_SYS_NICE CAP_IPC_LOCK");
  EXPECT_EQ(s["Service.AmbientCapabilities"], "CAP_SYS_NICE CAP_IPC_LOCK");
  EXPECT_EQ(s["Service.ProtectSystem"], "strict");
  EXPECT_EQ(s["Service.NoNewPrivileges"], "yes");
  EXPECT_EQ(s["Service.PrivateTmp"], "yes");
  EXPECT_EQ(s["Service.RestrictRealtime"], "no") << "SCHED_FIFO must stay allowed";
  EXPECT_EQ(s["Service.PrivateNetwork"], "") << "SocketCAN lives in the host namespace";
  EXPECT_EQ(s["Service.RestrictAddressFamilies"], "AF_UNIX AF_CAN AF_NETLINK");
  EXPECT_EQ(s["Service.UMask"], "0027");
  EXPECT_EQ(s["Service.SystemCallFilter"], "@system-service|~@privileged");
  EXPECT_EQ(s["Install.WantedBy"], "multi-user.target");
}

TEST(SystemdUnit, SystemdAnalyzeVerifyHasNoWarnings) {
  if (!have_tool("systemd-analyze")) GTEST_SKIP() << "systemd-analyze is not installed";
  TempDirectory dir;
  std::string binary;
  const std::string unit = unit_copy(dir, &binary);
  std::cout << "verifying a copy of the unit with ExecStart=" << binary << "\n";
  RecordProperty("ExecStart", binary);
  const CommandResult r =
      run_command("cd " + dir.path() + " && systemd-analyze verify --man=no " + unit);
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  // Only our unit's diagnostics count (a minimal container may complain about its own units).
  std::istringstream lines(r.out + r.err);
  std::string line;
  while (std::getline(lines, line)) {
    EXPECT_THAT(line, Not(HasSubstr("ctraccd.service")));
  }
  // A broken copy is reported: the check can fail.
  std::ofstream(unit, std::ios::app) << "\n[Service]\nProtectSytem=strict\n";
  const CommandResult bad = run_command("systemd-analyze verify --man=no " + unit);
  EXPECT_THAT((bad.out + bad.err), HasSubstr("ProtectSytem")) << bad.out << bad.err;
}

TEST(SystemdUnit, ExposureStaysLow) {
  if (!have_tool("systemd-analyze")) GTEST_SKIP() << "systemd-analyze is not installed";
  TempDirectory dir;
  std::string binary;
  const std::string unit = unit_copy(dir, &binary);
  std::string report;
  const double exposure = unit_exposure(unit, &report);
  ASSERT_GE(exposure, 0.0) << report;
  std::cout << "systemd-analyze security: exposure " << exposure << " (0 = locked down, 10 = "
            << "unprotected)\n";
  // 1.4 when written; 2 leaves room for systemd versions that weigh settings differently.
  EXPECT_LE(exposure, 2.0) << report;
}

TEST(SystemdSysusers, CreatesTheUserAndGroup) {
  if (!have_tool("systemd-sysusers")) GTEST_SKIP() << "systemd-sysusers is not installed";
  TempDirectory root;
  std::filesystem::create_directories(root.file("usr/lib/sysusers.d"));
  std::filesystem::create_directories(root.file("etc"));
  std::filesystem::copy_file(kSysusers, root.file("usr/lib/sysusers.d/ctracc.conf"));
  const CommandResult r = run_command("systemd-sysusers --root=" + root.path());
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const std::string passwd = read_whole_file(root.file("etc/passwd"));
  const std::string group = read_whole_file(root.file("etc/group"));
  // name:x:uid:gid:gecos:home:shell, without std::regex (gcc 12 warns inside it under ASan).
  std::vector<std::string> fields;
  std::istringstream line(passwd.substr(0, passwd.find('\n')));
  for (std::string field; std::getline(line, field, ':');) fields.push_back(field);
  ASSERT_EQ(fields.size(), 7u) << passwd;
  EXPECT_EQ(fields[0], "ctracc");
  EXPECT_EQ(fields[4], "ctracc real-time controller daemon");
  EXPECT_EQ(fields[5], "/var/lib/ctracc");
  EXPECT_THAT(fields[6], HasSubstr("nologin"));
  EXPECT_LT(std::stoi(fields[2]), 1000) << "a system user";
  EXPECT_THAT(group, HasSubstr("ctracc:x:" + fields[3] + ":"));
}

}  // namespace
}  // namespace ctracc::test
