// ctracc-plantd's set-up from the daemon's YAML and its command line: the plant where the
// trajectory starts, interface renaming, fault options over hal.plantd, the fault injections of
// hal.plantd.faults (YAML and options) and their errors, the start-up log's fault schedule, and
// the executable's exit statuses for bad input.

#include "ctracc/app/plantd_setup.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <utility>

#include "../config/config_test_support.hpp"
#include "ctracc/config/config_error.hpp"

namespace ctracc::app {
namespace {

using ::testing::HasSubstr;

namespace cia402 = hal::protocol::cia402;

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
  EXPECT_THAT(s.description, HasSubstr("joint1: cia402 node 1 on vcan0")) << s.description;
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
  EXPECT_EQ(cia402::describe(*s.drives->cia402(0)->tpdo(2)),
            "TPDO3 0x3A5: torque_actual@2 (4 bytes)");
  EXPECT_EQ(s.drives->cia402(0)->rated_torque_mNm(), 3200u);
  ASSERT_NE(s.drives->mit(1), nullptr);
  EXPECT_EQ(s.drives->mit(1)->options().master_id, 0x100u);

  o.interfaces = {"vcan0"};
  EXPECT_THAT([&] { make_plantd(c, o); }, ::testing::ThrowsMessage<PlantdUsageError>(
                                              HasSubstr("uses 2 interface(s) (can0, can1)")))
      << "one --interface for two interfaces";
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
    EXPECT_THAT([&] { apply_fault_option(f, b.option, b.value, 2); },
                ::testing::ThrowsMessage<PlantdUsageError>(HasSubstr(b.error)))
        << b.option << " " << b.value << " accepted";
  }
}

