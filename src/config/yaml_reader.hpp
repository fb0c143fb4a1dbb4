#pragma once
// Typed reading of a yaml-cpp tree with the key path of every value, so that every error names
// FILE: key.path: reason. Private to the config module: no YAML::Node leaves src/config/.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <functional>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/config/config_error.hpp"

namespace ctracc::config::detail {

/// Key path -> canonical text of the effective value (Config::values).
using ValueMap = std::map<std::string, std::string>;

/// A mapping (or any node) of the document with its position in it. Reading a key marks it as
/// known; `finish()` refuses the keys nobody read (unknown keys are errors, not ignored). With a
/// ValueMap, every typed read records the key's effective value (present or defaulted) there.
class YamlMap {
 public:
  YamlMap(const YAML::Node& node, std::string file, std::string path, ValueMap* values = nullptr);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  ValueMap* values() const { return values_; }
  std::string key_path(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

  bool has(const std::string& key) const;
  /// A nested mapping (recording into the same ValueMap); an absent key gives an empty mapping
  /// (all defaults).
  YamlMap map(const std::string& key);
  /// The raw node of a key (absent: a null node). Records nothing: the caller records the
  /// effective value (record()).
  YAML::Node node(const std::string& key);
  /// Records `text` as the effective value of `key` (when this map records values).
  void record(const std::string& key, const std::string& text) const;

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
  /// A path; a relative path in the file is resolved against the directory of the YAML file
  /// (the fallback is returned as it is).
  std::string path_value(const std::string& key, const std::string& fallback);
  /// A vector of `size` finite numbers: a scalar (broadcast) or a list.
  Eigen::VectorXd vector(const std::string& key, Eigen::Index size,
                         const Eigen::VectorXd& fallback);
  /// A size x size matrix: a scalar s (s·I), a list (diagonal) or a list of rows.
  Eigen::MatrixXd matrix(const std::string& key, Eigen::Index size,
                         const Eigen::MatrixXd& fallback);

  /// A finite number, for an element `n` of the raw node of `key` (errors name `key`).
  double number_of(const YAML::Node& n, const std::string& key) const;
  /// An integer (decimal, 0x hex or 0o octal), for an element of the raw node of `key`.
  long integer_of(const YAML::Node& n, const std::string& key) const;

  /// The node itself (to keep its text, e.g. for comparing sections on reload).
  const YAML::Node& raw() const { return node_; }

  /// Refuses every key of this mapping that was never read.
  void finish() const;

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
  ValueMap* values_ = nullptr;
  std::vector<std::string> read_;
};

/// Reads a scalar as a finite decimal number. Returns the reason it is not one (empty on
/// success): "expected a number, got 'x'", "the value must be finite" (.inf, .nan), "'1e400' is
/// beyond the range of a double", "'1e-400' is below the smallest double (4.9e-324)".
/// Subnormal values (1e-310) are numbers and are returned as they are.
std::string parse_yaml_number(const YAML::Node& n, double& value);

/// Reads a scalar as an integer: [+-] decimal (no leading zero), 0x hex or 0o octal. Returns
/// the reason it is not one (empty on success); "010" is refused as ambiguous (octal in YAML
/// 1.1, and in yaml-cpp's own conversion).
std::string parse_yaml_integer(const YAML::Node& n, long& value);

}  // namespace ctracc::config::detail
