// Config::values: every leaf key the loader reads, with the canonical text of its effective
// value, so that a reload can tell exactly which keys changed (files and URDFs included).

#include <yaml-cpp/yaml.h>

#include <set>

#include "config_test_support.hpp"

namespace ctracc::config::test {
namespace {

std::set<std::string> differing_keys(const Config& a, const Config& b) {
  std::set<std::string> keys;
  for (const auto& [k, v] : a.values) {
    const auto it = b.values.find(k);
    if (it == b.values.end() || it->second != v) keys.insert(k);
  }
  for (const auto& [k, v] : b.values) {
    if (!a.values.count(k)) keys.insert(k);
  }
  return keys;
}

// 64-bit FNV-1a, written out here independently of the loader's.
std::string fnv1a(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

TEST(ConfigValues, CanonicalTextOfTheEffectiveValues) {
  const Config c = load_config_file(kPaper);
  const std::map<std::string, std::string> expected{
      {"controller.kp", "[[100, 0], [0, 100]]"},
      {"controller.hinf.r_inv", "[[20, 0], [0, 20]]"},
      {"controller.hinf.r", ""},
      {"controller.case", "ctracc"},
      {"controller.fuzzy.position_labels.centres", "[-1, -0.5, 0, 0.5, 1]"},
      {"controller.fuzzy.position_labels.sigma",
       "[0.21240000000000001, 0.21240000000000001, 0.21240000000000001, 0.21240000000000001, "
       "0.21240000000000001]"},
      {"controller.fuzzy.rule_bases", "[{inputs: [q1, dq1, q2, dq2], joints: [1, 2]}]"},
      {"safety.velocity_limit_rad_s", "[10, 10]"},
      {"safety.effort_limit_Nm", "[250, 150]"},
      {"safety.postmortem_ticks", "500"},
      {"loop.stop_ramp_s", "0.5"},
      {"loop.cpus", "[]"},
      {"loop.lock_memory", "true"},
      {"loop.fifo_priority", "80"},
      {"telemetry.log_path", ""},
      {"telemetry.keep_logs", "5"},
      {"robot.gravity_m_s2", "[0, 0, -9.8100000000000005]"},
      {"robot.joints", "[joint1, joint2]"},
      {"robot.urdf", kNominalUrdf},
      {"hal.sim.urdf", kTrueUrdf},
      {"hal.sim.feedback_stops_after_s", "inf"},
      {"hal.sim.disturbance",
       "[{joint: 1, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 0}, {joint: 2, amplitude_Nm: "
       "10, omega_rad_s: 1, phase_rad: 1.5707963267948966}]"},
      {"trajectory.period_s", "6.2831853071795862"},
      {"trajectory.sinusoids",
       "[{offset_rad: 0, terms: [{omega_rad_s: 1, cos: 0.5, sin: 0}, {omega_rad_s: 3, cos: 0, "
       "sin: 0.20000000000000001}]}, {offset_rad: 0, terms: [{omega_rad_s: 2, cos: 0, sin: "
       "-0.20000000000000001}, {omega_rad_s: 1, cos: -0.5, sin: 0}]}]"},
      {"trajectory.approach.max_velocity_rad_s", "[2, 2]"},
      {"control_socket.mode", "0660"},
      {"control_socket.path", "/run/ctracc/ctracc.sock"},
      {"state_dir", "/var/lib/ctracc"},
      {"run.duration_s", "20"},
      {"robot.urdf.content", fnv1a(read_text(kNominalUrdf))},
      {"hal.sim.urdf.content", fnv1a(read_text(kTrueUrdf))},
  };
  for (const auto& [key, value] : expected) {
    const auto it = c.values.find(key);
    ASSERT_NE(it, c.values.end()) << key;
    EXPECT_EQ(it->second, value) << key;
  }
}

// Every key written in a shipped file is in values, itself or through the list it is part of.
TEST(ConfigValues, EveryKeyOfTheShippedFilesIsRecorded) {
  const std::vector<std::string> files{kPaper,
                                       kSourceDir + "/config/paper/tuned.yaml",
                                       kSourceDir + "/config/paper/two_link_socketcan.yaml",
                                       kSourceDir + "/config/puma560.yaml",
                                       kFixtures + "socketcan_cia402.yaml",
                                       kFixtures + "socketcan_custom_pdo.yaml",
                                       kFixtures + "socketcan_mit.yaml",
                                       kFixtures + "daemon_sim.yaml",
                                       kFixtures + "daemon_feedback_stops.yaml"};
  for (const std::string& file : files) {
    const Config c = load_config_file(file);
    std::vector<std::pair<YAML::Node, std::string>> stack{{YAML::LoadFile(file), ""}};
    std::size_t leaves = 0;
    while (!stack.empty()) {
      auto [node, path] = stack.back();
      stack.pop_back();
      if (node.IsMap()) {
        for (const auto& kv : node) {
          stack.emplace_back(kv.second, (path.empty() ? "" : path + ".") + kv.first.Scalar());
        }
        continue;
      }
      if (node.IsSequence() && node.size() > 0 && node[0].IsMap()) {
        for (std::size_t i = 0; i < node.size(); ++i)
          stack.emplace_back(node[i], path + "[" + std::to_string(i) + "]");
        continue;
      }
      ++leaves;
      // The path itself or a prefix of it (a list recorded as one entry).
      bool recorded = false;
      for (std::size_t end = path.size(); end > 0 && !recorded; --end) {
        if (end == path.size() || path[end] == '.' || path[end] == '[')
          recorded = c.values.count(path.substr(0, end)) > 0;
      }
      EXPECT_TRUE(recorded) << file << ": " << path;
    }
    EXPECT_GT(leaves, 10u) << file;
  }
}

TEST(ConfigValues, DefaultsWrittenOutCompareEqualToAbsentKeys) {
  const std::string minimal = kFixtures + "minimal_two_link.yaml";
  VariantFile explicit_defaults(
      minimal,
      {{"urdf: ../../../config/urdf/two_link_paper_nominal.urdf",
        "urdf: ../../../config/urdf/two_link_paper_nominal.urdf\n"
        "  gravity_m_s2: [0, 0, -9.81]\n"
        "loop: {rate_hz: 1e3, fifo_priority: 0, cpus: [], lock_memory: yes, stack_size_kib: 512,\n"
        "       other_thread_stack_kib: 0x100, stop_ramp_s: 0.5}\n"
        "controller:\n"
        "  case: ctracc\n"
        "  kp: [[100, 0], [0, 100]]\n"
        "  kv: [20, 20]\n"
        "  hinf: {xi: 0.3, q: 30, r_inv: 20}\n"
        "  fuzzy: {structure: auto, kappa: 10, lambda_per_s: 0.03, gain: 20, theta_max: 100,\n"
        "          theta_initial: 0, position_labels: {centres: [-1, -0.5, 0, 0.5, 1],\n"
        "          sigma: [0.2124, 0.2124, 0.2124, 0.2124, 0.2124]}}\n"
        "trajectory:\n"
        "  type: sinusoids\n"
        "  approach: {max_velocity_rad_s: 1, max_acceleration_rad_s2: [1, 1], min_duration_s: "
        "0.1}\n"
        "hal:\n"
        "  type: sim\n"
        "  sim:\n"
        "    urdf: ../../../config/urdf/two_link_paper_nominal.urdf\n"
        "    friction: {coulomb_Nm: 0, viscous_Nms: [0, 0], sign: smooth}\n"
        "    disturbance: []\n"
        "    encoder: {resolution_rad: 0, seed: 1}\n"
        "    substeps: 10\n"
        "  plantd:\n"
        "    faults: {drop_replies: {fraction: 0, after_s: 0}, delay_replies: {delay_s: 0}}\n"
        "safety: {tracking_error_limit_rad: 0.5, reaction: damping, damping_Nms: 5,\n"
        "         postmortem_ticks: 500}\n"
        "telemetry: {log_path: '', decimation: 1, ring_capacity_records: 8192,\n"
        "            fsync_on_stop: true, keep_logs: 5}\n"
        "control_socket: {path: /run/ctracc/ctracc.sock, mode: '660'}\n"
        "state_dir: /var/lib/ctracc\n"
        "run: {duration_s: 20, enable_on_start: false, daemon_duration_s: 0}"}});
  const Config a = load_config_file(minimal);
  const Config b = load_config_file(explicit_defaults.path());
  EXPECT_EQ(differing_keys(a, b), std::set<std::string>{});
  EXPECT_GT(a.values.size(), 80u);
}

TEST(ConfigValues, AChangedValueDiffersInExactlyThatKey) {
  const Config paper = load_config_file(kPaper);
  const auto changed = [&](const std::string& from, const std::string& to) {
    VariantFile v(kPaper, {{from, to}});
    return differing_keys(paper, load_config_file(v.path()));
  };
  using Keys = std::set<std::string>;
  EXPECT_EQ(changed("kp: 100 ", "kp: 101 "), Keys{"controller.kp"});
  EXPECT_EQ(changed("kp: 100 ", "kp: [100, 100] "), Keys{});  // the same matrix
  EXPECT_EQ(changed("rate_hz: 1000", "rate_hz: 2000"), Keys{"loop.rate_hz"});
  EXPECT_EQ(changed("tracking_error_limit_rad: 3.0", "tracking_error_limit_rad: [3.0, 2.5]"),
            Keys{"safety.tracking_error_limit_rad"});
  EXPECT_EQ(changed("sigma: 0.2124}   # NB", "sigma: 0.2125}   # NB"),
            Keys{"controller.fuzzy.position_labels.sigma"});
  EXPECT_EQ(changed("phase_rad: 1.5707963267948966", "phase_rad: 1.5"),
            Keys{"hal.sim.disturbance"});
  EXPECT_EQ(changed("run:\n", "telemetry: {keep_logs: 7}\nrun:\n"), Keys{"telemetry.keep_logs"});
}

TEST(ConfigValues, AChangedUrdfFileIsAChange) {
  ScratchDir dir;
  std::filesystem::create_directories(dir.file("paper"));
  std::filesystem::create_directories(dir.file("urdf"));
  write_text(dir.file("paper/two_link.yaml"), read_text(kPaper));
  write_text(dir.file("urdf/two_link_paper_nominal.urdf"), read_text(kNominalUrdf));
  write_text(dir.file("urdf/two_link_paper.urdf"), read_text(kTrueUrdf));
  const Config before = load_config_file(dir.file("paper/two_link.yaml"));
  write_text(dir.file("urdf/two_link_paper.urdf"), read_text(kTrueUrdf) + "<!-- edited -->\n");
  const Config after = load_config_file(dir.file("paper/two_link.yaml"));
  EXPECT_EQ(differing_keys(before, after), std::set<std::string>{"hal.sim.urdf.content"});
  write_text(dir.file("urdf/two_link_paper_nominal.urdf"),
             read_text(kNominalUrdf) + "<!-- edited -->\n");
  EXPECT_EQ(differing_keys(after, load_config_file(dir.file("paper/two_link.yaml"))),
            std::set<std::string>{"robot.urdf.content"});
}

}  // namespace
}  // namespace ctracc::config::test
