// `ctracc riccati`, `sim`, `compare` and `report` as a user runs them on the paper scenario.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>
#include <vector>

#include "run_command.hpp"

namespace {

using ::testing::HasSubstr;

using ctracc::test::run_ctracc;

const std::string kPaper = CTRACC_SOURCE_DIR "/config/paper/two_link.yaml";

TEST(RiccatiCommand, SolvesTheStep2Problem) {
  const auto r = run_ctracc("riccati --config " + kPaper + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  const auto& P = doc["P"];
  ASSERT_EQ(P.size(), 4u);
  // Step 3 prints P = [6.9505 I, 0.1482 I; 0.1482 I, 0.6049 I]. P12 and P22 agree with (12) to
  // the printed digits; the printed P11 = 6.9505 does not (the solution is 64.9505: a lost
  // digit; docs/PAPER.md). Φh = R⁻¹ Bᵀ P x only uses P12 and P22.
  EXPECT_NEAR(P[0][0].get<double>(), 64.9505, 5e-5);
  EXPECT_NEAR(P[0][2].get<double>(), 0.1482, 5e-5);
  EXPECT_NEAR(P[2][2].get<double>(), 0.6049, 5e-5);
  EXPECT_EQ(P[0][1].get<double>(), 0.0);
  EXPECT_EQ(P[0][2], P[2][0]);
  EXPECT_LT(doc["residual"].get<double>(), 1e-10);
  for (const auto& e : doc["eigenvalues"]) EXPECT_GT(e.get<double>(), 0.0);
}

TEST(RiccatiCommand, RefusesAnInadmissibleSetting) {
  const auto r =
      run_ctracc("riccati --config " CTRACC_SOURCE_DIR "/tests/fixtures/config/bad_riccati.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("bad_riccati.yaml: controller.hinf: "));
}

TEST(SimCommand, JsonMetricsAndCsvAgreeWithReport) {
  const std::string csv = ::testing::TempDir() + "/ctracc_sim_run.csv";
  const auto r =
      run_ctracc("sim --config " + kPaper + " --case ct --duration 6.5 --out " + csv + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);  // exactly one object
  EXPECT_EQ(doc["case"], "ct");
  ASSERT_EQ(doc["joints"].size(), 2u);
  for (const auto& j : doc["joints"]) {
    EXPECT_GT(j["Ep"].get<double>(), 0.0);
    EXPECT_GT(j["Ev"].get<double>(), 0.0);
    EXPECT_GE(j["max_abs_e"].get<double>(), std::sqrt(j["Ep"].get<double>()));
  }
  std::ifstream f(csv);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state");
  // The paper starts on the trajectory: every row tracks, and all of them count.
  EXPECT_EQ(doc["state"], "tracking");
  EXPECT_EQ(doc["rows_counted"], 6500);
  EXPECT_EQ(doc["rows_total"], 6500);
  EXPECT_EQ(doc["short_window"], false);
  const auto rep = run_ctracc("report " + csv + " --json");
  ASSERT_EQ(rep.status, 0) << rep.err;
  const auto again = nlohmann::json::parse(rep.out);
  EXPECT_EQ(again["rows_counted"], 6500);
  for (int j = 0; j < 2; ++j) {
    for (const char* key : {"Ep", "Ev", "max_abs_e"}) {
      EXPECT_DOUBLE_EQ(again["joints"][j][key].get<double>(), doc["joints"][j][key].get<double>())
          << key;
    }
  }
  std::filesystem::remove(csv);
}

// The paper's configuration with `from` replaced by `to`, written to the test's temporary
// directory (its URDF paths, relative to the file, made absolute); empty when `from` is not in it.
std::string write_paper_variant(const std::string& name, const std::string& from,
                                const std::string& to) {
  std::ifstream in(kPaper);
  std::stringstream text;
  text << in.rdbuf();
  std::string config = text.str();
  const auto at = config.find(from);
  if (at == std::string::npos) return "";
  config.replace(at, from.size(), to);
  for (std::size_t u = config.find("../urdf/"); u != std::string::npos;
       u = config.find("../urdf/", u))
    config.replace(u, 3, CTRACC_SOURCE_DIR "/config/");
  const std::string path = ::testing::TempDir() + "/ctracc_sim_" + name + ".yaml";
  std::ofstream(path) << config;
  return path;
}

// With a configured start position the run begins with the daemon's approach move: those rows
// are in state moving, at t < 0, and the metrics leave them out (sim and report alike).
TEST(SimCommand, TheApproachRowsAreMovingAndNotCounted) {
  const std::string yaml = write_paper_variant(
      "approach", "    # initial_position_rad absent: q(0) = qd(0), dq(0) = 0 as in the paper",
      "    initial_position_rad: [0.0, 0.0]");
  ASSERT_FALSE(yaml.empty());
  const std::string csv = ::testing::TempDir() + "/ctracc_sim_approach.csv";
  const auto r =
      run_ctracc("sim --config " + yaml + " --case ct --duration 6.5 --out " + csv + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["rows_counted"], 6500);
  const int total = doc["rows_total"].get<int>();
  EXPECT_GT(total, 6500);  // the approach from (0, 0) to qd(0) = (0.5, -0.5) takes a while
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  int moving = 0, tracking = 0, rows = 0;
  while (std::getline(f, line)) {
    ++rows;
    const std::string state = line.substr(line.rfind(',') + 1);
    const double t = std::stod(line.substr(0, line.find(',')));
    if (state == "moving") {
      ++moving;
      EXPECT_LT(t, 0.0) << line;
      EXPECT_EQ(tracking, 0) << "a moving row after the tracking began: " << line;
    } else {
      ASSERT_EQ(state, "tracking") << line;
      ++tracking;
      EXPECT_GT(t, -1e-9) << line;
    }
  }
  EXPECT_EQ(rows, total);
  EXPECT_EQ(tracking, 6500);
  EXPECT_EQ(moving, total - 6500);
  const auto rep = run_ctracc("report " + csv + " --json");
  ASSERT_EQ(rep.status, 0) << rep.err;
  const auto again = nlohmann::json::parse(rep.out);
  for (int j = 0; j < 2; ++j) {
    for (const char* key : {"Ep", "Ev", "max_abs_e"}) {
      EXPECT_DOUBLE_EQ(again["joints"][j][key].get<double>(), doc["joints"][j][key].get<double>())
          << key;
    }
  }
  // Every row, or the approach's alone, when asked.
  const auto all = nlohmann::json::parse(run_ctracc("report " + csv + " --json --state all").out);
  EXPECT_EQ(all["rows_counted"], total);
  EXPECT_GE(all["joints"][0]["max_abs_e"].get<double>(),
            doc["joints"][0]["max_abs_e"].get<double>());
  const auto approach =
      nlohmann::json::parse(run_ctracc("report " + csv + " --json --state moving").out);
  EXPECT_EQ(approach["rows_counted"], total - 6500);
  EXPECT_EQ(approach["short_window"], true);  // the approach is shorter than 2π s
  const auto text = run_ctracc("report " + csv);
  EXPECT_THAT(text.out,
              HasSubstr("Ep, Ev over the last period of the 6500 rows in state tracking of " +
                        std::to_string(total)))
      << text.out;
  std::filesystem::remove(csv);
  std::filesystem::remove(yaml);
}

TEST(SimCommand, CasesDiffer) {
  const auto ct = nlohmann::json::parse(
      run_ctracc("sim --config " + kPaper + " --case ct --duration 6.5 --json").out);
  const auto full = nlohmann::json::parse(
      run_ctracc("sim --config " + kPaper + " --case ctracc --duration 6.5 --json").out);
  EXPECT_EQ(full["case"], "ctracc");
  EXPECT_NE(ct["joints"][0]["Ep"], full["joints"][0]["Ep"]);
}

// Without --case the run is the configuration's controller.case; --case overrides it.
TEST(SimCommand, TheCaseIsTheConfigurationsUnlessCaseIsGiven) {
  const std::string yaml = write_paper_variant("case_ct", "  case: ctracc", "  case: ct");
  ASSERT_FALSE(yaml.empty());
  const auto own = run_ctracc("sim --config " + yaml + " --duration 6.5 --json");
  ASSERT_EQ(own.status, 0) << own.err;
  EXPECT_EQ(nlohmann::json::parse(own.out)["case"], "ct");
  const auto given = run_ctracc("sim --config " + yaml + " --case ct_af --duration 6.5 --json");
  ASSERT_EQ(given.status, 0) << given.err;
  EXPECT_EQ(nlohmann::json::parse(given.out)["case"], "ct_af");
  const auto paper = run_ctracc("sim --config " + kPaper + " --duration 6.5 --json");
  EXPECT_EQ(nlohmann::json::parse(paper.out)["case"], "ctracc");  // the paper file's case
  std::filesystem::remove(yaml);
}

TEST(SimCommand, BadInput) {
  auto r = run_ctracc("sim --config " + kPaper + " --case pid");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc sim: --case: 'pid' is not one of ct, ct_af, ctracc\n");
  r = run_ctracc("sim --config " + kPaper + " --duration 3");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(
      r.err,
      "ctracc sim: --duration: 3 s is shorter than one trajectory period (6.28319 s; the tracking "
      "spans 2.999 s), over which eq. (24) is evaluated\n");
  r = run_ctracc("sim --config /nonexistent.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc sim: /nonexistent.yaml: no such file\n");
}

// The paper file with replacements, written next to it (its URDF paths stay valid).
class PaperVariant {
 public:
  explicit PaperVariant(const std::vector<std::pair<std::string, std::string>>& replacements)
      : path_(CTRACC_SOURCE_DIR "/config/paper/.test_variant_app_" + std::to_string(::getpid()) +
              "_" + std::to_string(counter_++) + ".yaml") {
    std::ifstream in(kPaper);
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    for (const auto& [from, to] : replacements) {
      const auto at = text.find(from);
      EXPECT_NE(at, std::string::npos) << from;
      if (at != std::string::npos) text.replace(at, from.size(), to);
    }
    std::ofstream(path_) << text;
  }
  ~PaperVariant() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  static inline int counter_ = 0;
};

// A configuration the daemon would refuse is a bad input for the offline tools too (status 2,
// one line), whether the loader, the controller or the run's own checks find it.
TEST(SimCommand, BadConfigurationIsStatus2) {
  {
    // Was a crash: the fuzzy basis of this sigma was left unevaluated, then dereferenced.
    PaperVariant v(
        {std::pair<std::string, std::string>("sigma: 0.2124}   # NB", "sigma: 1.0e-320}   # NB")});
    const auto r = run_ctracc("sim --config " + v.path() + " --duration 6.5");
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.err, "ctracc sim: " + v.path() +
                         ": controller.fuzzy.position_labels.sigma: 9.99989e-321 is subnormal "
                         "(1/sigma overflows); every sigma must be a normal positive number "
                         "(line 27)\n");
  }
  {
    // Found only when the controller is built (Riccati (12)): was status 1 from the run.
    const auto r = run_ctracc("sim --config " CTRACC_SOURCE_DIR
                              "/tests/fixtures/config/bad_riccati.yaml --duration 6.5");
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.err.rfind("ctracc sim: " CTRACC_SOURCE_DIR
                          "/tests/fixtures/config/bad_riccati.yaml: controller: ",
                          0),
              0u)
        << r.err;
  }
  {
    // The CSV trajectory is read as the daemon reads it: was status 1 from the run.
    PaperVariant v(
        {{"type: sinusoids ", "type: csv\n  csv_file: missing.csv\n "},
         {"  sinusoids:\n    - terms: [{omega_rad_s: 1, cos: 0.5}, {omega_rad_s: 3, sin: "
          "0.2}]\n    - terms: [{omega_rad_s: 2, sin: -0.2}, {omega_rad_s: 1, cos: "
          "-0.5}]\n",
          ""}});
    const auto r = run_ctracc("sim --config " + v.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_THAT(r.err, HasSubstr(": trajectory.csv_file: " CTRACC_SOURCE_DIR
                                 "/config/paper/missing.csv: no such file"))
        << r.err;
  }
}

TEST(SimCommand, DurationIsBounded) {
  // Was "vector::reserve" (inf) and an attempt at terabytes (1e9 s) in the run, status 1.
  auto r = run_ctracc("sim --config " + kPaper + " --duration inf");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc sim: --duration: inf is not a positive, finite number of seconds\n");
  r = run_ctracc("sim --config " + kPaper + " --duration 1e9");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "ctracc sim: --duration: 1e+09 s at 1000 Hz is 1e+12 ticks, whose telemetry (106811523 "
            "MiB) would not fit the 256 MiB an offline run may hold in memory (at most 2397 s)\n");
  r = run_ctracc("compare --config " + kPaper + " --duration -1");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc compare: --duration: -1 is not a positive, finite number of seconds\n");
  // From the configuration: named by its key.
  PaperVariant v({std::pair<std::string, std::string>("duration_s: 20 ", "duration_s: 1e8 ")});
  r = run_ctracc("sim --config " + v.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr(v.path() + ": run.duration_s: 1e+08 s at 1000 Hz is 1e+11 ticks"))
      << r.err;
}

TEST(ModelCommand, SubnormalJointValuesAreNumbers) {
  const std::string urdf = CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf";
  // Was "--q: \"1e-310\" is not a finite number": it is one (subnormal).
  auto r = run_ctracc("model --urdf " + urdf + " --q 1e-310,0 --json");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["M"].size(), 2u);
  r = run_ctracc("model --urdf " + urdf + " --q 1e-400,0");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "ctracc model: --q: \"1e-400\" is below the smallest double (4.9e-324); write 0 for "
            "0\n");
  r = run_ctracc("model --urdf " + urdf + " --q 1e400,0");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc model: --q: \"1e400\" is beyond the range of a double (1.8e308)\n");
  r = run_ctracc("model --urdf " + urdf + " --q nan,0");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctracc model: --q: \"nan\" is not a finite number\n");
}

