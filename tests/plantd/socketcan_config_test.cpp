// hal.socketcan and hal.plantd from YAML: every key of the good fixtures arrives in the typed
// options; each bad fixture (and each bad variant below) is refused with FILE: key.path: reason;
// `ctraccd --check-config` refuses a loop rate the bus cannot carry.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"

namespace ctracc::config {
namespace {

using ::testing::HasSubstr;

namespace cia402 = hal::protocol::cia402;

const std::string kDir = CTRACC_SOURCE_DIR "/tests/fixtures/config/";

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The message of the ConfigError that loading `path` throws ("" if it loads).
std::string error_of(const std::string& path) {
  try {
    load_config_file(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// socketcan_cia402.yaml with one text replaced, written beside the fixtures' relative URDF
// paths (in a temporary directory holding a copy of the tree's layout).
class Variant {
 public:
  Variant(const std::string& from, const std::string& to) {
    std::string text = read_file(kDir + "socketcan_cia402.yaml");
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    const std::string urdf = CTRACC_SOURCE_DIR "/config/urdf/";
    for (const char* rel : {"../../../config/urdf/"}) {
      for (auto p = text.find(rel); p != std::string::npos; p = text.find(rel))
        text.replace(p, std::string(rel).size(), urdf);
    }
    path_ = ::testing::TempDir() + "/socketcan_variant_" + std::to_string(getpid()) + "_" +
            std::to_string(counter_++) + ".yaml";
    std::ofstream(path_) << text;
  }
  ~Variant() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }
  std::string error() const { return error_of(path_); }

 private:
  std::string path_;
  static inline int counter_ = 0;
};

TEST(SocketCanConfig, TheEndToEndFixtureArrivesAsBusOptions) {
  const Config c = load_config_file(kDir + "socketcan_cia402.yaml");
  EXPECT_EQ(c.hal.type, HalType::kSocketCan);
  const hal::SocketCanBusOptions& o = c.hal.socketcan;
  ASSERT_EQ(o.joints.size(), 2u);
  EXPECT_DOUBLE_EQ(o.loop_rate_hz, 250.0);  // loop.rate_hz
  ASSERT_EQ(o.interfaces.size(), 1u);
  EXPECT_EQ(o.interfaces[0].name, "vcan0");
  EXPECT_DOUBLE_EQ(o.interfaces[0].bitrate_bps, 1e6);
  EXPECT_DOUBLE_EQ(o.response_timeout_s, 1.0);
  EXPECT_DOUBLE_EQ(o.enable_timeout_s, 2.0);  // default
  EXPECT_EQ(o.host_node_id, 127);             // default
  for (std::size_t k = 0; k < 2; ++k) {
    const hal::SocketCanJointOptions& j = o.joints[k];
    EXPECT_EQ(j.interface, "vcan0");  // joint_defaults: the first interface
    EXPECT_EQ(j.node_id, k + 1);
    EXPECT_EQ(j.protocol, hal::DriveProtocol::kCia402);
    EXPECT_DOUBLE_EQ(j.units.counts_per_rev, 131072);
    EXPECT_DOUBLE_EQ(j.units.gear_ratio, 100);
    EXPECT_TRUE(j.cia402.fault_reset);
    EXPECT_DOUBLE_EQ(j.cia402.heartbeat_period_s, 0.1);
    EXPECT_DOUBLE_EQ(j.cia402.heartbeat_timeout_s, 1.0);
    EXPECT_DOUBLE_EQ(j.cia402.host_heartbeat_timeout_s, 0.5);
    EXPECT_EQ(j.cia402.pdo.tpdos.size(), 2u);  // full
  }
  EXPECT_EQ(o.joints[0].units.direction, 1);
  EXPECT_EQ(o.joints[1].units.direction, -1);  // the joint's own units over joint_defaults
  EXPECT_EQ(c.hal.plantd.rated_torque_Nm, (std::vector<double>{2.5, 1.5}));
  EXPECT_EQ(c.hal.plantd.faults.fault_joint, -1);
  // The bus-load estimate at 250 Hz: two full drives, SYNC and heartbeats.
  ASSERT_EQ(c.hal.socketcan_bus_load.size(), 1u);
  EXPECT_TRUE(c.hal.socketcan_bus_load[0].ok);
  EXPECT_NEAR(c.hal.socketcan_bus_load[0].load.bits_per_tick, 715.4, 0.1);
  EXPECT_THAT(c.hal.socketcan_bus_load[0].message, HasSubstr("vcan0"));
}

TEST(SocketCanConfig, EveryKeyOfTheFullFixture) {
  const Config c = load_config_file(kDir + "socketcan_custom_pdo.yaml");
  const hal::SocketCanBusOptions& o = c.hal.socketcan;
  ASSERT_EQ(o.interfaces.size(), 2u);
  EXPECT_DOUBLE_EQ(o.interfaces[1].bitrate_bps, 500e3);
  EXPECT_TRUE(o.interfaces[1].fd_frames);
  EXPECT_FALSE(o.interfaces[0].fd_frames);
  EXPECT_DOUBLE_EQ(o.max_bus_utilization, 0.7);
  EXPECT_EQ(o.host_node_id, 100);
  EXPECT_DOUBLE_EQ(o.host_heartbeat_period_s, 0.02);
  EXPECT_DOUBLE_EQ(o.response_timeout_s, 0.25);
  EXPECT_DOUBLE_EQ(o.enable_timeout_s, 3.0);
  EXPECT_EQ(o.receive_buffer_bytes, 512 * 1024);
  EXPECT_FALSE(o.kernel_timestamps);

  const hal::SocketCanJointOptions& a = o.joints[0];
  EXPECT_EQ(a.interface, "can0");
  EXPECT_EQ(a.node_id, 5);
  EXPECT_DOUBLE_EQ(a.units.counts_per_rev, 4096);
  EXPECT_DOUBLE_EQ(a.units.velocity_counts_per_rev, 40960);
  EXPECT_DOUBLE_EQ(a.units.gear_ratio, 50);
  EXPECT_EQ(a.units.direction, -1);
  EXPECT_DOUBLE_EQ(a.units.offset_rad, 0.1);
  EXPECT_DOUBLE_EQ(a.units.rated_torque_Nm, 3.2);
  EXPECT_FALSE(a.cia402.configure_pdos);
  EXPECT_FALSE(a.cia402.check_device_type);
  EXPECT_TRUE(a.cia402.reset_communication);
  EXPECT_TRUE(a.cia402.fault_reset);
  EXPECT_DOUBLE_EQ(a.cia402.heartbeat_period_s, 0.05);
  EXPECT_DOUBLE_EQ(a.cia402.heartbeat_timeout_s, 0.2);
  EXPECT_DOUBLE_EQ(a.cia402.host_heartbeat_timeout_s, 0.1);
  EXPECT_EQ(a.cia402.consumer_subindex, 2);
  ASSERT_EQ(a.cia402.pdo.tpdos.size(), 2u);
  EXPECT_EQ(cia402::describe(cia402::make_pdo_map(a.cia402.pdo.tpdos[0], true, 5)),
            "TPDO1 0x185: statusword@0 position_actual@2 (6 bytes)");
  EXPECT_EQ(cia402::describe(cia402::make_pdo_map(a.cia402.pdo.tpdos[1], true, 5)),
            "TPDO3 0x3A5: torque_actual@2 (4 bytes)");

  const hal::SocketCanJointOptions& b = o.joints[1];
  EXPECT_EQ(b.protocol, hal::DriveProtocol::kMit);
  EXPECT_EQ(b.interface, "can1");
  EXPECT_EQ(b.node_id, 9);
  EXPECT_EQ(b.mit.master_id, 0x100u);
  EXPECT_TRUE(b.mit.set_zero_on_start);
  EXPECT_DOUBLE_EQ(b.mit.ranges.p_max_rad, 95.5);
  EXPECT_DOUBLE_EQ(b.mit.ranges.v_min_rad_s, -30);
  EXPECT_DOUBLE_EQ(b.mit.ranges.t_max_Nm, 48);
  EXPECT_DOUBLE_EQ(b.units.gear_ratio, 6);
  EXPECT_DOUBLE_EQ(b.units.offset_rad, -0.2);

  const sim::DriveEmulatorSettings& p = c.hal.plantd;
  EXPECT_EQ(p.rated_torque_Nm, (std::vector<double>{3.2, 1.0}));
  EXPECT_DOUBLE_EQ(p.mit_timeout_s, 0.25);
  EXPECT_EQ(p.faults.seed, 42u);
  EXPECT_DOUBLE_EQ(p.faults.drop_fraction, 0.05);
  EXPECT_DOUBLE_EQ(p.faults.drop_after_s, 1);
  EXPECT_DOUBLE_EQ(p.faults.delay_s, 0.01);
  EXPECT_DOUBLE_EQ(p.faults.delay_after_s, 2);
  EXPECT_EQ(p.faults.silent_joint, 1);
  EXPECT_DOUBLE_EQ(p.faults.silent_after_s, 3);
  EXPECT_EQ(p.faults.fault_joint, 0);
  EXPECT_DOUBLE_EQ(p.faults.fault_after_s, 4);
  EXPECT_EQ(p.faults.fault_code, 0x3210);
  EXPECT_DOUBLE_EQ(p.faults.stop_after_s, 5);
  // One estimate per interface; the 500 kbit/s one carries the MIT frames only.
  ASSERT_EQ(c.hal.socketcan_bus_load.size(), 2u);
  EXPECT_NEAR(c.hal.socketcan_bus_load[1].load.bus_time_s, 250.0 / 500e3, 1e-12);
}

TEST(SocketCanConfig, BadFixturesNameTheKey) {
  const auto expect = [](const std::string& file, const std::string& part) {
    const std::string e = error_of(kDir + file);
    EXPECT_THAT(e, HasSubstr(part)) << file << ": " << e;
    EXPECT_EQ(e.rfind(kDir + file + ": ", 0), 0u) << e;  // FILE: first
  };
  expect("socketcan_bad_bus_load.yaml", ": hal.socketcan: can0: ");
  expect("socketcan_bad_bus_load.yaml", "fits up to 1133 Hz");
  expect("socketcan_bad_unknown_key.yaml",
         ": hal.socketcan.joints[1].cia402.heartbeat_ms: unknown key (line 32)");
  expect("socketcan_bad_id_collision.yaml", ": hal.socketcan: SocketCAN bus: CAN-ID 000h on can0");
  expect("socketcan_bad_missing_section.yaml",
         ": hal.socketcan: type socketcan needs the hal.socketcan section");
}

TEST(SocketCanConfig, BadValuesAreRefusedWithTheirKeyPath) {
  const struct {
    const char* from;
    const char* to;
    const char* error;
  } cases[] = {
      {"{node_id: 1}", "{node_id: 200}",
       "hal.socketcan.joints[0].node_id: 200 is not a CANopen node-ID (1..127)"},
      {"{node_id: 1}", "{node_id: 2}", "CAN-ID 082h on vcan0 is used by joint 'joint1'"},
      {"      - {node_id: 1}\n", "",
       "hal.socketcan.joints: expected a list of 2 drives, one per robot joint"},
      {"pdo: full,", "pdo: fancy,",
       "hal.socketcan.joint_defaults.cia402.pdo: 'fancy' is not one of: full, compact, minimal"},
      {"protocol: cia402", "protocol: cia403",
       "hal.socketcan.joint_defaults.protocol: 'cia403' is not one of: cia402, mit"},
      {"{node_id: 1}", "{node_id: 1, mit: {master_id: 5}}",
       "hal.socketcan.joints[0].mit: only with protocol: mit"},
      {"{node_id: 1}", "{node_id: 1, interface: can1}",
       "hal.socketcan.joints[0].interface: 'can1' is not in hal.socketcan.interfaces"},
      {"{node_id: 2, units: {direction: -1}}", "{node_id: 2, units: {direction: 0}}",
       "hal.socketcan.joints[1].units.direction: must be 1 or -1"},
      {"counts_per_rev: 131072", "counts_per_rev: 0",
       "hal.socketcan.joint_defaults.units.counts_per_rev: 0 is out of range (0, 1e+12]"},
      {"bitrate_bps: 1000000", "bitrate_bps: 2000000",
       "hal.socketcan.interfaces[0].bitrate_bps: 2e+06 is out of range [10000, 1e+06]"},
      {"response_timeout_s: 1.0", "response_timeout_s: 0",
       "hal.socketcan.response_timeout_s: 0 is out of range (0, 60]"},
      {"host_heartbeat_timeout_s: 0.5}", "host_heartbeat_timeout_s: 0.01}",
       "host_heartbeat_timeout_s 0.010000 s needs a host heartbeat with a shorter period"},
      {"rated_torque_Nm: [2.5, 1.5]", "rated_torque_Nm: [2.5, 0]",
       "hal.plantd.rated_torque_Nm: every value must be in (0, 4294967.295] N m"},
      {"rated_torque_Nm: [2.5, 1.5]",
       "rated_torque_Nm: [2.5, 1.5]\n    faults: {silence: {joint: 3}}",
       "hal.plantd.faults.silence.joint: 3 is out of range [1, 2]"},
      {"rated_torque_Nm: [2.5, 1.5]",
       "rated_torque_Nm: [2.5, 1.5]\n    faults: {drop_replies: {fraction: 1.5}}",
       "hal.plantd.faults.drop_replies.fraction: 1.5 is out of range [0, 1]"},
      {"rated_torque_Nm: [2.5, 1.5]", "rated_torque_Nm: [2.5, 1.5]\n    faults: {stop: {}}",
       "hal.plantd.faults.stop.after_s: required key is missing"},
      {"rated_torque_Nm: [2.5, 1.5]",
       "rated_torque_Nm: [2.5, 1.5]\n    faults: {drive_fault: {joint: 1, code: 0x10000}}",
       "hal.plantd.faults.drive_fault.code: 65536 is out of range [1, 65535]"},
      {"rated_torque_Nm: [2.5, 1.5]", "rated_torque_Nm: [2.5, 1.5]\n    fault: {}",
       "hal.plantd.fault: unknown key"},
  };
  for (const auto& c : cases) {
    const Variant v(c.from, c.to);
    const std::string e = v.error();
    EXPECT_THAT(e, HasSubstr(c.error)) << c.to << "\n -> " << e;
    EXPECT_EQ(e.rfind(v.path() + ": ", 0), 0u) << e;
  }
}

TEST(SocketCanConfig, CustomPdoLayoutErrors) {
  const struct {
    const char* to;
    const char* error;
  } cases[] = {
      {"pdo: {rpdos: [{entries: [controlword, target_torque]}], tpdos: [{entries: [statusword, "
       "controlword]}]},",
       "hal.socketcan.joint_defaults.cia402.pdo.tpdos[0].entries: 'controlword' is not an "
       "object of a TPDO"},
      {"pdo: {rpdos: [{entries: [controlword, target_torque]}]},",
       "hal.socketcan.joint_defaults.cia402.pdo.tpdos: expected a non-empty list of PDOs"},
      {"pdo: {rpdos: [{entries: [controlword, target_torque]}], tpdos: [{number: 5, entries: "
       "[statusword]}]},",
       "hal.socketcan.joint_defaults.cia402.pdo.tpdos[0].number: 5 is out of range [1, 4]"},
      {"pdo: {rpdos: [{entries: [controlword, target_torque]}], tpdos: [{entries: [statusword, "
       "position_actual, velocity_actual]}]},",
       "ends beyond the 8 bytes of a classic CAN frame"},
  };
  for (const auto& c : cases) {
    const Variant v("pdo: full,", c.to);
    const std::string e = v.error();
    EXPECT_THAT(e, HasSubstr(c.error)) << c.to << "\n -> " << e;
  }
}

TEST(SocketCanConfig, CheckConfigRefusesARateTheBusCannotCarry) {
  const std::string daemon = CTRACC_BINARY_DIR "/src/app/ctraccd";
  const auto run = [&](const std::string& file) {
    const std::string cmd = daemon + " --check-config --config " + kDir + file + " 2>&1";
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    char buf[512];
    while (p && std::fgets(buf, sizeof buf, p)) out += buf;
    const int status = p ? pclose(p) : -1;
    return std::make_pair(WEXITSTATUS(status), out);
  };
  const auto [bad_status, bad] = run("socketcan_bad_bus_load.yaml");
  EXPECT_EQ(bad_status, 2) << bad;
  EXPECT_THAT(bad, HasSubstr("141.3 % of the bus (limit 80 %, fits up to 1133 Hz)")) << bad;
  const auto [good_status, good] = run("socketcan_cia402.yaml");
  EXPECT_EQ(good_status, 0) << good;
}

}  // namespace
}  // namespace ctracc::config
