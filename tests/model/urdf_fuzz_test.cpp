// Mutated URDFs (seeded, so every run tries the same ones): byte and bit flips, deletions,
// truncations, duplicated lines, huge and non-finite numbers, stray markup, rewired links,
// repeated fragments. Every load must either succeed with a finite chain or throw UrdfError:
// never another exception, never a crash, never a long wait, and all of it on a thread with
// the daemon's smallest stack.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ctracc/model/urdf_loader.hpp"
#include "small_stack_thread.hpp"

namespace {

using ctracc::model::Chain;
using ctracc::model::load_urdf_string;
using ctracc::model::UrdfError;
using ctracc::model::UrdfLoadOptions;

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Seeds: the shipped arms and a compact one with every attribute the loader reads.
const std::array<std::string, 3> kSeeds = {
    read_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper.urdf"),
    read_file(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf"),
    R"(<?xml version="1.0"?><robot name="arm"><link name="base"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1" rpy="0 0 0.2"/>
<axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="20" velocity="2"/><dynamics damping="0.7" friction="0.8"/></joint>
<link name="l1"><inertial><origin xyz="0.15 0 0" rpy="0 0.3 0"/><mass value="2.5"/>
<inertia ixx="0.11" ixy="0.01" ixz="0.02" iyy="0.12" iyz="0.03" izz="0.13"/></inertial></link>
<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/></joint>
<link name="l2"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<joint name="tool" type="fixed"><parent link="l2"/><child link="tool0"/><origin xyz="0.2 0 0"/></joint>
<link name="tool0"/></robot>
)"};

const std::array<const char*, 10> kNumbers = {
    "1e308", "-1e308", "1e309", "1e-320", "nan", "inf", "99999999999999999999", "-0", "0", "1e18"};

const std::array<const char*, 22> kFragments = {
    "<",
    ">",
    "\"",
    "'",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<?xml",
    "?>",
    "</a>",
    "<a>",
    "<a/>",
    "&#x41;",
    "&",
    "\xC3",
    "\xFF",
    "/>",
    "<!DOCTYPE r>",
    "<link name=\"l1\"/>",
    "<joint name=\"back\" type=\"fixed\"><parent link=\"l2\"/><child link=\"l1\"/></joint>",
    "<joint name=\"loop\" type=\"revolute\"><parent link=\"tool0\"/><child link=\"base\"/>"
    "<limit effort=\"1\" velocity=\"1\"/></joint>"};

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::string mutate(std::string text) {
    const int operations = 1 + static_cast<int>(pick(3));
    for (int k = 0; k < operations && !text.empty(); ++k) apply(text);
    return text;
  }

 private:
  std::size_t pick(std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }

  void apply(std::string& t) {
    const std::size_t at = pick(t.size());
    switch (pick(9)) {
      case 0:  // any byte
        t[at] = static_cast<char>(pick(256));
        break;
      case 1:  // one bit
        t[at] = static_cast<char>(t[at] ^ (1 << pick(8)));
        break;
      case 2:  // a few bytes gone
        t.erase(at, 1 + pick(20));
        break;
      case 3:  // truncated
        t.resize(at);
        break;
      case 4: {  // a line (an element, mostly) twice
        const std::size_t begin = t.rfind('\n', at) == std::string::npos ? 0 : t.rfind('\n', at);
        const std::size_t end = std::min(t.find('\n', at), t.size());
        t.insert(end, t.substr(begin, end - begin));
        break;
      }
      case 5: {  // a number replaced by a huge or non-finite one
        const std::size_t digit = t.find_first_of("0123456789", at);
        if (digit == std::string::npos) break;
        const std::size_t end = std::min(t.find_first_not_of("0123456789.e-", digit), t.size());
        t.replace(digit, end - digit, kNumbers[pick(kNumbers.size())]);
        break;
      }
      case 6:  // stray markup
        t.insert(at, kFragments[pick(kFragments.size())]);
        break;
      case 7: {  // a joint's parent or child rewired to another link (cycles, two parents)
        const std::size_t ref = t.find("link=\"", at);
        const std::size_t name = t.find("name=\"", pick(t.size()));
        if (ref == std::string::npos || name == std::string::npos) break;
        const std::size_t ref_end = t.find('"', ref + 6);
        const std::size_t name_end = t.find('"', name + 6);
        if (ref_end == std::string::npos || name_end == std::string::npos) break;
        const std::string target = t.substr(name + 6, name_end - (name + 6));
        t.replace(ref + 6, ref_end - (ref + 6), target);
        break;
      }
      default: {  // a fragment repeated (deep nesting, long names, many attributes)
        const std::string piece = t.substr(at, 1 + pick(30));
        std::string repeated;
        const std::size_t copies = 10 + pick(3000);
        for (std::size_t c = 0; c < copies; ++c) repeated += piece;
        t.insert(at, repeated);
        break;
      }
    }
  }

  std::mt19937_64 rng_;
};

bool chain_is_finite(const Chain& chain) {
  for (const auto& j : chain.joints) {
    if (!j.placement.matrix().allFinite() || !j.axis.allFinite() ||
        std::abs(j.axis.norm() - 1.0) > 1e-12 || !std::isfinite(j.body.mass) ||
        !j.body.com.allFinite() || !j.body.inertia_com.allFinite() ||
        !std::isfinite(j.limits.lower) || !std::isfinite(j.limits.upper) ||
        !std::isfinite(j.limits.effort) || !std::isfinite(j.limits.velocity)) {
      return false;
    }
  }
  return chain.tip_placement.matrix().allFinite() && chain.dof() > 0;
}

TEST(UrdfFuzz, EveryMutatedUrdfLoadsOrThrowsUrdfError) {
  constexpr int kMutations = 4000;
  constexpr double kMaxSecondsPerLoad = 2.0;  // a clean load takes about a millisecond
  std::vector<std::string> failures;
  int loaded = 0;
  int refused = 0;
  double slowest_s = 0.0;
  ctracc::test::run_with_stack(ctracc::test::kDaemonMinThreadStackBytes, [&] {
    Mutator mutator(20240611);
    for (int i = 0; i < kMutations; ++i) {
      const std::string xml = mutator.mutate(kSeeds[static_cast<std::size_t>(i) % kSeeds.size()]);
      // Every third load names base and tip links, as a configuration may.
      UrdfLoadOptions options;
      if (i % 3 == 1) options.base_link = "l1";
      if (i % 3 == 2) options.tip_link = "link1";
      const auto start = std::chrono::steady_clock::now();
      try {
        const Chain chain = load_urdf_string(xml, "fuzz.urdf", options);
        ++loaded;
        if (!chain_is_finite(chain))
          failures.push_back("mutation " + std::to_string(i) + ": non-finite chain");
      } catch (const UrdfError& e) {
        ++refused;
        const std::string what = e.what();
        if (what.rfind("fuzz.urdf: ", 0) != 0) {
          failures.push_back("mutation " + std::to_string(i) +
                             ": message without the source: " + what);
        }
      } catch (const std::exception& e) {
        failures.push_back("mutation " + std::to_string(i) + ": " + typeid(e).name() + ": " +
                           e.what());
      } catch (...) {
        failures.push_back("mutation " + std::to_string(i) + ": a non-std exception");
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      slowest_s = std::max(slowest_s, seconds);
      if (seconds > kMaxSecondsPerLoad) {
        failures.push_back("mutation " + std::to_string(i) + ": took " + std::to_string(seconds) +
                           " s");
      }
    }
  });
  for (const auto& f : failures) ADD_FAILURE() << f;
  EXPECT_EQ(loaded + refused, kMutations);
  // The mutations must exercise both outcomes, or the test proves little.
  EXPECT_GT(loaded, kMutations / 20) << "loaded " << loaded;
  EXPECT_GT(refused, kMutations / 2) << "refused " << refused;
  std::printf("%d loaded, %d refused, slowest load %.3f s\n", loaded, refused, slowest_s);
}

}  // namespace
