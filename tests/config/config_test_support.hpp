#pragma once
// Files for the configuration tests: variants of the shipped files written next to them (so that
// their relative paths still resolve), scratch directories, and the error a file gets.

#include <gtest/gtest.h>
#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"
#include "sanitizer_stack_scale.hpp"

namespace ctracc::config::test {

using ctracc::test::kStackScale;

inline const std::string kSourceDir = CTRACC_SOURCE_DIR;
inline const std::string kPaper = kSourceDir + "/config/paper/two_link.yaml";
inline const std::string kFixtures = kSourceDir + "/tests/fixtures/config/";
inline const std::string kNominalUrdf = kSourceDir + "/config/urdf/two_link_paper_nominal.urdf";
inline const std::string kTrueUrdf = kSourceDir + "/config/urdf/two_link_paper.urdf";

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// The stack of the daemon's threads other than the loop at its smallest
/// (loop.other_thread_stack_kib: 64): reloads run there.
inline constexpr std::size_t kSmallStackBytes = 64 * 1024;

/// Runs `body` on a new thread with `stack_bytes` (times kStackScale) of stack and waits for it.
inline void run_on_stack(std::size_t stack_bytes, const std::function<void()>& body) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  ASSERT_EQ(pthread_attr_setstacksize(&attr, stack_bytes * kStackScale), 0);
  pthread_t thread;
  auto* fn = new std::function<void()>(body);
  const int created = pthread_create(
      &thread, &attr,
      [](void* arg) -> void* {
        auto* f = static_cast<std::function<void()>*>(arg);
        (*f)();
        delete f;
        return nullptr;
      },
      fn);
  pthread_attr_destroy(&attr);
  if (created != 0) delete fn;
  ASSERT_EQ(created, 0);
  pthread_join(thread, nullptr);
}

/// load_config_file + validate_controller: "no error", or the ConfigError's message. Any other
/// exception fails the test (it must never escape the loader).
inline std::string error_of(const std::string& path) {
  try {
    const Config c = load_config_file(path);
    validate_controller(c);
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": not a ConfigError: " << e.what();
    return std::string("not a ConfigError: ") + e.what();
  }
  return "no error";
}

/// A file written for one test and removed after it.
class ScratchFile {
 public:
  ScratchFile(std::string path, const std::string& text) : path_(std::move(path)) {
    write_text(path_, text);
  }
  ~ScratchFile() { std::filesystem::remove(path_); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// `origin` with each `from` replaced by its `to` (each must occur), written next to it.
class VariantFile {
 public:
  VariantFile(const std::string& origin,
              const std::vector<std::pair<std::string, std::string>>& replacements) {
    std::string text = read_text(origin);
    for (const auto& [from, to] : replacements) {
      const auto at = text.find(from);
      EXPECT_NE(at, std::string::npos) << "'" << from << "' is not in " << origin;
      if (at != std::string::npos) text.replace(at, from.size(), to);
    }
    text_ = text;
    path_ = (std::filesystem::path(origin).parent_path() /
             (".test_variant_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) +
              ".yaml"))
                .string();
    write_text(path_, text);
  }
  ~VariantFile() { std::filesystem::remove(path_); }
  VariantFile(const VariantFile&) = delete;
  VariantFile& operator=(const VariantFile&) = delete;
  const std::string& path() const { return path_; }
  /// The 1-based line on which `needle` first occurs in the written text.
  int line_of(const std::string& needle) const {
    const auto at = text_.find(needle);
    EXPECT_NE(at, std::string::npos) << needle;
    return 1 +
           static_cast<int>(std::count(text_.begin(), text_.begin() + static_cast<long>(at), '\n'));
  }

 private:
  std::string path_;
  std::string text_;
  static inline int counter_ = 0;
};

/// A fresh directory under the test's temporary directory, removed (with its content) after.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = ::testing::TempDir() + "/ctracc_config_test_XXXXXX";
    path_ = ::mkdtemp(pattern.data()) != nullptr ? pattern : std::string();
    EXPECT_FALSE(path_.empty());
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all,
                                 std::filesystem::perm_options::add, ec);
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  /// Writes `name` and returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    write_text(file(name), text);
    return file(name);
  }

 private:
  std::string path_;
};

/// A small valid two-link configuration with absolute URDF paths (it may be written anywhere),
/// followed by `extra` (more sections).
inline std::string two_link_yaml(const std::string& extra = "") {
  return "robot:\n  urdf: " + kNominalUrdf + "\nhal:\n  sim:\n    urdf: " + kTrueUrdf + "\n" +
         extra;
}

}  // namespace ctracc::config::test
