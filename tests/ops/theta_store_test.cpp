// ThetaStore, the Θ file's schema: exact round trips, every way a file can be wrong, the old file
// surviving a save that fails half-way, and what restore() says. The fingerprint and setting Θ
// are tested in tests/control, the atomic replacement in tests/common.

#include "ctracc/app/theta_store.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "../app/run_command.hpp"
#include "ctracc/control/rule_base_layout.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "file_size_limit.hpp"
#include "socket_test_support.hpp"

namespace ctracc::app {
namespace {

using ::testing::HasSubstr;

namespace fs = std::filesystem;
using test::read_whole_file;
using test::TempDirectory;

std::vector<Eigen::VectorXd> random_theta(const std::vector<std::size_t>& sizes, unsigned seed,
                                          double max = 100.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, max);
  std::vector<Eigen::VectorXd> theta;
  for (const std::size_t n : sizes) {
    Eigen::VectorXd t(static_cast<Eigen::Index>(n));
    for (Eigen::Index l = 0; l < t.size(); ++l) t[l] = u(rng);
    if (t.size() > 2) {
      t[0] = 0.0;
      t[1] = 1e-300;  // denormal-adjacent and exact zeros survive too
    }
    theta.push_back(t);
  }
  return theta;
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

std::vector<std::string> leftovers(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".theta.json.", 0) == 0) names.push_back(name);
  }
  return names;
}

TEST(ThetaStore, RoundTripIsExact) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  EXPECT_EQ(store.path(), dir.file("theta.json"));
  const auto theta = random_theta({625, 25, 1}, 1);
  store.save("fnv1a64:0123456789abcdef", theta);
  const ThetaLoadResult loaded = store.load("fnv1a64:0123456789abcdef", {625, 25, 1});
  ASSERT_TRUE(loaded) << loaded.reason;
  ASSERT_EQ(loaded.theta->size(), 3u);
  for (std::size_t b = 0; b < theta.size(); ++b) {
    ASSERT_EQ((*loaded.theta)[b].size(), theta[b].size());
    for (Eigen::Index l = 0; l < theta[b].size(); ++l) {
      EXPECT_EQ((*loaded.theta)[b][l], theta[b][l]) << b << " " << l;  // bit for bit
    }
  }
  EXPECT_THAT(loaded.reason, HasSubstr("3 rule bases, 651 values"));
  EXPECT_EQ(test::file_mode(store.path()), 0640u);
  EXPECT_TRUE(leftovers(dir.path()).empty());
  // Saving again replaces it.
  const auto other = random_theta({625, 25, 1}, 2);
  store.save("fnv1a64:0123456789abcdef", other);
  EXPECT_EQ((*store.load("fnv1a64:0123456789abcdef", {625, 25, 1}).theta)[1], other[1]);
  // No rule bases (Case 1) is a valid, empty file.
  store.save("fnv1a64:0000000000000000", {});
  const ThetaLoadResult none = store.load("fnv1a64:0000000000000000", {});
  ASSERT_TRUE(none) << none.reason;
  EXPECT_TRUE(none.theta->empty());
}