TEST(CompareCommand, TableAndPlots) {
  // A quote and a space in the path: gnuplot runs without a shell, and the path is quoted for
  // gnuplot's own syntax.
  const std::string dir = ::testing::TempDir() + "/ctracc_compare_plots it's";
  std::filesystem::remove_all(dir);
  const auto r =
      run_ctracc("compare --config " + kPaper + " --duration 6.5 --out-dir \"" + dir + "\"");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* c : {"ct ", "ct_af ", "ctracc "}) EXPECT_THAT(r.out, HasSubstr(c));
  EXPECT_THAT(r.out, HasSubstr("dEp %"));
  for (const char* c : {"ct", "ct_af", "ctracc"}) {
    for (const char* fig : {"position", "velocity", "torque"}) {
      const auto png = std::filesystem::path(dir) / (std::string(c) + "_" + fig + ".png");
      ASSERT_TRUE(std::filesystem::exists(png)) << png;
      std::ifstream f(png, std::ios::binary);
      char magic[4] = {};
      f.read(magic, 4);
      EXPECT_EQ(std::string(magic + 1, 3), "PNG");
    }
  }
  // Only the figures are left: the data and the script went to gnuplot through its stdin.
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
  }
  EXPECT_EQ(files, 9u);
  std::filesystem::remove_all(dir);
}

