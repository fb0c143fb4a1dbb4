#include "ctracc/telemetry/telemetry_csv_reader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <random>
#include <sstream>

#include "ctracc/telemetry/telemetry_error.hpp"
#include "test_files.hpp"

namespace ctracc::telemetry {
namespace {

using ::testing::HasSubstr;

std::string parse_error(const std::string& text) {
  std::istringstream in(text);
  try {
    parse_telemetry_csv(in, "run.csv");
  } catch (const TelemetryError& e) {
    return e.what();
  }
  return "(no error)";
}

const char* const kHeader1 = "t,qd1,q1,dqd1,dq1,tau1,rho1,state\n";

TEST(TelemetryCsvReader, ReadsTwoJointsWithCrlfSpacesAndBlankLines) {
  std::istringstream in(
      "t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state\r\n"
      "0,1,2,3,4,5,6,7,8,9,10,11,12,moving\r\n"
      "\r\n"
      " 0.001 , -1e-3,2,3,4,5,6,7,8,9,10,11,+12, tracking \n"
      "\n");
  const TelemetryLog log = parse_telemetry_csv(in, "run.csv");
  ASSERT_EQ(log.dof(), 2u);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.state(0), 2u);  // moving
  EXPECT_EQ(log.state(1), kTrackingRowState);
  EXPECT_TRUE(log.warnings().empty());
  EXPECT_EQ(log.time_s(1), 0.001);
  EXPECT_EQ(log.value(1, Quantity::kQd, 0), -1e-3);
  EXPECT_EQ(log.value(0, Quantity::kRho, 1), 12.0);
  EXPECT_EQ(log.value(1, Quantity::kRho, 1), 12.0);
  EXPECT_EQ(log.value(0, Quantity::kQ, 1), 8.0);
  EXPECT_EQ(log.source(), "run.csv");
}

TEST(TelemetryCsvReader, HeaderErrorsNameLineAndColumn) {
  EXPECT_EQ(parse_error(""), "run.csv: empty, expected a header line starting with 't,qd1,q1'");
  EXPECT_THAT(parse_error("time,qd1,q1,dqd1,dq1,tau1,rho1\n"),
              HasSubstr("run.csv:1: column 1 is 'time', expected 't'"));
  EXPECT_THAT(parse_error("t,qd1,q1,dqd1,dq1,tau1\n"),
              HasSubstr("run.csv:1: 6 columns, expected 2 + 6 n"));
  EXPECT_THAT(parse_error("t,state\n"), HasSubstr("run.csv:1: 2 columns, expected 2 + 6 n"));
  // After the state only a post-mortem's tau_req<J>, all of them.
  EXPECT_THAT(parse_error("t,qd1,q1,dqd1,dq1,tau1,rho1,state,tau1\n"),
              HasSubstr("run.csv:1: column 9 is 'tau1', expected 'tau_req1'"));
  EXPECT_THAT(parse_error("t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state,tau_req1\n"),
              HasSubstr("run.csv:1: 15 columns, expected 16 for 2 joints"));
  EXPECT_THAT(parse_error("\nt,qd1,dq1,dqd1,q1,tau1,rho1\n"),
              HasSubstr("run.csv:2: column 3 is 'dq1', expected 'q1'"));
  EXPECT_THAT(parse_error("t,qd1,q1,dqd1,dq1,tau1,rho1,qd3,q3,dqd3,dq3,tau3,rho3\n"),
              HasSubstr("column 8 is 'qd3', expected 'qd2'"));
}

TEST(TelemetryCsvReader, RowErrorsNameLineAndField) {
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,3,4,5,6,tracking\n0.1,1,2,3,4,5,6\n"),
            "run.csv:3: 7 fields, expected 8 as in the header");
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,1.2.3,4,5,6,tracking\n"),
            "run.csv:2: field 4 (dqd1): '1.2.3' is not a number");
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,,4,5,6,tracking\n"),
            "run.csv:2: field 4 (dqd1): '' is not a number");
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,3 4,4,5,6,tracking\n"),
            "run.csv:2: field 4 (dqd1): '3 4' is not a number");
  EXPECT_EQ(
      parse_error(std::string(kHeader1) + "0.5,1,2,3,4,5,6,tracking\n0.5,1,2,3,4,5,6,tracking\n"),
      "run.csv:3: t = 0.5 is not after the previous row's t = 0.5 (time must increase "
      "strictly)");
  EXPECT_EQ(parse_error(std::string(kHeader1) + "nan,1,2,3,4,5,6,tracking\n"),
            "run.csv:2: t is not finite");
  const std::string states =
      "disabled, holding, moving, tracking, stopping, disabling, faulted, stopped, streaming, "
      "teach";
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,3,4,5,6,3\n"),
            "run.csv:2: field 8 (state): '3' is not a state (" + states + ")");
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,3,4,5,6,Tracking\n"),
            "run.csv:2: field 8 (state): 'Tracking' is not a state (" + states + ")");
  EXPECT_EQ(parse_error(std::string(kHeader1) + "0,1,2,3,4,5,6,\n"),
            "run.csv:2: field 8 (state): '' is not a state (" + states + ")");
}

