// The configuration file as a file and as YAML text: its size, encoding, nesting (bounded before
// yaml-cpp's recursive parser sees it, so that a reload on a 64 KiB thread cannot overflow its
// stack), duplicate keys at every level, and the forms of numbers and integers.

#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <functional>
#include <random>

#include "config_test_support.hpp"
#include "yaml_text_limits.hpp"

namespace ctracc::config::test {
namespace {

using namespace std::string_literals;
using detail::kMaxNestingDepth;
using detail::nesting_depth;

std::string error_on_small_stack(const std::string& path) {
  std::string result;
  run_on_stack(kSmallStackBytes, [&] { result = error_of(path); });
  return result;
}

// The depth of the tree yaml-cpp builds (collections; the root mapping is 1).
int tree_depth(const YAML::Node& n) {
  if (!n.IsMap() && !n.IsSequence()) return 0;
  int deepest = 0;
  for (const auto& item : n) {
    if (n.IsMap()) {
      deepest = std::max({deepest, tree_depth(item.first), tree_depth(item.second)});
    } else {
      deepest = std::max(deepest, tree_depth(item));
    }
  }
  return 1 + deepest;
}

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

TEST(YamlNesting, ScanCountsWhatYamlCppNests) {
  struct Case {
    std::string text;
    int depth;
    int scan_depth = 0;  // where the scan counts more than yaml-cpp nests (0: the same)
  };
  const std::vector<Case> cases{
      {"a: 1\n", 1},
      {"a: [[1, 2], [3]]\n", 3},
      {"a: {b: {c: [1]}}\n", 4},
      {"a:\n  b:\n    c: 1\n", 3},
      {"- - - 1\n", 3},
      {"a:\n- 1\n- 2\n", 2},                  // a sequence at the column of its key still nests
      {"a:\n- b:\n  - c: 1\n", 5},            // and so on at every level
      {"a: \"[[[[{{{{\"\n", 1},               // brackets in quoted scalars,
      {"a: '[[['' [[['\n", 1},                // with their escapes,
      {"a: x[[[[\n", 1},                      // in plain scalars,
      {"a: 1 # [[[[[[[[\n", 1},               // in comments
      {"a: |\n  [[[[[[\n  {{{{\nb: 1\n", 1},  // and in block scalars do not count
      {"a: >-\n   [[[\n\n   [[[\nb: [1]\n", 2},
      {"a: b\n  [[[[ c\n", 1},      // a plain scalar continued on the next line
      {"? [a, [b]]\n: 1\n", 3, 4},  // after `? ` a flow may be a key: counted
      {"a: [b, 'c, [d', [e]]\n", 3},
      {"a: [\"x\":[1]]\n", 4},  // a JSON-like key in a flow sequence: its own mapping
  };
  for (const Case& c : cases) {
    EXPECT_EQ(nesting_depth(c.text), c.scan_depth != 0 ? c.scan_depth : c.depth) << c.text;
    EXPECT_EQ(tree_depth(YAML::Load(c.text)), c.depth) << c.text;
  }
}

// Random YAML documents: block mappings and sequences (also the compact forms), flow
// collections with pairs, quoted scalars with brackets, comments and block scalars.
class RandomYaml {
 public:
  explicit RandomYaml(std::uint32_t seed) : rng_(seed) {}

  std::string document() {
    std::string out;
    block(out, 1 + below(6), 0);
    return out;
  }

 private:
  int below(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }

  std::string scalar() {
    static const char* const kScalars[] = {"a",
                                           "b c",
                                           "'[x, {y'",
                                           "\"]}\\\"[\"",
                                           "1",
                                           "-2.5",
                                           "x#y",
                                           "k:v",
                                           "\"a: b\"",
                                           "'it''s ['",
                                           "~",
                                           "x[[",
                                           "'multi\n  line [['",
                                           "\"esc \\\" {{\""};
    return kScalars[below(static_cast<int>(std::size(kScalars)))];
  }

  std::string flow(int depth) {
    if (depth <= 0 || below(4) == 0) return scalar();
    std::string out = below(2) == 0 ? "[" : "{";
    const bool seq = out == "[";
    const int n = below(4);
    for (int i = 0; i < n; ++i) {
      out += i == 0 ? "" : ", ";
      if (seq && below(3) == 0) out += "k" + std::to_string(i) + ": ";  // a pair entry
      if (!seq) out += "k" + std::to_string(i) + ": ";
      out += flow(depth - 1);
    }
    return out + (seq ? "]" : "}");
  }