// The command-line forms of the injections of hal.plantd.faults (docs/CONFIG.md): joint 1 is a
// CiA 402 drive, joint 2 an MIT actuator, as in socketcan_custom_pdo.yaml.
TEST(PlantdSetup, DriveFaultInjectionOptionSyntax) {
  const std::vector<hal::DriveProtocol> protocols = {hal::DriveProtocol::kCia402,
                                                     hal::DriveProtocol::kMit};
  sim::InjectedFaults f;
  apply_fault_option(f, "silence", "2@power-on", 2, protocols);  // MIT too: it only transmits
  EXPECT_EQ(f.silent_joint, 1);
  EXPECT_TRUE(f.silent_from_power_on);
  EXPECT_DOUBLE_EQ(f.silent_after_s, 0.0);
  apply_fault_option(f, "silence", "1@2.5", 2, protocols);  // a time: no longer from power-on
  EXPECT_EQ(f.silent_joint, 0);
  EXPECT_FALSE(f.silent_from_power_on);
  EXPECT_DOUBLE_EQ(f.silent_after_s, 2.5);

  apply_fault_option(f, "mute-heartbeat", "1", 2, protocols);
  EXPECT_EQ(f.mute_heartbeat_joint, 0);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_after_s, 0.0);
  EXPECT_EQ(f.mute_heartbeat_for_s, sim::InjectedFaults::kNever);
  apply_fault_option(f, "mute-heartbeat", "1@1.5+0.25", 2, protocols);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_after_s, 1.5);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_for_s, 0.25);
  apply_fault_option(f, "mute-heartbeat", "1+2e+0", 2, protocols);  // an exponent's '+'
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_after_s, 0.0);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_for_s, 2.0);
  apply_fault_option(f, "mute-heartbeat", "1@1e+1", 2, protocols);  // FOR_S left out: kept
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_after_s, 10.0);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_for_s, 2.0);

  apply_fault_option(f, "mode-stuck", "1", 2, protocols);
  EXPECT_EQ(f.mode_stuck_joint, 0);

  apply_fault_option(f, "sdo-abort", "1:0x6060", 2, protocols);
  EXPECT_EQ(f.sdo_abort_joint, 0);
  EXPECT_EQ(f.sdo_abort_index, 0x6060);
  EXPECT_EQ(f.sdo_abort_code, 0x08000000u);  // default: general error
  apply_fault_option(f, "sdo-abort", "1:24666:0x06090030", 2, protocols);
  EXPECT_EQ(f.sdo_abort_index, 0x605A);
  EXPECT_EQ(f.sdo_abort_code, 0x06090030u);

  apply_fault_option(f, "device-type", "1", 2, protocols);
  EXPECT_EQ(f.device_type_joint, 0);
  EXPECT_EQ(f.device_type, 0x191u);  // default: profile 401, an I/O module
  apply_fault_option(f, "device-type", "1:0xFFFFFFFF", 2, protocols);
  EXPECT_EQ(f.device_type, 0xFFFFFFFFu);
  apply_fault_option(f, "device-type", "1:0", 2, protocols);
  EXPECT_EQ(f.device_type, 0u);

  // Without the protocols (unknown), joint 2 is taken.
  apply_fault_option(f, "mode-stuck", "2", 2);
  EXPECT_EQ(f.mode_stuck_joint, 1);

  const char* const mit = "joint 2 is an MIT joint; this fault needs a CiA 402 drive";
  const struct {
    const char* option;
    const char* value;
    std::string error;
  } bad[] = {
      {"silence", "x@power-on", "--silence x@power-on: 'x' is not a non-negative integer"},
      {"silence", "1@power", "--silence 1@power: 'power' is not a number"},
      {"silence", "3@power-on", "--silence 3@power-on: 3 is outside [1, 2]"},
      {"mute-heartbeat", "2", std::string("--mute-heartbeat 2: ") + mit},
      {"mute-heartbeat", "3", "--mute-heartbeat 3: 3 is outside [1, 2]"},
      {"mute-heartbeat", "1+0",
       "--mute-heartbeat 1+0: FOR_S must be > 0 (leave +FOR_S out for ever)"},
      {"mute-heartbeat", "1+x", "--mute-heartbeat 1+x: 'x' is not a number"},
      {"mute-heartbeat", "1@-1", "--mute-heartbeat 1@-1: -1 is outside [0, 1e+09]"},
      {"mute-heartbeat", "1+0.5@2", "--mute-heartbeat 1+0.5@2: '0.5@2' is not a number"},
      {"mode-stuck", "2", std::string("--mode-stuck 2: ") + mit},
      {"mode-stuck", "0", "--mode-stuck 0: 0 is outside [1, 2]"},
      {"mode-stuck", "", "--mode-stuck : '' is not a non-negative integer"},
      {"sdo-abort", "1", "--sdo-abort 1: give JOINT:INDEX[:CODE]; the object INDEX is missing"},
      {"sdo-abort", "1:", "--sdo-abort 1:: '' is not a non-negative integer"},
      {"sdo-abort", "1:0", "--sdo-abort 1:0: 0 is outside [1, 65535]"},
      {"sdo-abort", "1:0x10000", "--sdo-abort 1:0x10000: 65536 is outside [1, 65535]"},
      {"sdo-abort", "1:0x6060:0", "--sdo-abort 1:0x6060:0: 0 is outside [1, 4294967295]"},
      {"sdo-abort", "1:0x6060:0x100000000",
       "--sdo-abort 1:0x6060:0x100000000: 4294967296 is outside [1, 4294967295]"},
      {"sdo-abort", "1:0x6060:x", "--sdo-abort 1:0x6060:x: 'x' is not a non-negative integer"},
      {"sdo-abort", "2:0x6060", std::string("--sdo-abort 2:0x6060: ") + mit},
      {"sdo-abort", "3:0x6060", "--sdo-abort 3:0x6060: 3 is outside [1, 2]"},
      {"device-type", "2", std::string("--device-type 2: ") + mit},
      {"device-type", "1:-1", "--device-type 1:-1: '-1' is not a non-negative integer"},
      {"device-type", "1:0x100000000",
       "--device-type 1:0x100000000: 4294967296 is outside [0, 4294967295]"},
  };
  for (const auto& b : bad) {
    sim::InjectedFaults before;
    EXPECT_THAT([&] { apply_fault_option(before, b.option, b.value, 2, protocols); },
                ::testing::ThrowsMessage<PlantdUsageError>(::testing::Eq(b.error)))
        << b.option << " " << b.value << " accepted";
  }
}