TEST(CompareCommand, WithoutGnuplotTheErrorSaysWhatToInstall) {
  const std::string dir = ::testing::TempDir() + "/ctracc_compare_no_gnuplot";
  std::filesystem::remove_all(dir);
  const auto r = ctracc::test::run_command("env PATH=/nonexistent " CTRACC_BINARY_DIR
                                           "/src/app/ctracc compare --config " +
                                           kPaper + " --duration 6.5 --out-dir " + dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err,
            "ctracc compare: cannot run gnuplot (is Debian's gnuplot-nox installed?): No such "
            "file or directory\n");
  // Nothing was left behind for the figures that could not be drawn.
  EXPECT_TRUE(!std::filesystem::exists(dir) || std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

TEST(ReportCommand, MalformedCsvNamesTheLine) {
  const std::string csv = ::testing::TempDir() + "/ctracc_bad.csv";
  std::ofstream(csv) << "t,qd1,q1,dqd1,dq1,tau1,rho1,state\n0,0,0,0,0,0,0,tracking\n"
                        "0.001,0,x,0,0,0,0,tracking\n";
  const auto r = run_ctracc("report " + csv);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr(csv + ":3:"));
  std::filesystem::remove(csv);
}

TEST(ReportCommand, AnUnknownStateIsRefusedBeforeTheFileIsRead) {
  const auto r = run_ctracc("report /nonexistent.csv --state Tracking");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "ctracc report: --state: 'Tracking' is not a state (disabled, holding, moving, "
            "tracking, stopping, disabling, faulted, stopped, streaming, teach) nor all\n");
}