// Every refusal is "FILE: reason" or "FILE: field.path: reason", exactly; a field of the wrong
// type used to escape as nlohmann's own exception text without the file.
TEST(ThetaStore, WrongFilesAreRefusedWithTheFileAndTheField) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  const std::string f = "fnv1a64:0123456789abcdef";
  const std::string file = store.path();
  ThetaLoadResult r = store.load(f, {25});
  EXPECT_FALSE(r);
  EXPECT_EQ(r.reason, file + ": does not exist (no saved Theta)");

  store.save(f, random_theta({25, 25}, 3));
  r = store.load("fnv1a64:fedcba9876543210", {25, 25});
  EXPECT_FALSE(r);
  EXPECT_EQ(r.reason, file + ": fingerprint: \"" + f +
                          "\" was saved for another controller layout (now "
                          "fnv1a64:fedcba9876543210); starting from theta_initial");
  r = store.load(f, {25});
  EXPECT_EQ(r.reason, file + ": rule_bases: holds 2 rule bases, the controller has 1");
  r = store.load(f, {25, 24});
  EXPECT_EQ(
      r.reason,
      file + ": rule_bases[1].theta: holds 25 values, the controller's rule base has 24 rules");

  const std::string head0 = R"({"format": "ctracc-theta", "version": 1, )";
  const std::string head = head0 + R"("fingerprint": ")" + f + R"(", "rule_bases": [)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"",
       ": is corrupt (not JSON: parse error at line 1, column 1: syntax error while parsing value "
       "- "
       "unexpected end of input; "
       "expected '[', '{', or a literal); ignoring it"},
      {"[1, 2, 3]", ": is not a ctracc Theta file (a JSON array, not an object); ignoring it"},
      {"{}", ": format: missing: not a ctracc Theta file"},
      {R"({"format": "something else"})",
       ": format: is \"something else\", expected \"ctracc-theta\": not a ctracc Theta file"},
      {R"({"format": 5})", ": format: is 5, expected \"ctracc-theta\": not a ctracc Theta file"},
      {R"({"format": "ctracc-theta", "version": 2})", ": version: 2 is not supported (expected 1)"},
      {R"({"format": "ctracc-theta", "version": 4294967297})",
       ": version: 4294967297 is not supported (expected 1)"},
      {R"({"format": "ctracc-theta", "version": -1})",
       ": version: -1 is not supported (expected 1)"},
      {R"({"format": "ctracc-theta", "version": "1"})",
       ": version: is \"1\", expected the integer 1"},
      {R"({"format": "ctracc-theta", "version": 1.0})",
       ": version: is 1.0, expected the integer 1"},
      {R"({"format": "ctracc-theta", "fingerprint": "x"})", ": version: missing"},
      {head0.substr(0, head0.size() - 2) + "}", ": fingerprint: missing"},
      {head0 + R"("fingerprint": 7})", ": fingerprint: is 7, expected a string"},
      {head0 + R"("fingerprint": null})", ": fingerprint: is null, expected a string"},
      {head0 + R"("saved_unix_s": "yesterday", "fingerprint": "x"})",
       ": saved_unix_s: is \"yesterday\", expected an integer number of seconds"},
      {head0 + R"("fingerprint": ")" + f + R"("})", ": rule_bases: missing"},
      {head0 + R"("fingerprint": ")" + f + R"(", "rule_bases": {"a": 1}})",
       ": rule_bases: is {\"a\":1}, expected a list"},
      {head + "7]}", ": rule_bases[0]: is 7, expected an object"},
      {head + R"({"rules": 2}]})", ": rule_bases[0].theta: missing"},
      {head + R"({"rules": 2, "theta": "12"}]})",
       ": rule_bases[0].theta: is \"12\", expected a list"},
      {head + R"({"theta": [1, 2]}]})", ": rule_bases[0].rules: missing"},
      {head + R"({"rules": 3, "theta": [1, 2]}]})",
       ": rule_bases[0].rules: is 3, but theta holds 2 values"},
      {head + R"({"rules": "2", "theta": [1, 2]}]})",
       ": rule_bases[0].rules: is \"2\", but theta holds 2 values"},
      {head + R"({"rules": -2, "theta": [1, 2]}]})",
       ": rule_bases[0].rules: is -2, but theta holds 2 values"},
      {head + R"({"rules": 2, "theta": [1, -0.5]}]})",
       ": rule_bases[0].theta[1]: is -0.5 (not a finite number >= 0)"},
      {head + R"({"rules": 2, "theta": [1, null]}]})",
       ": rule_bases[0].theta[1]: is null (not a finite number >= 0)"},
      {head + R"({"rules": 2, "theta": ["2", 1]}]})",
       ": rule_bases[0].theta[0]: is \"2\" (not a finite number >= 0)"},
      {head + R"({"rules": 2, "theta": [1, [1]]}]})",
       ": rule_bases[0].theta[1]: is [1] (not a finite number >= 0)"},
      {head + R"({"rules": 2, "theta": [1, 1e999]}]})",
       ": is corrupt (not JSON: number overflow parsing '1e999'); ignoring it"},
      {head + R"({"rules": 2, "theta": [1, ")" + std::string(100, 'x') + R"("]}]})",
       ": rule_bases[0].theta[1]: is \"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx... (not a finite "
       "number >= 0)"},
  };
  for (const auto& [text, expected] : cases) {
    write_file(store.path(), text);
    r = store.load(f, {2});
    EXPECT_FALSE(r) << text;
    EXPECT_EQ(r.reason, file + expected) << text;
  }
  // Binary garbage and invalid UTF-8 are JSON errors too, with the file first.
  for (const std::string& text : {std::string("\x00\x01garbage", 9),
                                  head + R"({"rules": 1, "theta": [")" + "\xff\xfe" + R"("]}]})"}) {
    write_file(store.path(), text);
    r = store.load(f, {1});
    EXPECT_EQ(r.reason.rfind(file + ": is corrupt (not JSON: ", 0), 0u) << r.reason;
  }
  write_file(store.path(), head + R"({"rules": 2, "theta": [1, 2e3]}]})");
  EXPECT_TRUE(store.load(f, {2})) << "a hand-written valid file loads";
}