// The options over the YAML's injections, and the start-up log's account of the effective ones.
TEST(PlantdSetup, DriveFaultInjectionOptionsOverrideTheYamlAndAreLogged) {
  const std::string plantd = "    rated_torque_Nm: [2.5, 1.5]";
  config::test::VariantFile v(
      kDir + "socketcan_cia402.yaml",
      {{plantd, plantd + "\n    faults:\n"
                         "      silence: {joint: 1, after_s: 4}\n"
                         "      mute_heartbeat: {joint: 1, after_s: 1.5, for_s: 0.25}\n"
                         "      sdo_abort: {joint: 1, index: 0x6060, code: 0x06090030}\n"}});
  const config::Config c = config::load_config_file(v.path());
  PlantdOptions o;
  o.faults = {{"silence", "2@power-on"},    {"mute-heartbeat", "2@3"},
              {"mode-stuck", "1"},          {"sdo-abort", "2:0x605A"},
              {"device-type", "1:0x20192"}, {"drive-fault", "1:0x3210@2"},
              {"stop-after", "9"}};
  const PlantdSetup s = make_plantd(c, o);
  const sim::InjectedFaults& f = s.drives->options().settings.faults;
  EXPECT_EQ(f.silent_joint, 1);
  EXPECT_TRUE(f.silent_from_power_on);
  EXPECT_EQ(f.mute_heartbeat_joint, 1);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_after_s, 3.0);
  EXPECT_DOUBLE_EQ(f.mute_heartbeat_for_s, 0.25);  // the YAML's, FOR_S left out
  EXPECT_EQ(f.mode_stuck_joint, 0);
  EXPECT_EQ(f.sdo_abort_joint, 1);
  EXPECT_EQ(f.sdo_abort_index, 0x605A);
  EXPECT_EQ(f.sdo_abort_code, 0x06090030u);  // the YAML's, CODE left out
  EXPECT_EQ(f.device_type_joint, 0);
  EXPECT_EQ(f.device_type, 0x20192u);
  EXPECT_EQ(s.fault_schedule,
            (std::vector<std::string>{
                "silence: joint 2 (joint2) from power-on (not even a boot-up message)",
                "mute heartbeat: joint 2 (joint2) produces no heartbeat from 3 s for 0.25 s",
                "mode stuck: joint 1 (joint1) from power-on (6061h stays 0 \"no mode\" whatever "
                "6060h says)",
                "SDO abort: joint 2 (joint2) from power-on aborts every download to 605Ah with "
                "06090030h (invalid value for parameter (download only))",
                "device type: joint 1 (joint1) reports 00020192h as its 1000h",
                "drive fault: joint 1 (joint1) at 2 s, code 3210h",
                "stop: no drive transmits anything from 9 s",
            }));
  // None: nothing to log.
  EXPECT_TRUE(make_plantd(config::load_config_file(kDir + "socketcan_cia402.yaml"), {})
                  .fault_schedule.empty());
}