// A log whose rows hold no tracking (a hold, say) names what it does hold and the way out.
TEST(ReportCommand, ALogWithoutTrackingRowsSaysWhatItHolds) {
  const std::string csv = ::testing::TempDir() + "/ctracc_holding.csv";
  {
    std::ofstream f(csv);
    f << "t,qd1,q1,dqd1,dq1,tau1,rho1,state\n";
    for (int k = 0; k < 10; ++k) f << k * 0.001 << ",0.1,0.1,0,0,0,0,holding\n";
  }
  const auto r = run_ctracc("report " + csv);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "ctracc report: " + csv + ": no row in state tracking (of 10 rows: 10 holding)\n");
  const auto held = run_ctracc("report " + csv + " --state holding --json");
  ASSERT_EQ(held.status, 0) << held.err;
  const auto doc = nlohmann::json::parse(held.out);
  EXPECT_EQ(doc["state"], "holding");
  EXPECT_EQ(doc["rows_counted"], 10);
  EXPECT_EQ(doc["short_window"], true);  // 9 ms, far less than 2π s
  std::filesystem::remove(csv);
}

// A log of an earlier version (no state column) reads as it did, with a warning.
TEST(ReportCommand, ALogWithoutTheStateColumnCountsEveryRowAndSaysSo) {
  const std::string csv = ::testing::TempDir() + "/ctracc_old.csv";
  {
    std::ofstream f(csv);
    f << "t,qd1,q1,dqd1,dq1,tau1,rho1\n";
    for (int k = 0; k < 20; ++k) f << k * 0.001 << ",0.1,0.05,0,0,0,0\n";
  }
  const auto r = run_ctracc("report " + csv + " --period 0.01 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "ctracc report: warning: " + csv +
                       ":1: no state column (a log written before the state was logged): every "
                       "row counts as tracking\n");
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["rows_counted"], 20);
  EXPECT_DOUBLE_EQ(doc["joints"][0]["Ep"].get<double>(), 0.05 * 0.05);
  std::filesystem::remove(csv);
}