// Every value of a valid file replaced by one of each JSON type: load() never throws, and every
// refusal names the file and the field.
TEST(ThetaStore, EveryFieldOfTheWrongTypeIsAFieldError) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  const std::string f = "fnv1a64:0123456789abcdef";
  const std::vector<std::string> replacements = {
      "null", "true", "-3", "2.5", "\"s\"", "[]", "{}", "[1,2]", "18446744073709551615"};
  const nlohmann::json valid = {{"format", "ctracc-theta"},
                                {"version", 1},
                                {"fingerprint", f},
                                {"saved_unix_s", 1700000000},
                                {"rule_bases", {{{"rules", 2}, {"theta", {1.0, 2.0}}}}}};
  const std::vector<std::pair<nlohmann::json::json_pointer, std::string>> fields = {
      {"/format"_json_pointer, "format"},
      {"/version"_json_pointer, "version"},
      {"/fingerprint"_json_pointer, "fingerprint"},
      {"/saved_unix_s"_json_pointer, "saved_unix_s"},
      {"/rule_bases"_json_pointer, "rule_bases"},
      {"/rule_bases/0"_json_pointer, "rule_bases[0]"},
      {"/rule_bases/0/rules"_json_pointer, "rule_bases[0].rules"},
      {"/rule_bases/0/theta"_json_pointer, "rule_bases[0].theta"},
      {"/rule_bases/0/theta/1"_json_pointer, "rule_bases[0].theta[1]"},
  };
  for (const auto& [pointer, field] : fields) {
    for (const std::string& replacement : replacements) {
      nlohmann::json doc = valid;
      doc[pointer] = nlohmann::json::parse(replacement);
      write_file(store.path(), doc.dump());
      ThetaLoadResult r;
      ASSERT_NO_THROW(r = store.load(f, {2})) << field << " = " << replacement;
      if (r) continue;  // e.g. theta[1] = -3 is refused, 2.5 is a valid value
      EXPECT_EQ(r.reason.rfind(store.path() + ": ", 0), 0u) << r.reason;
      // The field (or, for a whole rule base or list replaced, the field inside it that is now
      // missing or of another size) is named.
      EXPECT_THAT(r.reason, HasSubstr(": " + field))
          << field << " = " << replacement << " -> " << r.reason;
    }
  }
}

