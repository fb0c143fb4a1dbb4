// The shipped configuration files (config/, tests/fixtures/config/) mutated at random, seeded:
// lines deleted, duplicated, swapped and re-indented; numbers replaced by nan, inf, 1e308, -0,
// subnormals and huge integers; values nested hundreds of levels deep; indicator characters
// sprinkled in; files cut short. load_config_file + validate_controller must then either
// succeed or throw ConfigError whose message starts with the file's name: never another
// exception, never a crash, and in bounded time. Each load runs on a 64 KiB stack, as a reload
// of the daemon does on a thread of loop.other_thread_stack_kib.

#include <chrono>
#include <cstdlib>
#include <functional>
#include <random>

#include "config_test_support.hpp"

namespace ctracc::config::test {
namespace {

// Where the numbers of a line are, as [-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)? finds them scanning
// left to right (std::regex is not used: gcc 12 warns inside <regex> at -O1 with the sanitizers).
std::vector<std::pair<std::size_t, std::size_t>> number_spans(const std::string& l) {
  const auto digits = [&](std::size_t from) {
    std::size_t k = from;
    while (k < l.size() && l[k] >= '0' && l[k] <= '9') ++k;
    return k - from;
  };
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  for (std::size_t i = 0; i < l.size();) {
    std::size_t j = i + ((l[i] == '-' || l[i] == '+') ? 1 : 0);
    const std::size_t whole = digits(j);
    j += whole;
    if (j < l.size() && l[j] == '.' && digits(j + 1) > 0) {
      j += 1 + digits(j + 1);
    } else if (whole == 0) {
      ++i;
      continue;
    }
    if (j < l.size() && (l[j] == 'e' || l[j] == 'E')) {
      const std::size_t sign = j + 1 < l.size() && (l[j + 1] == '-' || l[j + 1] == '+') ? 1 : 0;
      const std::size_t exponent = digits(j + 1 + sign);
      if (exponent > 0) j += 1 + sign + exponent;
    }
    spans.emplace_back(i, j - i);
    i = j;
  }
  return spans;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  return text;
}

class Mutator {
 public:
  explicit Mutator(std::uint32_t seed) : rng_(seed) {}

  std::string mutate(const std::string& text) {
    std::vector<std::string> lines = split_lines(text);
    const int count = 1 + below(3);
    for (int i = 0; i < count && !lines.empty(); ++i) mutate_once(lines);
    std::string out = join_lines(lines);
    if (below(20) == 0) out.resize(static_cast<std::size_t>(below(static_cast<int>(out.size()))));
    return out;
  }

 private:
  int below(int n) { return n <= 0 ? 0 : std::uniform_int_distribution<int>(0, n - 1)(rng_); }

  std::string nested(int depth) {
    std::string open, close;
    const bool maps = below(2) == 0;
    for (int d = 0; d < depth; ++d) {
      open += maps ? "{a: " : "[";
      close += maps ? "}" : "]";
    }
    return open + "1" + close;
  }

  std::string replacement_number() {
    static const char* const kValues[] = {
        "nan",    ".nan",       "inf",        ".inf",
        "-.inf",  "1e308",      "-1e308",     "1e-320",
        "-0",     "0",          "-1",         "1e400",
        "1e-400", "0x7fffffff", "4294967296", "99999999999999999999",
        "1.5",    "-1e9",       "010",        "0o17",
        "1e6",    "3",          "2",          "7",
        "100000", "16777216",   "0.0001",     "true",
        "''",     "[]",         "{}",         "~"};
    return kValues[below(static_cast<int>(std::size(kValues)))];
  }

