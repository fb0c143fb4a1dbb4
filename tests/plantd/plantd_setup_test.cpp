// ctracc-plantd's set-up from the daemon's YAML and its command line: the plant where the
// trajectory starts, interface renaming, fault options over hal.plantd, the fault injections of
// hal.plantd.faults and their errors, and the executable's exit statuses for bad input.

#include "ctracc/app/plantd_setup.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <utility>

#include "../config/config_test_support.hpp"
#include "ctracc/config/config_error.hpp"

namespace ctracc::app {
namespace {

namespace ds = hal::protocol::cia402;

const std::string kDir = CTRACC_SOURCE_DIR "/tests/fixtures/config/";

TEST(PlantdSetup, EmulatesTheConfiguredDrivesAroundThePlantAtTheTrajectoryStart) {
  const config::Config c = config::load_config_file(kDir + "socketcan_cia402.yaml");
  const PlantdSetup s = make_plantd(c, {});
  EXPECT_EQ(s.interfaces, std::vector<std::string>{"vcan0"});
  ASSERT_EQ(s.drives->dof(), 2u);
  // qd1(0) = 0.5 cos 0 + 0.2 sin 0, qd2(0) = -0.2 sin 0 - 0.5 cos 0: the paper's start, at rest.
  EXPECT_DOUBLE_EQ(s.drives->plant().q()[0], 0.5);
  EXPECT_DOUBLE_EQ(s.drives->plant().q()[1], -0.5);
  EXPECT_DOUBLE_EQ(s.drives->plant().dq().norm(), 0.0);
  // RK4 at period / hal.sim.substeps, one sub-step per piece.
  EXPECT_DOUBLE_EQ(s.drives->options().max_step_s, 1.0 / (250 * 10));
  EXPECT_EQ(s.drives->plant().options().substeps, 1);
  EXPECT_EQ(s.drives->options().joints[1].name, "joint2");
  EXPECT_EQ(s.drives->cia402(0)->rated_torque_mNm(), 2500u);  // hal.plantd.rated_torque_Nm
  EXPECT_EQ(s.drives->cia402(1)->rated_torque_mNm(), 1500u);
  EXPECT_NE(s.description.find("joint1: cia402 node 1 on vcan0"), std::string::npos)
      << s.description;
}

TEST(PlantdSetup, InterfacesAreRenamedInOrderAndStoredMappingsKept) {
  const config::Config c = config::load_config_file(kDir + "socketcan_custom_pdo.yaml");
  PlantdOptions o;
  o.interfaces = {"vcan1", "vcan0"};
  const PlantdSetup s = make_plantd(c, o);
  EXPECT_EQ(s.interfaces, (std::vector<std::string>{"vcan1", "vcan0"}));
  EXPECT_EQ(s.drives->options().joints[0].interface, "vcan1");
  EXPECT_EQ(s.drives->options().joints[1].interface, "vcan0");
  // The stored TPDO3 with a gap (dummy mapping) and its explicit COB-ID; 6076h from the units.
  ASSERT_NE(s.drives->cia402(0)->tpdo(2), nullptr);
  EXPECT_EQ(ds::describe(*s.drives->cia402(0)->tpdo(2)), "TPDO3 0x3A5: torque_actual@2 (4 bytes)");
  EXPECT_EQ(s.drives->cia402(0)->rated_torque_mNm(), 3200u);
  ASSERT_NE(s.drives->mit(1), nullptr);
  EXPECT_EQ(s.drives->mit(1)->options().master_id, 0x100u);

  o.interfaces = {"vcan0"};
  try {
    make_plantd(c, o);
    FAIL() << "one --interface for two interfaces";
  } catch (const PlantdUsageError& e) {
    EXPECT_NE(std::string(e.what()).find("uses 2 interface(s) (can0, can1)"), std::string::npos)
        << e.what();
  }
}

TEST(PlantdSetup, FaultOptionsOverrideTheYaml) {
  const config::Config c = config::load_config_file(kDir + "socketcan_custom_pdo.yaml");
  PlantdOptions o;
  o.faults = {{"drive-fault", "2:0x4310@1.25"}, {"stop-after", "9"}};
  const PlantdSetup s = make_plantd(c, o);
  const sim::InjectedFaults& f = s.drives->options().settings.faults;
  EXPECT_EQ(f.fault_joint, 1);
  EXPECT_EQ(f.fault_code, 0x4310);
  EXPECT_DOUBLE_EQ(f.fault_after_s, 1.25);
  EXPECT_DOUBLE_EQ(f.stop_after_s, 9);
  EXPECT_DOUBLE_EQ(f.drop_fraction, 0.05);  // from hal.plantd
}

TEST(PlantdSetup, FaultOptionSyntax) {
  sim::InjectedFaults f;
  apply_fault_option(f, "drop-replies", "0.25@1.5", 2);
  EXPECT_DOUBLE_EQ(f.drop_fraction, 0.25);
  EXPECT_DOUBLE_EQ(f.drop_after_s, 1.5);
  apply_fault_option(f, "delay-replies", "0.02", 2);
  EXPECT_DOUBLE_EQ(f.delay_s, 0.02);
  EXPECT_DOUBLE_EQ(f.delay_after_s, 0.0);
  apply_fault_option(f, "silence", "2@3", 2);
  EXPECT_EQ(f.silent_joint, 1);
  EXPECT_DOUBLE_EQ(f.silent_after_s, 3.0);
  apply_fault_option(f, "drive-fault", "1", 2);
  EXPECT_EQ(f.fault_joint, 0);
  EXPECT_EQ(f.fault_code, 0x2310);  // default: continuous over-current
  apply_fault_option(f, "drive-fault", "1:12816@2", 2);
  EXPECT_EQ(f.fault_code, 0x3210);
  apply_fault_option(f, "seed", "0x10", 2);
  EXPECT_EQ(f.seed, 16u);

  const struct {
    const char* option;
    const char* value;
    const char* error;
  } bad[] = {
      {"drop-replies", "1.5", "1.5 is outside [0, 1]"},
      {"drop-replies", "0.1@-1", "-1 is outside [0, 1e+09]"},
      {"delay-replies", "abc", "'abc' is not a number"},
      {"silence", "3", "3 is outside [1, 2]"},
      {"silence", "0", "0 is outside [1, 2]"},
      {"drive-fault", "1:0x10000", "65536 is outside [1, 65535]"},
      {"drive-fault", "x", "'x' is not a non-negative integer"},
      {"stop-after", "", "'' is not a number"},
      {"seed", "-1", "'-1' is not a non-negative integer"},
      {"bogus", "1", "unknown fault option --bogus"},
  };
  for (const auto& b : bad) {
    try {
      apply_fault_option(f, b.option, b.value, 2);
      ADD_FAILURE() << b.option << " " << b.value << " accepted";
    } catch (const PlantdUsageError& e) {
      EXPECT_NE(std::string(e.what()).find(b.error), std::string::npos) << e.what();
    }
  }
}

// The drive-side faults of hal.plantd.faults reach the emulation (docs/CONFIG.md); joint 1 is a
// CiA 402 drive, joint 2 an MIT actuator in socketcan_custom_pdo.yaml.
TEST(PlantdSetup, DriveFaultInjectionsFromTheYaml) {
  const std::string plantd = "    rated_torque_Nm: [2.5, 1.5]";
  config::test::VariantFile v(
      kDir + "socketcan_cia402.yaml",
      {{plantd, plantd + "\n    faults:\n"
                         "      silence: {joint: 2, from_power_on: true}\n"
                         "      mute_heartbeat: {joint: 1, after_s: 1.5, for_s: 0.25}\n"
                         "      mode_stuck: {joint: 2}\n"
                         "      sdo_abort: {joint: 1, index: 0x6060, code: 0x06090030}\n"
                         "      device_type: {joint: 2, value: 0x191}\n"}});
  const PlantdSetup s = make_plantd(config::load_config_file(v.path()), {});
  const sim::InjectedFaults& f = s.drives->options().settings.faults;
  EXPECT_EQ(f.silent_joint, 1);
  EXPECT_TRUE(f.silent_from_power_on);
  EXPECT_EQ(f.mute_heartbeat_joint, 0);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_after_s, 1.5);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_for_s, 0.25);
  EXPECT_EQ(f.mode_stuck_joint, 1);
  EXPECT_EQ(f.sdo_abort_joint, 0);
  EXPECT_EQ(f.sdo_abort_index, 0x6060);
  EXPECT_EQ(f.sdo_abort_code, 0x06090030u);
  EXPECT_EQ(f.device_type_joint, 1);
  EXPECT_EQ(f.device_type, 0x191u);

