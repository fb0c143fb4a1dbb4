// `ctracc model` as a user runs it: the executable, its JSON on standard output, one line on
// standard error and exit status 2 for bad input.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "run_command.hpp"

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using Result = ctracc::test::CommandResult;

Result run(const std::string& args) {
  return ctracc::test::run_ctracc(args);
}

const std::string kTwoLink = CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf";
const std::string kCycle = CTRACC_SOURCE_DIR "/tests/fixtures/urdf/kinematic_cycle.urdf";
const std::string kFixedCycle = CTRACC_SOURCE_DIR "/tests/fixtures/urdf/kinematic_cycle_fixed.urdf";

// Bounded: these inputs once made the command spin, grow memory or crash.
Result run_bounded(const std::string& args) {
  return ctracc::test::run_command("timeout 60 " CTRACC_BINARY_DIR "/src/app/ctracc " + args);
}

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "/ctracc_model_cmd_" + std::to_string(::getpid()) + "_" + name;
}

std::string write_file(const std::string& name, const std::string& contents) {
  const std::string path = temp_path(name);
  std::ofstream(path) << contents;
  return path;
}

TEST(ModelCommand, JsonIsOneObjectWithTheDocumentedKeys) {
  const Result r = run("model --urdf " + kTwoLink + " --q 0.3,0.5 --dq 0.2,-0.1 --ddq 1,2 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto doc = nlohmann::json::parse(r.out);  // throws if anything else is on stdout
  ASSERT_TRUE(doc.is_object());
  EXPECT_EQ(doc["joints"], nlohmann::json::array({"joint1", "joint2"}));
  ASSERT_EQ(doc["M"].size(), 2u);
  ASSERT_EQ(doc["M"][0].size(), 2u);
  // D11 = (m1 + m2) r1² + m2 r2² + 2 m2 r1 r2 cos q2 with the paper's numbers.
  const double D11 =
      9.92 * 0.287 * 0.287 + 3.09 * 0.2005 * 0.2005 + 2 * 3.09 * 0.287 * 0.2005 * std::cos(0.5);
  EXPECT_NEAR(doc["M"][0][0].get<double>(), D11, 1e-12);
  EXPECT_EQ(doc["M"][0][1], doc["M"][1][0]);
  // τ = D q̈ + h.
  for (int i = 0; i < 2; ++i) {
    const double expected = doc["M"][i][0].get<double>() * 1 + doc["M"][i][1].get<double>() * 2 +
                            doc["h"][i].get<double>();
    EXPECT_NEAR(doc["tau"][i].get<double>(), expected, 1e-12);
  }
  EXPECT_EQ(doc.size(), 5u);  // joints, M, h, g, tau
}

TEST(ModelCommand, GravityOption) {
  const Result r = run("model --urdf " + kTwoLink + " --q 0,0 --gravity 0,0,0 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["g"][0].get<double>(), 0.0);
}

TEST(ModelCommand, HumanReadableOutputNamesTheChain) {
  const Result r = run("model --urdf " + kTwoLink + " --q 0,0");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("base_link -> link2 (2 joints)"));
  EXPECT_THAT(r.out, HasSubstr("tau"));
}

TEST(ModelCommand, WrongVectorLengthIsOneLineAndStatus2) {
  const Result r = run("model --urdf " + kTwoLink + " --q 0.1,0.2,0.3 --json");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(r.err, "ctracc model: --q: expected 2 values (one per joint), got 3\n");
}

TEST(ModelCommand, NotANumber) {
  const Result r = run("model --urdf " + kTwoLink + " --q 0.1,abc");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc model: --q: \"abc\" is not a finite number\n");
}

TEST(ModelCommand, BadUrdfIsOneLineAndStatus2) {
  const Result r = run("model --urdf /nonexistent.urdf --q 0");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc model: /nonexistent.urdf: cannot read: No such file or directory\n");
}