// A FIFO at the path used to block the daemon's start in open(2) until someone wrote to it.
TEST(ThetaStore, AFifoOrALinkAtThePathIsRefusedAtOnce) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  ASSERT_EQ(::mkfifo(store.path().c_str(), 0600), 0);
  auto load = std::async(std::launch::async, [&] { return store.load("f", {1}); });
  if (load.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
    const int writer = ::open(store.path().c_str(), O_WRONLY | O_NONBLOCK);
    load.wait();
    if (writer >= 0) ::close(writer);
    FAIL() << "load() blocked on the FIFO";
  }
  EXPECT_EQ(load.get().reason, store.path() + ": is a FIFO, not a regular file");
  fs::remove(store.path());
  store.save("f", random_theta({1}, 3));
  fs::rename(store.path(), dir.file("real.json"));
  fs::create_symlink(dir.file("real.json"), store.path());
  EXPECT_EQ(
      store.load("f", {1}).reason,
      store.path() + ": is a symbolic link, not a regular file (symbolic links are not followed)");
}

TEST(ThetaStore, EveryTruncationIsDetected) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  const std::string f = "fnv1a64:0123456789abcdef";
  store.save(f, random_theta({25, 3}, 4));
  const std::string whole = read_whole_file(store.path());
  ASSERT_EQ(whole.back(), '\n');
  // Every cut that drops more than the final newline leaves a file that is refused.
  for (std::size_t length = 0; length + 1 < whole.size(); ++length) {
    write_file(store.path(), whole.substr(0, length));
    const ThetaLoadResult r = store.load(f, {25, 3});
    ASSERT_FALSE(r) << "truncated to " << length << " of " << whole.size() << " bytes loads";
  }
  write_file(store.path(), whole.substr(0, whole.size() - 1));
  EXPECT_TRUE(store.load(f, {25, 3}));
}

TEST(ThetaStore, NonFiniteThetaIsNotSaved) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  store.save("f", random_theta({4}, 5));
  const std::string before = read_whole_file(store.path());
  auto bad = random_theta({4}, 6);
  bad[0][2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(store.save("f", bad), ThetaStoreError);
  EXPECT_EQ(read_whole_file(store.path()), before);
}

TEST(ThetaStore, TheOldFileSurvivesAWriteThatFailsHalfWay) {
  TempDirectory dir;
  ThetaStore store({dir.path(), "theta.json", false});
  const std::string f = "fnv1a64:0123456789abcdef";
  store.save(f, random_theta({25}, 7));
  const std::string before = read_whole_file(store.path());
  ASSERT_LT(before.size(), 4096u);
  // write() fails with EFBIG after the first 4 KiB of the new file; the store reports the
  // atomic write's refusal as its own error (the write itself: tests/common).
  const int status = test::exit_status_under_file_size_limit(4096, [&] {
    try {
      store.save(f, random_theta({625}, 8));
    } catch (const ThetaStoreError& e) {
      const std::string what = e.what();
      return what.find("write of") != std::string::npos &&
                     what.find("the previous file is unchanged") != std::string::npos
                 ? 0
                 : 2;
    }
    return 1;  // the save went through: the limit did not bite
  });
  EXPECT_EQ(status, 0) << "1: saved despite the limit, 2: wrong message";
  EXPECT_EQ(read_whole_file(store.path()), before);
  EXPECT_TRUE(store.load(f, {25}));
  EXPECT_TRUE(leftovers(dir.path()).empty()) << "the partial temporary file is removed";
}