  // Absent, none of them; the defaults as documented.
  const config::Config plain = config::load_config_file(kDir + "socketcan_cia402.yaml");
  const sim::InjectedFaults& d = plain.hal.plantd.faults;
  EXPECT_FALSE(d.silent_from_power_on);
  EXPECT_EQ(d.mute_heartbeat_joint, -1);
  EXPECT_EQ(d.mute_heartbeat_for_s, sim::InjectedFaults::kNever);
  EXPECT_EQ(d.mode_stuck_joint, -1);
  EXPECT_EQ(d.sdo_abort_joint, -1);
  EXPECT_EQ(d.sdo_abort_code, 0x08000000u);
  EXPECT_EQ(d.device_type_joint, -1);
  // A mute of 1 s from the start only: for_s left out is for ever.
  config::test::VariantFile forever(
      kDir + "socketcan_cia402.yaml",
      {{plantd, plantd + "\n    faults: {mute_heartbeat: {joint: 2, after_s: 1}}"}});
  EXPECT_EQ(config::load_config_file(forever.path()).hal.plantd.faults.mute_heartbeat_for_s,
            sim::InjectedFaults::kNever);
}

TEST(PlantdSetup, BadDriveFaultInjectionsAreConfigErrors) {
  const struct {
    const char* file;
    const char* faults;
    const char* key;
    const char* reason;
  } bad[] = {
      {"socketcan_cia402.yaml", "{silence: {joint: 1, after_s: 2, from_power_on: true}}",
       "hal.plantd.faults.silence.after_s", "give after_s or from_power_on: true, not both"},
      {"socketcan_cia402.yaml", "{silence: {joint: 1, from_power_on: yes please}}",
       "hal.plantd.faults.silence.from_power_on", "expected true or false"},
      {"socketcan_cia402.yaml", "{mute_heartbeat: {after_s: 1}}",
       "hal.plantd.faults.mute_heartbeat.joint", "required key is missing"},
      {"socketcan_cia402.yaml", "{mute_heartbeat: {joint: 3}}",
       "hal.plantd.faults.mute_heartbeat.joint", "3 is out of range [1, 2]"},
      {"socketcan_cia402.yaml", "{mute_heartbeat: {joint: 1, for_s: 0}}",
       "hal.plantd.faults.mute_heartbeat.for_s", "must be > 0"},
      {"socketcan_cia402.yaml", "{mode_stuck: {joint: 1, after_s: 1}}",
       "hal.plantd.faults.mode_stuck.after_s", "unknown key"},
      {"socketcan_cia402.yaml", "{sdo_abort: {joint: 1, code: 0x06090030}}",
       "hal.plantd.faults.sdo_abort.index", "required key is missing"},
      {"socketcan_cia402.yaml", "{sdo_abort: {joint: 1, index: 0}}",
       "hal.plantd.faults.sdo_abort.index", "0 is no object index"},
      {"socketcan_cia402.yaml", "{sdo_abort: {joint: 1, index: 0x10000}}",
       "hal.plantd.faults.sdo_abort.index", "65536 is out of range [0, 65535]"},
      {"socketcan_cia402.yaml", "{sdo_abort: {joint: 1, index: 0x6060, code: 0}}",
       "hal.plantd.faults.sdo_abort.code", "0 is out of range [1, 4294967295]"},
      {"socketcan_cia402.yaml", "{device_type: {joint: 1, value: -1}}",
       "hal.plantd.faults.device_type.value", "-1 is out of range [0, 4294967295]"},
      {"socketcan_custom_pdo.yaml", "{mode_stuck: {joint: 2}}",
       "hal.plantd.faults.mode_stuck.joint",
       "joint 2 is an MIT joint; this fault needs a CiA 402 drive"},
  };
  for (const auto& b : bad) {
    const std::string file = kDir + b.file;
    const std::string anchor = std::string(b.file) == "socketcan_cia402.yaml"
                                   ? "    rated_torque_Nm: [2.5, 1.5]"
                                   : "    mit_timeout_s: 0.25";
    std::string text = config::test::read_text(file);
    // The custom file has faults already: its own are replaced by the bad ones.
    std::vector<std::pair<std::string, std::string>> edits = {
        {anchor, anchor + "\n    faults: " + b.faults}};
    if (std::string(b.file) == "socketcan_custom_pdo.yaml") {
      const auto from = text.find("    faults:\n");
      const auto to = text.find("safety:");
      ASSERT_NE(from, std::string::npos);
      edits.push_back({text.substr(from, to - from), ""});
    }
    config::test::VariantFile v(file, edits);
    try {
      config::load_config_file(v.path());
      ADD_FAILURE() << b.faults << " accepted";
    } catch (const config::ConfigError& e) {
      EXPECT_EQ(e.key_path(), b.key) << b.faults << ": " << e.what();
      EXPECT_NE(e.reason().find(b.reason), std::string::npos) << b.faults << ": " << e.what();
    }
  }
}