  void mutate_once(std::vector<std::string>& lines) {
    const auto n = static_cast<int>(lines.size());
    const auto at = static_cast<std::size_t>(below(n));
    switch (below(9)) {
      case 0:  // delete a line
        lines.erase(lines.begin() + static_cast<long>(at));
        break;
      case 1:  // duplicate a line, next to it or elsewhere
        lines.insert(lines.begin() + (below(2) == 0 ? static_cast<long>(at) : below(n)), lines[at]);
        break;
      case 2:  // swap two lines
        std::swap(lines[at], lines[static_cast<std::size_t>(below(n))]);
        break;
      case 3:
      case 4: {  // replace a number
        std::string& l = lines[at];
        const std::vector<std::pair<std::size_t, std::size_t>> spans = number_spans(l);
        if (spans.empty()) break;
        const auto [pos, len] =
            spans[static_cast<std::size_t>(below(static_cast<int>(spans.size())))];
        l.replace(pos, len, replacement_number());
        break;
      }
      case 5: {  // nest a value deeply
        std::string& l = lines[at];
        const std::size_t colon = l.find(": ");
        const int depth = below(3) == 0 ? 200 + below(200) : 1 + below(40);
        if (colon != std::string::npos)
          l = l.substr(0, colon + 2) + nested(depth);
        else
          l += " " + nested(depth);
        break;
      }
      case 6: {  // change the indentation
        std::string& l = lines[at];
        if (below(2) == 0 && !l.empty() && l[0] == ' ')
          l.erase(0, static_cast<std::size_t>(1 + below(2)));
        else
          l.insert(0, std::string(static_cast<std::size_t>(1 + below(4)), ' '));
        break;
      }
      case 7: {  // sprinkle indicator characters
        static const std::string kChars = "[]{}:-,'\"#&*!|>?%@`\t";
        std::string& l = lines[at];
        const auto pos = static_cast<std::size_t>(below(static_cast<int>(l.size()) + 1));
        l.insert(pos, 1, kChars[static_cast<std::size_t>(below(static_cast<int>(kChars.size())))]);
        break;
      }
      default: {  // deep block nesting
        std::string block = lines[at];
        std::string indent = "  ";
        for (int d = 0; d < 20 + below(200); ++d) {
          block += "\n" + indent + "k:";
          indent += "  ";
        }
        lines[at] = block;
        break;
      }
    }
  }

  std::mt19937 rng_;
};

// What happened to one load: "" for success or a ConfigError naming the file, else why not.
std::string outcome_on_small_stack(const std::string& path) {
  std::string outcome;
  run_on_stack(kSmallStackBytes, [&] {
    try {
      const Config c = load_config_file(path);
      validate_controller(c);
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      if (what.rfind(path + ": ", 0) != 0) outcome = "ConfigError not naming the file: " + what;
    } catch (const std::exception& e) {
      outcome = std::string("not a ConfigError: ") + e.what();
    } catch (...) {
      outcome = "an exception that is not a std::exception";
    }
  });
  return outcome;
}

TEST(ConfigMutations, LoadingNeverThrowsAnythingButAConfigErrorNamingTheFile) {
  std::vector<std::string> sources{kPaper, kSourceDir + "/config/paper/tuned.yaml",
                                   kSourceDir + "/config/paper/two_link_socketcan.yaml",
                                   kSourceDir + "/config/puma560.yaml"};
  for (const auto& entry : std::filesystem::directory_iterator(kFixtures)) {
    if (entry.path().extension() == ".yaml" &&
        entry.path().filename().string().rfind(".test_variant_", 0) != 0)
      sources.push_back(entry.path().string());
  }
  std::sort(sources.begin(), sources.end());
  // CTRACC_CONFIG_MUTATIONS=N runs more (or fewer) than the default, CTRACC_CONFIG_MUTATION_SEED
  // other mutations.
  const char* count_env = std::getenv("CTRACC_CONFIG_MUTATIONS");
  const char* seed_env = std::getenv("CTRACC_CONFIG_MUTATION_SEED");
  const int mutations = count_env != nullptr ? std::atoi(count_env) : 3000;
  Mutator mutator(seed_env != nullptr ? static_cast<std::uint32_t>(std::atol(seed_env)) : 20240611);
  int accepted = 0;
  double slowest_s = 0.0;
  for (int m = 0; m < mutations; ++m) {
    const std::string& source = sources[static_cast<std::size_t>(m) % sources.size()];
    const std::string mutated = mutator.mutate(read_text(source));
    const std::string path = (std::filesystem::path(source).parent_path() /
                              (".test_variant_mutation_" + std::to_string(::getpid()) + ".yaml"))
                                 .string();
    write_text(path, mutated);
    const auto start = std::chrono::steady_clock::now();
    const std::string outcome = outcome_on_small_stack(path);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    slowest_s = std::max(slowest_s, seconds);
    if (outcome.empty()) {
      try {
        static_cast<void>(load_config_file(path));
        ++accepted;
      } catch (const ConfigError&) {
      }
    }
    std::filesystem::remove(path);
    ASSERT_EQ(outcome, "") << "mutation " << m << " of " << source << ":\n" << mutated;
    ASSERT_LT(seconds, 5.0) << "mutation " << m << " of " << source << ":\n" << mutated;
  }
  // Some mutations keep a valid file (a changed number in range, a deleted optional key).
  EXPECT_GT(accepted, mutations / 50);
  std::cout << mutations << " mutations, " << accepted << " accepted, slowest " << slowest_s
            << " s\n";
}

}  // namespace
}  // namespace ctracc::config::test