TEST(ThetaStore, DirectoriesAndLeftovers) {
  TempDirectory dir;
  ThetaStore created({dir.file("state"), "theta.json", true});
  created.save("f", random_theta({3}, 12));
  EXPECT_EQ(test::file_mode(dir.file("state")) & 0750u, 0750u);
  EXPECT_EQ(test::file_mode(created.path()), 0640u);
  EXPECT_TRUE(created.load("f", {3}));

  ThetaStore missing({dir.file("state-missing"), "theta.json", false});
  EXPECT_THROW(missing.save("f", random_theta({3}, 13)), ThetaStoreError);
  ThetaStore no_parent({dir.file("a/b"), "theta.json", true});
  EXPECT_THAT([&] { no_parent.save("f", random_theta({3}, 14)); },
              ::testing::ThrowsMessage<ThetaStoreError>(
                  HasSubstr(dir.file("a/b") + ": cannot create the state directory")));
  // A temporary file left by a crash mid-save is removed by the next save.
  write_file(dir.file("state/.theta.json.AbC123"), "{\"format\": \"ctr");
  created.save("f", random_theta({3}, 15));
  EXPECT_TRUE(leftovers(dir.file("state")).empty());
}

class ThetaStoreController : public ::testing::Test {
 protected:
  static control::Ctracc make(const control::CtraccOptions& options) {
    return control::Ctracc(
        model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper_nominal.urdf"),
        options);
  }
  TempDirectory dir;
  ThetaStore store{{dir.path(), "theta.json", false}};
};

TEST_F(ThetaStoreController, SaveAndRestoreAController) {
  control::CtraccOptions options = control::paper_options(2);
  options.theta_max = 1000.0;
  control::Ctracc first = make(options);
  EXPECT_EQ(controller_fingerprint(first), controller_fingerprint(options));
  ASSERT_EQ(first.rule_base_count(), 1u);
  const auto learned = random_theta({first.rule_base(0).rule_count()}, 16, 50.0);
  first.set_theta(0, learned[0]);
  store.save(first);

  control::Ctracc second = make(options);
  const ThetaLoadResult r = store.restore(second);
  ASSERT_TRUE(r) << r.reason;
  EXPECT_EQ(r.clipped, 0u);
  EXPECT_EQ(r.reason, "Θ restored from " + store.path() + " (1 rule base, 625 values)");
  EXPECT_EQ(controller_theta(second)[0], learned[0]);

  // Retuned gains keep Θ; a lower theta_max caps it.
  control::CtraccOptions retuned = options;
  retuned.Kp *= 1.5;
  retuned.theta_max = 25.0;
  control::Ctracc third = make(retuned);
  const ThetaLoadResult capped = store.restore(third);
  ASSERT_TRUE(capped) << capped.reason;
  std::size_t above = 0;
  for (Eigen::Index l = 0; l < learned[0].size(); ++l) above += learned[0][l] > 25.0 ? 1 : 0;
  EXPECT_GT(above, 0u);
  EXPECT_EQ(capped.clipped, above);
  // The line the daemon logs says so.
  EXPECT_EQ(capped.reason, "Θ restored from " + store.path() + " (1 rule base, 625 values); " +
                               std::to_string(above) + " values above theta_max capped to it");
  EXPECT_EQ(controller_theta(third)[0], Eigen::VectorXd(learned[0].cwiseMin(25.0)));
}

TEST_F(ThetaStoreController, AnotherLayoutStartsFromThetaInitial) {
  control::CtraccOptions options = control::paper_options(2);
  control::Ctracc first = make(options);
  first.set_theta(0, random_theta({first.rule_base(0).rule_count()}, 17, 50.0)[0]);
  store.save(first);

  control::CtraccOptions per_joint = options;
  per_joint.rule_bases = control::per_joint_rule_bases(2);
  control::Ctracc other = make(per_joint);
  const ThetaLoadResult r = store.restore(other);
  EXPECT_FALSE(r);
  EXPECT_THAT(r.reason, HasSubstr("another controller layout"));
  for (const auto& t : controller_theta(other)) EXPECT_EQ(t.maxCoeff(), options.theta_initial);

  control::CtraccOptions computed_torque = options;
  computed_torque.control_case = control::ControlCase::kComputedTorque;
  control::Ctracc ct = make(computed_torque);
  EXPECT_FALSE(store.restore(ct));
}

}  // namespace
}  // namespace ctracc::app