// A log written before the state column: read as before, every row tracking, and said so.
TEST(TelemetryCsvReader, ALogWithoutTheStateColumnIsReadAsTrackingWithAWarning) {
  std::istringstream in("t,qd1,q1,dqd1,dq1,tau1,rho1\n0,1,2,3,4,5,6\n0.001,1,2,3,4,5,6.5\n");
  const TelemetryLog log = parse_telemetry_csv(in, "old.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.layout().width(), 8u);
  EXPECT_EQ(log.value(1, Quantity::kRho, 0), 6.5);
  EXPECT_EQ(log.state(0), kTrackingRowState);
  EXPECT_EQ(log.state(1), kTrackingRowState);
  ASSERT_EQ(log.warnings().size(), 1u);
  EXPECT_EQ(log.warnings()[0],
            "old.csv:1: no state column (a log written before the state was logged): every row "
            "counts as tracking");
  EXPECT_EQ(parse_error("t,qd1,q1,dqd1,dq1,tau1,rho1\n0,1,2,3,4,5,6,tracking\n"),
            "run.csv:2: 8 fields, expected 7 as in the header");
}

// `ctraccctl dump` writes the log's columns and then tau_req<J>: read like a log, the extra
// columns checked as numbers and not kept.
TEST(TelemetryCsvReader, APostmortemDumpReadsLikeALog) {
  const std::string header =
      "t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state,tau_req1,tau_req2\n";
  std::istringstream in(header +
                        "0.25,1,2,3,4,5,6,7,8,9,10,11,12,tracking,50,-60\n"
                        "0.251,1,2,3,4,5,6,7,8,9,10,11,12,moving,nan,1e3\n");
  const TelemetryLog log = parse_telemetry_csv(in, "dump.csv");
  ASSERT_EQ(log.dof(), 2u);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.layout().width(), 14u);
  EXPECT_EQ(log.value(0, Quantity::kTau, 1), 11.0);
  EXPECT_EQ(log.value(1, Quantity::kRho, 1), 12.0);
  EXPECT_EQ(log.state(0), kTrackingRowState);
  EXPECT_EQ(log.state(1), 2u);
  EXPECT_TRUE(log.warnings().empty());
  std::istringstream bad(header + "0.25,1,2,3,4,5,6,7,8,9,10,11,12,tracking,50,x\n");
  EXPECT_THAT([&] { parse_telemetry_csv(bad, "dump.csv"); },
              ::testing::ThrowsMessage<TelemetryError>(
                  ::testing::Eq("dump.csv:2: field 16 (tau_req2): 'x' is not a number")));
}

TEST(TelemetryCsvReader, NonFiniteMeasurementsAreKept) {
  std::istringstream in(std::string(kHeader1) + "0,1,2,3,4,nan,-inf,tracking\n");
  const TelemetryLog log = parse_telemetry_csv(in, "run.csv");
  EXPECT_TRUE(std::isnan(log.value(0, Quantity::kTau, 0)));
  EXPECT_EQ(log.value(0, Quantity::kRho, 0), -std::numeric_limits<double>::infinity());
}

TEST(TelemetryCsvReader, MissingFileNamesThePath) {
  const std::string path = testing::temp_path("does-not-exist.csv");
  EXPECT_THAT([&] { read_telemetry_csv(path); },
              ::testing::ThrowsMessage<TelemetryError>(::testing::Eq(
                  path + ": cannot open the telemetry log: No such file or directory")));
}

TEST(TelemetryCsvReader, HeaderOnlyGivesAnEmptyLog) {
  const std::string path = testing::temp_path("header-only.csv");
  testing::write_text(path, kHeader1);
  const TelemetryLog log = read_telemetry_csv(path);
  EXPECT_EQ(log.dof(), 1u);
  EXPECT_TRUE(log.empty());
}