// Each line of the log, alone; a silence at a time, a mute for ever, the reply faults.
TEST(PlantdSetup, FaultScheduleLines) {
  std::vector<hal::SocketCanJointOptions> joints(2);
  joints[0].name = "shoulder";
  sim::InjectedFaults f;
  f.drop_fraction = 0.2;
  f.drop_after_s = 1.5;
  f.seed = 7;
  f.delay_s = 0.05;
  f.delay_after_s = 2;
  f.silent_joint = 0;
  f.silent_after_s = 3;
  f.mute_heartbeat_joint = 1;
  f.sdo_abort_joint = 0;
  f.sdo_abort_index = 0x1017;
  EXPECT_EQ(describe_faults(f, joints),
            (std::vector<std::string>{
                "drop replies: 0.2 of the cyclic replies from 1.5 s (seed 7)",
                "delay replies: every cyclic reply 0.05 s late from 2 s",
                "silence: joint 1 (shoulder) from 3 s",
                "mute heartbeat: joint 2 produces no heartbeat from 0 s for ever",
                "SDO abort: joint 1 (shoulder) from power-on aborts every download to 1017h "
                "with 08000000h (general error)",
            }));
  EXPECT_TRUE(describe_faults({}, joints).empty());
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
    EXPECT_THAT(
        [&] { config::load_config_file(v.path()); },
        ::testing::Throws<config::ConfigError>(::testing::AllOf(
            ::testing::Property("key_path", &config::ConfigError::key_path, ::testing::Eq(b.key)),
            ::testing::Property("reason", &config::ConfigError::reason, HasSubstr(b.reason)))))
        << "faults: " << b.faults;
  }
}

TEST(PlantdSetup, ANonSocketCanConfigurationIsRefused) {
  const config::Config c = config::load_config_file(kDir + "daemon_sim.yaml");
  EXPECT_THAT([&] { make_plantd(c, {}); },
              ::testing::Throws<config::ConfigError>(::testing::Property(
                  "key_path", &config::ConfigError::key_path, "hal.socketcan")));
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
    EXPECT_THAT(out, HasSubstr("heartbeat_ms: unknown key"));
  }
  {
    const auto [status, out] = run_plantd(cfg + " --silence 3");
    EXPECT_EQ(status, 2) << out;
    EXPECT_THAT(out, HasSubstr("--silence 3: 3 is outside [1, 2]"));
  }
  {
    const auto [status, out] = run_plantd(cfg + " --duration 0.2 --interface nosuchcan0");
    EXPECT_EQ(status, 1) << out;
    EXPECT_THAT(out, HasSubstr("CAN interface 'nosuchcan0'"));
  }
  // The injections' options: the same exit status and message as apply_fault_option's.
  const struct {
    std::string args;
    std::string error;
  } bad[] = {
      {cfg + " --silence 2@power", "--silence 2@power: 'power' is not a number"},
      {cfg + " --mute-heartbeat 1+0",
       "--mute-heartbeat 1+0: FOR_S must be > 0 (leave +FOR_S out for ever)"},
      {cfg + " --mode-stuck 3", "--mode-stuck 3: 3 is outside [1, 2]"},
      {cfg + " --sdo-abort 2",
       "--sdo-abort 2: give JOINT:INDEX[:CODE]; the object INDEX is missing"},
      {cfg + " --sdo-abort 2:0x6060:0", "--sdo-abort 2:0x6060:0: 0 is outside [1, 4294967295]"},
      {cfg + " --device-type 1:0x100000000",
       "--device-type 1:0x100000000: 4294967296 is outside [0, 4294967295]"},
      {" --config " + kDir + "socketcan_custom_pdo.yaml --mode-stuck 2",
       "--mode-stuck 2: joint 2 is an MIT joint; this fault needs a CiA 402 drive"},
  };
  for (const auto& b : bad) {
    const auto [status, out] = run_plantd(b.args);
    EXPECT_EQ(status, 2) << b.args << ": " << out;
    EXPECT_EQ(out, b.error + "\n") << b.args;
  }
  {
    const auto [status, out] = run_plantd("--help");
    EXPECT_EQ(status, 0);
    for (const char* option :
         {"--drive-fault", "--mute-heartbeat", "--mode-stuck", "--sdo-abort", "--device-type"})
      EXPECT_THAT(out, HasSubstr(option)) << option << "\n" << out;
    EXPECT_THAT(out, HasSubstr("--silence JOINT[@T|@power-on]"));
    EXPECT_THAT(out, HasSubstr("--sdo-abort JOINT:INDEX[:CODE]"));
  }
}

}  // namespace
}  // namespace ctracc::app