  void block(std::string& out, int depth, int indent) {
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    const bool seq = below(2) == 0;
    const int n = 1 + below(3);
    for (int i = 0; i < n; ++i) {
      out += pad + (seq ? "- " : "k" + std::to_string(i) + ":");
      const int what = depth <= 0 ? 0 : below(6);
      if (what == 0) {
        out += (seq ? "" : " ") + flow(depth) + (below(4) == 0 ? "  # [[[{{" : "") + "\n";
      } else if (what == 1) {
        out += (seq ? "|" : " |") + std::string("\n") + pad + "   [[[ {{{\n" + pad + "   ]]\n";
      } else if (what == 2 && !seq) {
        out += "\n";
        block(out, depth - 1, indent);  // a sequence at the key's column (compact)
        if (out.size() >= 2 && out.compare(out.size() - 1, 1, "\n") != 0) out += "\n";
      } else {
        out += "\n";
        block(out, depth - 1, indent + 2 + below(2));
      }
    }
  }

  std::mt19937 rng_;
};

// The scan must never count less than yaml-cpp nests (that would let a deep file reach the
// recursive parser): random documents and random strings of YAML's indicator characters,
// compared with the tree yaml-cpp builds where it parses them at all.
TEST(YamlNesting, ScanIsNeverShallowerThanYamlCppOnRandomTexts) {
  std::mt19937 rng(20240611);
  const std::string alphabet = "[]{}-:,'\"#|>?&! \n\n  ab1\\";
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1);
  std::uniform_int_distribution<int> length(1, 120);
  RandomYaml documents(7);
  int parsed = 0;
  int deep = 0;
  for (int trial = 0; trial < 30000; ++trial) {
    std::string text;
    if (trial % 2 == 0) {
      text = documents.document();
      // A few characters changed: near-valid texts.
      for (int k = trial % 3; k > 0 && !text.empty(); --k)
        text[std::uniform_int_distribution<std::size_t>(0, text.size() - 1)(rng)] =
            alphabet[pick(rng)];
    } else {
      const int n = length(rng);
      for (int i = 0; i < n; ++i) text += alphabet[pick(rng)];
    }
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception&) {
      continue;
    }
    ++parsed;
    const int depth = tree_depth(root);
    if (depth >= 5) ++deep;
    ASSERT_GE(nesting_depth(text), depth) << "'" << text << "'";
  }
  // The comparison is exercised, on deep documents too.
  EXPECT_GT(parsed, 5000);
  EXPECT_GT(deep, 500);
}

TEST(YamlNesting, DeepFlowIsRefusedBeforeParsingOnA64KiBStack) {
  ScratchDir dir;
  const std::string path =
      dir.write("deep.yaml",
                two_link_yaml("run:\n  duration_s: " + repeat("[", 200) + repeat("]", 200) + "\n"));
  // The run section is line 6 and its value line 7: level 2 (run) + 31 brackets = 33.
  EXPECT_EQ(error_on_small_stack(path), path + ": line 7: nested deeper than 32 levels");
}

TEST(YamlNesting, DeepIndentationIsRefusedWithTheLine) {
  ScratchDir dir;
  std::string text = two_link_yaml("run:\n");
  std::string indent = "  ";
  for (int level = 0; level < 200; ++level) {
    text += indent + "k:\n";
    indent += "  ";
  }
  const std::string path = dir.write("indent.yaml", text);
  // Line 6 + k holds level k + 1 (the root is level 1): level 33 is line 38.
  EXPECT_EQ(error_on_small_stack(path), path + ": line 38: nested deeper than 32 levels");
}

// At the limit the file reaches yaml-cpp, which nests that deep on a 64 KiB stack without
// harm; the loader then refuses it for what it is.
TEST(YamlNesting, AtTheLimitTheParserRunsOnA64KiBStack) {
  ScratchDir dir;
  const int brackets = kMaxNestingDepth - 2;  // below root and run
  const std::string flow = dir.write(
      "flow.yaml",
      two_link_yaml("run:\n  duration_s: " + repeat("[", brackets) + repeat("]", brackets) + "\n"));
  EXPECT_EQ(error_on_small_stack(flow),
            flow + ": run.duration_s: expected a number, got a list or mapping (line 7)");
  // The compact form a scan might take for half as deep: key, then a sequence at its column.
  std::string text = two_link_yaml("run:\n  duration_s:\n");
  std::string indent = "  ";
  for (int level = 0; level < (kMaxNestingDepth - 2) / 2; ++level) {
    text += indent + "- k:\n";
    indent += "  ";
  }
  const std::string compact = dir.write("compact.yaml", text);
  EXPECT_EQ(nesting_depth(read_text(compact)), tree_depth(YAML::LoadFile(compact)));
  EXPECT_EQ(error_on_small_stack(compact),
            compact + ": run.duration_s: expected a number, got a list or mapping (line 8)");
}

