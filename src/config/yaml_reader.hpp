#pragma once
// Typed reading of a yaml-cpp tree with the key path of every value, so that every error names
// FILE: key.path: reason. Private to the config module: no YAML::Node leaves src/config/.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/config/config_error.hpp"

namespace ctracc::config::detail {

/// A mapping (or any node) of the document with its position in it. Reading a key marks it as
/// known; `finish()` refuses the keys nobody read (unknown keys are errors, not ignored).
class YamlMap {
 public:
  YamlMap(YAML::Node node, std::string file, std::string path);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string key_path(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

  bool has(const std::string& key) const;
  /// A nested mapping; an absent key gives an empty mapping (all defaults).
  YamlMap map(const std::string& key);
  /// The raw node of a key (absent: a null node).
  YAML::Node node(const std::string& key);

  double number(const std::string& key, double fallback);
  double number(const std::string& key);  ///< required
  /// A number in [lo, hi] (or (lo, hi] when `lo_open`).
  double number_in(const std::string& key, double fallback, double lo, double hi,
                   bool lo_open = false);
  long integer_in(const std::string& key, long fallback, long lo, long hi);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key, const std::string& fallback);
  std::string string(const std::string& key);  ///< required
  /// One of `choices`.
  std::string choice(const std::string& key, const std::string& fallback,
                     std::initializer_list<const char*> choices);
  std::vector<std::string> strings(const std::string& key);
  /// A path; relative paths are resolved against the directory of the YAML file.
  std::string path_value(const std::string& key, const std::string& fallback);
  /// A vector of `size` finite numbers: a scalar (broadcast) or a list.
  Eigen::VectorXd vector(const std::string& key, Eigen::Index size,
                         const Eigen::VectorXd& fallback);
  /// A size x size matrix: a scalar s (s·I), a list (diagonal) or a list of rows.
  Eigen::MatrixXd matrix(const std::string& key, Eigen::Index size,
                         const Eigen::MatrixXd& fallback);

  /// The node itself (to keep its text, e.g. for comparing sections on reload).
  const YAML::Node& raw() const { return node_; }

  /// Refuses every key of this mapping that was never read.
  void finish() const;

 private:
  double to_number(const YAML::Node& n, const std::string& key) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::vector<std::string> read_;
};

/// Parses a file into its root mapping; YAML syntax errors become ConfigError with the line.
YAML::Node load_yaml_file(const std::string& file);

}  // namespace ctracc::config::detail