TEST(PlantdSetup, ANonSocketCanConfigurationIsRefused) {
  const config::Config c = config::load_config_file(kDir + "daemon_sim.yaml");
  try {
    make_plantd(c, {});
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.key_path(), "hal.socketcan");
  }
}

std::pair<int, std::string> run_plantd(const std::string& args) {
  const std::string cmd = CTRACC_BINARY_DIR "/src/app/ctracc-plantd " + args + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[512];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST(PlantdExecutable, ExitStatusesForBadInput) {
  const std::string cfg = " --config " + kDir + "socketcan_cia402.yaml";
  {
    const auto [status, out] = run_plantd("--config " + kDir + "socketcan_bad_unknown_key.yaml");
    EXPECT_EQ(status, 2) << out;
    EXPECT_NE(out.find("heartbeat_ms: unknown key"), std::string::npos) << out;
  }
  {
    const auto [status, out] = run_plantd(cfg + " --silence 3");
    EXPECT_EQ(status, 2) << out;
    EXPECT_NE(out.find("--silence 3: 3 is outside [1, 2]"), std::string::npos) << out;
  }
  {
    const auto [status, out] = run_plantd(cfg + " --duration 0.2 --interface nosuchcan0");
    EXPECT_EQ(status, 1) << out;
    EXPECT_NE(out.find("CAN interface 'nosuchcan0'"), std::string::npos) << out;
  }
  {
    const auto [status, out] = run_plantd("--help");
    EXPECT_EQ(status, 0);
    EXPECT_NE(out.find("--drive-fault"), std::string::npos) << out;
  }
}

}  // namespace
}  // namespace ctracc::app