// The writer ends every line with a newline: a last line without one was cut by a crash or a full
// disk, even when it happens to hold the right number of numbers (here "6" was "6.25").
TEST(TelemetryCsvReader, ALastRowCutShortIsLeftOutWithAWarning) {
  for (const std::string cut :
       {"0.002,1,2,3,4,5,6,tracking", "0.002,1,2,3", "0.002,1,2,3,4,5,6,track"}) {
    std::istringstream in(std::string(kHeader1) +
                          "0,1,2,3,4,5,6,tracking\n0.001,1,2,3,4,5,6,tracking\n" + cut);
    const TelemetryLog log = parse_telemetry_csv(in, "run.csv");
    EXPECT_EQ(log.size(), 2u) << cut;
    ASSERT_EQ(log.warnings().size(), 1u) << cut;
    EXPECT_EQ(log.warnings()[0],
              "run.csv:4: the last row is cut short (no newline at the end of the file: the writer "
              "was interrupted or its disk is full); left out");
  }
  // A complete file has no warning; trailing blanks without a newline are nothing.
  std::istringstream whole(std::string(kHeader1) + "0,1,2,3,4,5,6,holding\n  \r");
  const TelemetryLog log = parse_telemetry_csv(whole, "run.csv");
  EXPECT_EQ(log.size(), 1u);
  EXPECT_TRUE(log.warnings().empty());
  // A header cut short (here at a joint boundary: it would read as one joint) is an error.
  EXPECT_EQ(parse_error("t,qd1,q1,dqd1,dq1,tau1,rho1,state"),
            "run.csv:1: the header line is cut short (no newline at the end of the file)");
}

// read_telemetry_csv on a FIFO used to wait for a writer forever; anything but a regular file is
// refused at once, by its kind.
TEST(TelemetryCsvReader, AFifoOrDirectoryIsRefusedAtOnce) {
  const std::string fifo = testing::temp_path("reader.fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(testing::error_of_call_on_fifo([&] { read_telemetry_csv(fifo); }, fifo, O_WRONLY),
            fifo + ": is a FIFO, not a regular file");
  const std::string dir = testing::temp_path("reader-dir");
  std::filesystem::create_directories(dir);
  EXPECT_THAT([&] { read_telemetry_csv(dir); },
              ::testing::ThrowsMessage<TelemetryError>(
                  ::testing::Eq(dir + ": is a directory, not a regular file")));
}

// Thousands of mutations of a valid log (bytes flipped, inserted, deleted, lines duplicated or
// cut): the reader either reads it or throws TelemetryError naming the source; nothing else.
TEST(TelemetryCsvReader, MutatedLogsGiveATelemetryErrorOrALog) {
  std::string valid = "t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state\n";
  for (int k = 0; k < 20; ++k) {
    valid += std::to_string(k * 1e-3);
    for (int i = 0; i < 12; ++i) valid += "," + std::to_string(0.25 * (k + i) - 1.5);
    valid += k < 5 ? ",moving\n" : ",tracking\n";
  }
  std::mt19937 rng(20240611);
  const std::string alphabet = "0123456789.,-+eEnaifgmovtrck \t\r\n\x00\xff";
  std::size_t logs = 0, errors = 0;
  for (int round = 0; round < 5000; ++round) {
    std::string text = valid;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 6) {
        case 0:
          text[at] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          text.insert(at, 1, alphabet[rng() % alphabet.size()]);
          break;
        case 2:
          text.erase(at, 1 + rng() % 16);
          break;
        case 3:
          text.resize(at);
          break;
        case 4: {
          const std::size_t end = text.find('\n', at);
          if (end != std::string::npos) text.insert(at, text.substr(at, end - at + 1));
          break;
        }
        default:
          text[at] = static_cast<char>(rng() % 256);
      }
    }
    std::istringstream in(text);
    try {
      const TelemetryLog log = parse_telemetry_csv(in, "mutant.csv");
      ++logs;
      EXPECT_LE(log.warnings().size(), 2u);  // no state column; a last row cut short
      for (std::size_t i = 0; i < log.size(); ++i) ASSERT_LT(log.state(i), kRowStateNames.size());
    } catch (const TelemetryError& e) {
      ++errors;
      ASSERT_EQ(std::string(e.what()).rfind("mutant.csv", 0), 0u) << e.what();
    } catch (const std::exception& e) {
      FAIL() << "not a TelemetryError: " << e.what() << "\n" << text;
    }
  }
  EXPECT_GT(logs, 100u);
  EXPECT_GT(errors, 100u);
  // The same through files, a few hundred of them.
  for (int round = 0; round < 300; ++round) {
    std::string text = valid;
    text.resize(rng() % (text.size() + 1));
    const std::string path = testing::temp_path("mutant.csv");
    testing::write_text(path, text);
    try {
      read_telemetry_csv(path);
    } catch (const TelemetryError& e) {
      ASSERT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace ctracc::telemetry