TEST(ModelCommand, KinematicCycleIsOneLineAndStatus2) {
  const std::string expected =
      ": joint 'b_to_a': closes the kinematic cycle A -> B -> A; a URDF must be a tree\n";
  // --base A spun forever, --tip A grew memory without bound, the fixed variant crashed.
  for (const std::string& args : {"--urdf " + kCycle + " --base A", "--urdf " + kCycle + " --tip A",
                                  "--urdf " + kFixedCycle + " --base A"}) {
    const Result r = run_bounded("model " + args + " --q 0");
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_TRUE(r.out.empty()) << r.out;
    const std::string file = args.substr(7, args.find(' ', 7) - 7);
    EXPECT_EQ(r.err, "ctracc model: " + file + expected) << args;
  }
}

TEST(ModelCommand, MalformedNumberIsRefusedNotZeroed) {
  std::ifstream in(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf");
  std::ostringstream text;
  text << in.rdbuf();
  std::string puma = text.str();
  puma.replace(puma.find("ixx=\"0.13\""), 10, "ixx=\"abc\"");
  const std::string path = write_file("puma_abc.urdf", puma);
  const Result r = run_bounded("model --urdf " + path + " --q 0,0,0,0,0,0");
  std::remove(path.c_str());
  EXPECT_EQ(r.status, 2);  // was 0, with link 2's inertia silently zero
  EXPECT_EQ(r.err, "ctracc model: " + path +
                       ": link 'link2' <inertial> <inertia> ixx: 'abc' is not a finite number\n");
}

TEST(ModelCommand, UrdfThatIsADirectoryOrEmptyIsNamedInPlainWords) {
  const std::string dir = temp_path("dir");
  ASSERT_EQ(::mkdir(dir.c_str(), 0755), 0);
  const Result r = run_bounded("model --urdf " + dir + " --q 0");
  ::rmdir(dir.c_str());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc model: " + dir + ": is a directory\n");
  const std::string empty = write_file("empty.urdf", "");
  const Result e = run_bounded("model --urdf " + empty + " --q 0");
  std::remove(empty.c_str());
  EXPECT_EQ(e.status, 2);
  EXPECT_EQ(e.err, "ctracc model: " + empty + ": is empty\n");
}

// The daemon reads the URDF through the same loader: its configuration check (and a reload)
// hung on this file with robot.base_link: A.
TEST(ModelCommand, DaemonConfigCheckRefusesAKinematicCycle) {
  const std::string ctraccd = CTRACC_BINARY_DIR "/src/app/ctraccd";
  ASSERT_EQ(::access(ctraccd.c_str(), X_OK), 0) << ctraccd << " is not built";
  const std::string config =
      write_file("cycle.yaml", "robot:\n  urdf: " + kCycle + "\n  base_link: A\n");
  const Result r = ctracc::test::run_command("timeout 60 " + ctraccd + " --check-config " + config);
  std::remove(config.c_str());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(
      r.err, HasSubstr(kCycle +
                       ": joint 'b_to_a': closes the kinematic cycle A -> B -> A; a URDF must be a "
                       "tree"))
      << r.err;
}

TEST(ModelCommand, MissingRequiredOptionIsStatus2) {
  const Result r = run("model --urdf " + kTwoLink);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--q"));
}

TEST(ModelCommand, HelpPlaceholdersSayWhatIsWanted) {
  for (const char* sub : {"", "model", "riccati", "sim", "compare", "report"}) {
    const Result r = run(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    for (const char* cli11 : {" TEXT", " FLOAT", " UINT", " INT"})
      EXPECT_THAT(r.out, Not(HasSubstr(cli11))) << sub << " --help:\n" << r.out;
  }
  const Result sim = run("sim --help");
  EXPECT_THAT(sim.out, HasSubstr("--config FILE REQUIRED"));
  EXPECT_THAT(sim.out, HasSubstr("--duration SECONDS"));
}

TEST(ModelCommand, AnUnknownCommandIsNamedWithTheCommandsThereAre) {
  const std::string commands =
      "; the commands: model, riccati, sim, compare, report (ctracc --help)\n";
  Result r = run("bogus");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc: unknown command 'bogus'" + commands);
  r = run("");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc: a command is required" + commands);
  r = run("sim --config x.yaml extra");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("extra"));
}

}  // namespace