TEST(ReportCommand, ACutShortLastRowIsLeftOutAndSaidSo) {
  // A daemon that crashed or filled the disk mid-row leaves a last line without its newline.
  const std::string csv = ::testing::TempDir() + "/ctracc_cut.csv";
  {
    std::ofstream f(csv);
    f << "t,qd1,q1,dqd1,dq1,tau1,rho1,state\n";
    for (int k = 0; k < 20; ++k) f << k * 0.001 << ",0.1,0.1,0,0,0,0,tracking\n";
    f << "0.02,0.1,0.";  // cut short
  }
  const auto r = run_ctracc("report " + csv + " --period 0.01");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr(": 20 rows"));
  // (0.009, 0.019]: 10 samples of the 20 tracking rows.
  EXPECT_THAT(r.out,
              HasSubstr("Ep, Ev over the last period of the 20 rows in state tracking of 20 (10 "
                        "samples, t = 0.0090 to 0.0190 s)"))
      << r.out;
  EXPECT_THAT(r.err, HasSubstr("ctracc report: warning: " + csv + ":22: the last row is cut short"))
      << r.err;
  const auto j = run_ctracc("report " + csv + " --period 0.01 --json");
  ASSERT_EQ(j.status, 0) << j.err;
  const auto doc = nlohmann::json::parse(j.out);
  ASSERT_EQ(doc["warnings"].size(), 1u);
  std::filesystem::remove(csv);
}

}  // namespace