TEST(YamlNesting, ThePaperScenarioLoadsOnA64KiBStack) {
  EXPECT_EQ(error_on_small_stack(kPaper), "no error");
  EXPECT_EQ(error_on_small_stack(kSourceDir + "/config/puma560.yaml"), "no error");
}

TEST(YamlNesting, BracketsInStringsAndCommentsAreNotNesting) {
  ScratchDir dir;
  const std::string brackets = repeat("[", 40) + repeat("{", 40);
  const std::string path = dir.write(
      "strings.yaml", two_link_yaml("# " + brackets + "\ntelemetry:\n  log_path: \"/tmp/" +
                                    brackets + ".csv\"  # " + brackets + "\n"));
  const Config c = load_config_file(path);
  EXPECT_EQ(c.telemetry.log_path, "/tmp/" + brackets + ".csv");
}

TEST(YamlNesting, AliasCycleIsRefused) {
  ScratchDir dir;
  const std::string path = dir.write("cycle.yaml", two_link_yaml("run: &a {x: *a}\n"));
  EXPECT_EQ(error_of(path), path + ": line 6: nested deeper than 32 levels (through aliases)");
}

TEST(YamlNesting, AliasExpansionIsBounded) {
  // Each level uses the previous one 16 times: 16^6 nodes through aliases.
  std::string text = "l0: &l0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (int level = 1; level <= 6; ++level) {
    const std::string name = "l" + std::to_string(level);
    text += name + ": &" + name + " [";
    for (int k = 0; k < 16; ++k) text += (k == 0 ? "*l" : ", *l") + std::to_string(level - 1);
    text += "]\n";
  }
  ScratchDir dir;
  const std::string path = dir.write("laughs.yaml", two_link_yaml(text));
  EXPECT_EQ(error_of(path),
            path + ": the document has more than 1048576 nodes (counting each use of an alias)");
}

TEST(ConfigFile, DuplicateKeysAreRefusedWithBothLines) {
  {
    VariantFile v(kPaper, {{"  kv: 20", "  kv: 20\n  kp: -5"}});
    EXPECT_EQ(error_of(v.path()), v.path() + ": controller.kp: duplicate key (lines " +
                                      std::to_string(v.line_of("  kp: 100")) + " and " +
                                      std::to_string(v.line_of("  kp: -5")) + ")");
  }
  {
    VariantFile v(kPaper, {{"run:\n", "loop:\n  rate_hz: 500\nrun:\n"}});
    EXPECT_EQ(error_of(v.path()), v.path() + ": loop: duplicate key (lines " +
                                      std::to_string(v.line_of("loop:")) + " and " +
                                      std::to_string(v.line_of("  rate_hz: 500") - 1) + ")");
  }
  {
    VariantFile v(kPaper, {{"sigma: 0.2124}   # NB", "sigma: 0.2124, sigma: 0.3}   # NB"}});
    const std::string line = std::to_string(v.line_of("sigma: 0.3"));
    EXPECT_EQ(error_of(v.path()), v.path() +
                                      ": controller.fuzzy.position_labels.sigma: duplicate key "
                                      "(lines " +
                                      line + " and " + line + ")");
  }
  {
    VariantFile v(kPaper, {{"{joint: 2, amplitude_Nm", "{joint: 2, joint: 1, amplitude_Nm"}});
    const std::string line = std::to_string(v.line_of("joint: 2, joint: 1"));
    EXPECT_EQ(error_of(v.path()), v.path() +
                                      ": hal.sim.disturbance[1].joint: duplicate key "
                                      "(lines " +
                                      line + " and " + line + ")");
  }
}

