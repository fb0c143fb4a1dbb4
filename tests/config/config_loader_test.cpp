// The YAML configuration: defaults, the shipped files, and one precise "FILE: key.path: reason"
// for every kind of bad input.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"

namespace {

using ::testing::HasSubstr;

using ctracc::config::ConfigError;
using ctracc::config::load_config_file;

const std::string kFixtures = CTRACC_SOURCE_DIR "/tests/fixtures/config/";
const std::string kPaper = CTRACC_SOURCE_DIR "/config/paper/two_link.yaml";

std::string error_of(const std::string& path) {
  try {
    const auto c = load_config_file(path);
    ctracc::config::validate_controller(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// The paper file with one line replaced, written next to the original so that its relative
// URDF paths still resolve.
class PaperVariant {
 public:
  PaperVariant(const std::string& from, const std::string& to) {
    std::ifstream in(kPaper);
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) {
      text.replace(at, from.size(), to);
      line_ = 1 + static_cast<int>(
                      std::count(text.begin(), text.begin() + static_cast<long>(at), '\n') +
                      std::count(to.begin(), to.end(), '\n'));
    }
    path_ = CTRACC_SOURCE_DIR "/config/paper/.test_variant_" + std::to_string(::getpid()) + "_" +
            std::to_string(counter_++) + ".yaml";
    std::ofstream(path_) << text;
  }
  ~PaperVariant() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }
  /// The line of the replaced text, which the error must name.
  int line() const { return line_; }

 private:
  std::string path_;
  int line_ = 0;
  static inline int counter_ = 0;
};

TEST(Config, PaperScenarioLoadsAsDocumented) {
  const auto c = load_config_file(kPaper);
  EXPECT_EQ(c.dof(), 2u);
  EXPECT_EQ(c.controller.control_case, ctracc::control::ControlCase::kCtracc);
  EXPECT_EQ(c.controller.Kp, 100 * Eigen::MatrixXd::Identity(2, 2));
  EXPECT_EQ(c.controller.Kv, 20 * Eigen::MatrixXd::Identity(2, 2));
  EXPECT_EQ(c.controller.Q, 30 * Eigen::MatrixXd::Identity(4, 4));
  EXPECT_EQ(c.controller.R_inv, 20 * Eigen::MatrixXd::Identity(2, 2));
  EXPECT_DOUBLE_EQ(c.controller.xi, 0.3);
  ASSERT_EQ(c.controller.rule_bases.size(), 1u);
  EXPECT_EQ(c.controller.rule_bases[0].inputs.size(), 4u);
  EXPECT_DOUBLE_EQ(c.controller.kappa, 10.0);
  EXPECT_DOUBLE_EQ(c.controller.lambda, 0.03);
  EXPECT_DOUBLE_EQ(c.controller.L, 20.0);
  EXPECT_EQ(c.hal.sim.plant.friction.coulomb_Nm, Eigen::Vector2d(80, 80));
  EXPECT_EQ(c.hal.sim.plant.disturbance.terms.size(), 2u);
  EXPECT_EQ(c.hal.sim.plant.substeps, 10);
  EXPECT_DOUBLE_EQ(c.safety.guard.effort_limit_Nm[0], 250.0);  // from the URDF
  EXPECT_DOUBLE_EQ(c.safety.guard.period_s, 1e-3);
  EXPECT_DOUBLE_EQ(c.run.duration_s, 20.0);
  EXPECT_NO_THROW(ctracc::config::validate_controller(c));
}

TEST(Config, SixAxisExampleLoads) {
  const auto c = load_config_file(CTRACC_SOURCE_DIR "/config/puma560.yaml");
  EXPECT_EQ(c.dof(), 6u);
  EXPECT_EQ(c.controller.rule_bases.size(), 6u);  // per joint
  EXPECT_NO_THROW(ctracc::config::validate_controller(c));
}

TEST(Config, UnstableDampingReactionIsRefused) {
  PaperVariant v("  velocity_limit_rad_s: 10",
                 "  velocity_limit_rad_s: 10\n  damping_Nms: [5, 500]");
  const std::string msg = error_of(v.path());
  EXPECT_THAT(
      msg, HasSubstr(": safety.damping_Nms: joint 2: 500 N m s/rad would make the damping reaction "
                     "unstable at 1000 Hz"))
      << msg;
}

TEST(Config, MinimalFileTakesTheDefaults) {
  const auto c = load_config_file(kFixtures + "minimal_two_link.yaml");
  EXPECT_DOUBLE_EQ(c.loop.rate_hz, 1000.0);
  EXPECT_EQ(c.hal.type, ctracc::config::HalType::kSim);
  EXPECT_EQ(c.trajectory.type, ctracc::config::TrajectoryType::kSinusoids);
  EXPECT_EQ(c.controller.Kp, 100 * Eigen::MatrixXd::Identity(2, 2));
  EXPECT_EQ(c.hal.sim.plant.friction.coulomb_Nm, Eigen::Vector2d::Zero());
}

TEST(Config, UnknownKey) {
  EXPECT_EQ(error_of(kFixtures + "bad_unknown_key.yaml"),
            kFixtures + "bad_unknown_key.yaml: controller.kd: unknown key (line 5)");
}

TEST(Config, GainMatrixOfTheWrongSize) {
  EXPECT_EQ(error_of(kFixtures + "bad_gain_size.yaml"),
            kFixtures +
                "bad_gain_size.yaml: controller.kp: expected a 2x2 matrix: 2 diagonal entries, got "
                "3 (line 4)");
}

TEST(Config, InadmissibleRiccatiSetting) {
  const std::string msg = error_of(kFixtures + "bad_riccati.yaml");
  EXPECT_EQ(msg.rfind(kFixtures + "bad_riccati.yaml: controller: ", 0), 0u) << msg;
  EXPECT_THAT(msg, HasSubstr("not positive definite"));
}

TEST(Config, MissingFileAndSyntaxError) {
  EXPECT_EQ(error_of("/nonexistent/ctracc.yaml"), "/nonexistent/ctracc.yaml: no such file");
  PaperVariant v("loop:\n  rate_hz: 1000", "loop:\n  rate_hz: [1000");
  const std::string msg = error_of(v.path());
  EXPECT_EQ(msg,
            v.path() + ": YAML syntax error at line 15, column 3: end of sequence flow not found");
}

struct BadCase {
  const char* from;
  const char* to;
  const char* expected;  // after "FILE: "
};

class PaperVariants : public ::testing::TestWithParam<BadCase> {};

TEST_P(PaperVariants, NamesTheKeyAndTheReason) {
  const BadCase& c = GetParam();
  PaperVariant v(c.from, c.to);
  const std::string expected(c.expected);
  const bool with_line = expected.find("robot.urdf:") != 0;  // URDF errors name the URDF instead
  EXPECT_EQ(error_of(v.path()), v.path() + ": " + expected +
                                    (with_line ? " (line " + std::to_string(v.line()) + ")" : ""));
}

INSTANTIATE_TEST_SUITE_P(
    Config, PaperVariants,
    ::testing::Values(
        BadCase{"rate_hz: 1000", "rate_hz: 100", "loop.rate_hz: 100 is out of range [250, 8000]"},
        BadCase{"rate_hz: 1000", "rate_hz: fast", "loop.rate_hz: expected a number, got 'fast'"},
        BadCase{"case: ctracc", "case: pid",
                "controller.case: 'pid' is not one of: ct, ct_af, ctracc"},
        BadCase{"xi: 0.3 ", "xi: -0.3 ", "controller.hinf.xi: -0.3 is out of range (0, 1e+12]"},
        BadCase{"joints: [joint1, joint2]", "joints: [shoulder, elbow]",
                "robot.joints: do not match the URDF chain's joints (joint1, joint2)"},
        BadCase{"coulomb_Nm: 80", "coulomb_Nm: -80",
                "hal.sim.friction.coulomb_Nm: must not be negative"},
        BadCase{"substeps: 10 ", "substeps: 0 ", "hal.sim.substeps: 0 is out of range [1, 10000]"},
        BadCase{"{joint: 2, amplitude_Nm", "{joint: 3, amplitude_Nm",
                "hal.sim.disturbance[1].joint: 3 is out of range [1, 2]"},
        BadCase{"structure: single", "structure: triple",
                "controller.fuzzy.structure: 'triple' is not one of: auto, single, per_joint, "
                "custom"},
        BadCase{"sigma: 0.2124}   # NB", "sigma: 0}   # NB",
                "controller.fuzzy.position_labels.sigma: every sigma must be a positive number"},
        BadCase{"hal:\n  type: sim", "hal:\n  type: ethercat",
                "hal.type: 'ethercat' is not one of: sim, socketcan"},
        BadCase{"tracking_error_limit_rad: 3.0", "tracking_error_limit_rad: [3.0]",
                "safety.tracking_error_limit_rad: expected 2 values (one per joint), got 1"},
        BadCase{"urdf: ../urdf/two_link_paper_nominal.urdf", "urdf: ../urdf/missing.urdf",
                "robot.urdf: " CTRACC_SOURCE_DIR
                "/config/urdf/missing.urdf: cannot read: No such file or directory"}));

}  // namespace
