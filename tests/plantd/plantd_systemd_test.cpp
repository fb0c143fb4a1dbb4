// systemd/ctracc-plantd.service checked by systemd's own tool (systemd-analyze verify and its
// exposure score), and the systemd-networkd files of vcan0 for what they must say.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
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
const std::string kPlantd = CTRACC_BINARY_DIR "/src/app/ctracc-plantd";

TEST(PlantdSystemd, UnitSettings) {
  auto s = unit_file_settings(read_whole_file(kSystemd + "ctracc-plantd.service"));
  EXPECT_EQ(s["Service.Type"], "notify");
  EXPECT_EQ(s["Service.ExecStart"],
            "/usr/bin/ctracc-plantd --config /etc/ctracc/ctracc.yaml --fifo-priority 50");
  EXPECT_EQ(s["Unit.BindsTo"], "sys-subsystem-net-devices-vcan0.device");
  EXPECT_EQ(s["Unit.Before"], "ctraccd.service");
  EXPECT_EQ(s["Service.RestartPreventExitStatus"], "2");  // a refused configuration
  EXPECT_EQ(s["Service.RestrictAddressFamilies"], "AF_UNIX AF_CAN AF_NETLINK");
  EXPECT_EQ(s["Service.PrivateNetwork"], "") << "SocketCAN lives in the host namespace";
  EXPECT_EQ(s["Service.LimitRTPRIO"], "50");
  EXPECT_EQ(s["Service.RestrictRealtime"], "no");
}

TEST(PlantdSystemd, SystemdAnalyzeVerifiesTheUnit) {
  if (run_command("command -v systemd-analyze").status != 0) GTEST_SKIP() << "no systemd-analyze";
  if (access(kPlantd.c_str(), X_OK) != 0) GTEST_SKIP() << "ctracc-plantd not built";
  // A copy whose ExecStart= binary exists here (verify refuses a missing one).
  const std::string dir = ::testing::TempDir() + "/plantd_unit_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string unit =
      unit_copy_running(read_whole_file(kSystemd + "ctracc-plantd.service"),
                        "/usr/bin/ctracc-plantd", kPlantd, dir, "ctracc-plantd.service");
  ASSERT_NE(unit, "") << "no ExecStart=/usr/bin/ctracc-plantd";
  const CommandResult v = run_command("cd " + dir + " && systemd-analyze verify --man=no " + unit);
  EXPECT_EQ(v.status, 0) << v.out << v.err;
  EXPECT_THAT((v.out + v.err), Not(HasSubstr("ctracc-plantd.service"))) << v.out << v.err;
  std::string report;
  const double exposure = unit_exposure(unit, &report);
  ASSERT_GE(exposure, 0.0) << report;
  EXPECT_LE(exposure, 2.0) << report;
  // The check can fail: a misspelt setting is reported.
  std::ofstream(unit, std::ios::app) << "\n[Service]\nProtectSytem=strict\n";
  const CommandResult bad = run_command("systemd-analyze verify --man=no " + unit);
  EXPECT_THAT((bad.out + bad.err), HasSubstr("ProtectSytem")) << bad.out << bad.err;
  std::filesystem::remove_all(dir);
}

TEST(PlantdSystemd, NetworkdFilesMakeAndRaiseVcan0) {
  auto netdev = unit_file_settings(read_whole_file(kSystemd + "80-vcan0.netdev"));
  EXPECT_EQ(netdev["NetDev.Name"], "vcan0");
  EXPECT_EQ(netdev["NetDev.Kind"], "vcan");
  auto network = unit_file_settings(read_whole_file(kSystemd + "80-vcan0.network"));
  EXPECT_EQ(network["Match.Name"], "vcan0");
  EXPECT_EQ(network["Link.RequiredForOnline"], "no");
  // Nothing else: a vcan has no bit timing and no addresses.
  EXPECT_EQ(netdev.size(), 2u);
  EXPECT_EQ(network.size(), 2u);
}

}  // namespace
}  // namespace ctracc::test