TEST(ConfigFile, KeysMustBeNames) {
  ScratchDir dir;
  const std::string path = dir.write("key.yaml", two_link_yaml("[run]: 1\n"));
  EXPECT_EQ(error_of(path), path + ": a key must be a name, not a list or mapping (line 6)");
}

TEST(ConfigFile, TheFileItself) {
  ScratchDir dir;
  EXPECT_EQ(error_of(dir.path()), dir.path() + ": is a directory, not a file");
  const std::string loop = dir.file("loop.yaml");
  std::filesystem::create_symlink(loop, loop);
  EXPECT_EQ(error_of(loop), loop + ": cannot read: Too many levels of symbolic links");
  const std::string long_name = dir.file(std::string(300, 'x') + ".yaml");
  EXPECT_EQ(error_of(long_name), long_name + ": cannot read: File name too long");
  EXPECT_EQ(error_of("/dev/null"), "/dev/null: is not a regular file");
  const std::string big = dir.write("big.yaml", two_link_yaml() + "#" + std::string(1 << 20, 'x'));
  EXPECT_EQ(error_of(big),
            big + ": is larger than 1048576 bytes (1 MiB), the limit of a configuration file");
  const std::string nul = dir.write("nul.yaml", two_link_yaml() +
                                                    "run:\n  duration_s: 1\0"
                                                    "0\n"s);
  EXPECT_EQ(error_of(nul),
            nul + ": line 7: contains a NUL byte (a configuration file is UTF-8 text)");
  const std::string utf16 = dir.write("utf16.yaml", "\xFF\xFEr\0o\0b\0o\0t\0:\0"s);
  EXPECT_EQ(error_of(utf16), utf16 + ": is UTF-16 or UTF-32 text; a configuration file is UTF-8");
}

TEST(ConfigFile, UnreadableDirectoryAndFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads whatever the permissions say";
  ScratchDir dir;
  const std::string inside = dir.write("a.yaml", two_link_yaml());
  ::chmod(dir.path().c_str(), 0);
  EXPECT_EQ(error_of(inside), inside + ": cannot read: Permission denied");
  ::chmod(dir.path().c_str(), 0700);
  ::chmod(inside.c_str(), 0);
  EXPECT_EQ(error_of(inside), inside + ": cannot read: Permission denied");
}

TEST(ConfigFile, NumbersAndIntegers) {
  // The paper file with `from` replaced by `to`: the error after "FILE: ", with the line of `to`.
  const auto check = [](const std::string& from, const std::string& to,
                        const std::string& expected) {
    VariantFile v(kPaper, {{from, to}});
    EXPECT_EQ(error_of(v.path()),
              v.path() + ": " + expected + " (line " + std::to_string(v.line_of(to)) + ")");
  };
  check("rate_hz: 1000", "rate_hz: 1e400",
        "loop.rate_hz: '1e400' is beyond the range of a double (1.8e308)");
  check("kappa: 10 ", "kappa: 1e-400 ",
        "controller.fuzzy.kappa: '1e-400' is below the smallest double (4.9e-324); write 0 for 0");
  check("kappa: 10 ", "kappa: .inf ", "controller.fuzzy.kappa: the value must be finite");
  check("kappa: 10 ", "kappa: 0x10 ", "controller.fuzzy.kappa: expected a number, got '0x10'");
  // yaml-cpp's own conversion reads 010 as octal 8.
  check("substeps: 10 ", "substeps: 010 ",
        "hal.sim.substeps: '010': a leading zero is ambiguous (octal in YAML 1.1); write the "
        "decimal number without it, or 0o... for octal");
  check("substeps: 10 ", "substeps: 10.0 ", "hal.sim.substeps: expected an integer, got '10.0'");
  check("substeps: 10 ", "substeps: 99999999999999999999 ",
        "hal.sim.substeps: '99999999999999999999' is beyond the range of a 64-bit integer");
  // Hex, octal and subnormal numbers are what they say.
  {
    VariantFile v(kPaper, {{"substeps: 10 ", "substeps: 0xA "},
                           {"lambda_per_s: 0.03", "lambda_per_s: 1e-310"},
                           {"fifo_priority: 80", "fifo_priority: 0o120"}});
    const Config c = load_config_file(v.path());
    EXPECT_EQ(c.hal.sim.plant.substeps, 10);
    EXPECT_EQ(c.controller.lambda, 1e-310);
    EXPECT_EQ(c.loop.fifo_priority, 80);
  }
}

}  // namespace
}  // namespace ctracc::config::test
