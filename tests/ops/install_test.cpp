// `cmake --install` of this build tree into a temporary prefix (and with DESTDIR): every file in
// its place, the unit pointing at the installed daemon and configuration, and the installed
// default configuration loadable as it is.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../app/run_command.hpp"
#include "ctracc/config/config.hpp"
#include "socket_test_support.hpp"

namespace ctracc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

namespace fs = std::filesystem;

CommandResult install(const std::string& prefix, const std::string& destdir = "") {
  std::string command = std::string(destdir.empty() ? "" : "DESTDIR=" + destdir + " ") +
                        "'" CTRACC_CMAKE_COMMAND "' --install '" CTRACC_BINARY_DIR "' --prefix '" +
                        prefix + "'";
  return run_command(command);
}

bool executable(const fs::path& p) {
  return ::access(p.c_str(), X_OK) == 0;
}

TEST(Install, PutsEveryFileInItsPlace) {
  TempDirectory dir;
  const fs::path prefix = dir.file("prefix");
  const CommandResult r = install(prefix);
  ASSERT_EQ(r.status, 0) << r.out << r.err;

  for (const char* binary : {"ctraccd", "ctraccctl", "ctracc"}) {
    EXPECT_TRUE(executable(prefix / "bin" / binary)) << binary;
  }
  const fs::path unit = prefix / "lib/systemd/system/ctraccd.service";
  ASSERT_TRUE(fs::is_regular_file(unit));
  const std::string unit_text = read_whole_file(unit);
  EXPECT_THAT(unit_text,
              HasSubstr("\nExecStart=" + (prefix / "bin/ctraccd").string() + " --config " +
                        (prefix / "etc/ctracc/ctracc.yaml").string() + "\n"))
      << unit_text;
  EXPECT_EQ(file_mode(unit), 0644u);
  EXPECT_EQ(read_whole_file(prefix / "lib/sysusers.d/ctracc.conf"),
            read_whole_file(CTRACC_SOURCE_DIR "/systemd/ctracc.sysusers.conf"));
  EXPECT_TRUE(fs::is_regular_file(prefix / "share/ctracc/examples/paper/two_link.yaml"));
  EXPECT_TRUE(fs::is_regular_file(prefix / "share/ctracc/examples/urdf/two_link_paper.urdf"));
  EXPECT_TRUE(fs::is_regular_file(prefix / "share/doc/ctracc/OPERATIONS.md"));

  // The default configuration names the installed URDFs and the unit's directories, and loads.
  const fs::path yaml = prefix / "etc/ctracc/ctracc.yaml";
  ASSERT_TRUE(fs::is_regular_file(yaml));
  const config::Config c = config::load_config_file(yaml);
  EXPECT_EQ(c.robot.urdf,
            (prefix / "share/ctracc/examples/urdf/two_link_paper_nominal.urdf").string());
  EXPECT_EQ(c.hal.sim.urdf, (prefix / "share/ctracc/examples/urdf/two_link_paper.urdf").string());
  EXPECT_EQ(c.control_socket.path, "/run/ctracc/ctracc.sock");
  EXPECT_EQ(c.control_socket.mode, 0660u);
  EXPECT_EQ(c.state_dir, "/var/lib/ctracc");
  EXPECT_EQ(c.telemetry.log_path, "/var/log/ctracc/telemetry.csv");
  EXPECT_EQ(c.dof(), 2u);
  // The tuned gains (config/paper/tuned.yaml), with which the arm tracks: over 7 s of the
  // paper's trajectory the error stays below 0.1 rad on both joints (the paper's printed gains
  // leave it stuck, errors of about 1 rad; docs/PAPER.md).
  EXPECT_DOUBLE_EQ(c.controller.Kp(0, 0), 40000.0);
  EXPECT_DOUBLE_EQ(c.controller.Kv(1, 1), 400.0);
  const CommandResult sim = run_command((prefix / "bin/ctracc").string() + " sim --config " +
                                        yaml.string() + " --duration 7 --json");
  ASSERT_EQ(sim.status, 0) << sim.err;
  const nlohmann::json metrics = nlohmann::json::parse(sim.out);
  for (const nlohmann::json& joint : metrics["joints"]) {
    EXPECT_LT(joint["max_abs_e"].get<double>(), 0.1) << sim.out;
  }
  EXPECT_THAT(read_whole_file(yaml), HasSubstr("# For real drives: robot.urdf is your arm's URDF"));

  // The installed daemon accepts it.
  const CommandResult check = run_command((prefix / "bin/ctraccd").string() + " --config " +
                                          yaml.string() + " --check-config");
  EXPECT_EQ(check.status, 0) << check.out << check.err;

  // The installed unit verifies as it is: its ExecStart= exists.
  if (run_command("command -v systemd-analyze >/dev/null").status == 0) {
    const CommandResult v = run_command("systemd-analyze verify --man=no " + unit.string());
    EXPECT_EQ(v.status, 0) << v.out << v.err;
    EXPECT_THAT((v.out + v.err), Not(HasSubstr("ctraccd.service"))) << v.out << v.err;
  }

  // Installing again keeps an edited configuration.
  { std::ofstream(yaml, std::ios::app) << "# edited by the operator\n"; }
  const CommandResult again = install(prefix);
  ASSERT_EQ(again.status, 0) << again.out << again.err;
  EXPECT_THAT(read_whole_file(yaml), HasSubstr("# edited by the operator"));
  EXPECT_THAT(again.out, HasSubstr("Keeping the existing"));
}

TEST(Install, ThePrefixUsrWithDestdirIsWhatAPackageShips) {
  TempDirectory dir;
  const fs::path root = dir.file("root");
  const CommandResult r = install("/usr", root);
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_TRUE(executable(root / "usr/bin/ctraccd"));
  EXPECT_TRUE(executable(root / "usr/bin/ctraccctl"));
  // /usr means /etc for the configuration, and the unit as it is in the repository.
  EXPECT_EQ(read_whole_file(root / "usr/lib/systemd/system/ctraccd.service"),
            read_whole_file(CTRACC_SOURCE_DIR "/systemd/ctraccd.service"));
  EXPECT_TRUE(fs::is_regular_file(root / "usr/lib/sysusers.d/ctracc.conf"));
  const std::string yaml = read_whole_file(root / "etc/ctracc/ctracc.yaml");
  EXPECT_THAT(yaml, HasSubstr("urdf: /usr/share/ctracc/examples/urdf/two_link_paper_nominal.urdf"))
      << yaml;
  EXPECT_FALSE(fs::exists(root / "usr/etc"));
}

}  // namespace
}  // namespace ctracc::test
