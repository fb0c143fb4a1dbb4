#include "yaml_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <utility>

#include "value_text.hpp"

namespace ctracc::config::detail {
namespace {

std::string line_of(const YAML::Node& n) {
  const YAML::Mark mark = n.Mark();
  return mark.line >= 0 ? fmt::format(" (line {})", mark.line + 1) : std::string();
}

// A scalar for a message: quoted, at most 40 characters.
std::string quoted(const std::string& s) {
  return "'" + (s.size() > 40 ? s.substr(0, 37) + "..." : s) + "'";
}

std::string got(const YAML::Node& n) {
  return n.IsScalar() ? quoted(n.Scalar()) : std::string("a list or mapping");
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// YAML 1.2 core schema float: [-+]? ( \. [0-9]+ | [0-9]+ ( \. [0-9]* )? ) ( [eE] [-+]? [0-9]+ )?
bool decimal_syntax(const std::string& s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < s.size() && is_digit(s[i])) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && is_digit(s[i])) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exponent = 0;
    while (i < s.size() && is_digit(s[i])) ++i, ++exponent;
    if (exponent == 0) return false;
  }
  return i == s.size();
}

bool yaml_special_float(const std::string& s) {
  std::string t = s;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.erase(0, 1);
  for (const char* name : {".inf", ".Inf", ".INF", ".nan", ".NaN", ".NAN"}) {
    if (t == name) return true;
  }
  return false;
}

}  // namespace

std::string parse_yaml_number(const YAML::Node& n, double& value) {
  if (!n.IsScalar()) return "expected a number, got " + got(n);
  const std::string& s = n.Scalar();
  if (yaml_special_float(s)) return "the value must be finite";
  if (!decimal_syntax(s)) return "expected a number, got " + quoted(s);
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (errno == ERANGE) {
    if (std::isinf(v)) return quoted(s) + " is beyond the range of a double (1.8e308)";
    // Underflow: a subnormal result is still the nearest double (accepted); one that became 0
    // from a non-zero text is not what was written.
    if (v == 0.0) return quoted(s) + " is below the smallest double (4.9e-324); write 0 for 0";
  }
  value = v;
  return {};
}

std::string parse_yaml_integer(const YAML::Node& n, long& value) {
  if (!n.IsScalar()) return "expected an integer, got " + got(n);
  const std::string& s = n.Scalar();
  std::size_t i = 0;
  const bool negative = !s.empty() && s[0] == '-';
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) i = 1;
  int base = 10;
  if (s.compare(i, 2, "0x") == 0 || s.compare(i, 2, "0X") == 0) {
    base = 16;
    i += 2;
  } else if (s.compare(i, 2, "0o") == 0) {
    base = 8;
    i += 2;
  } else if (s.size() > i + 1 && s[i] == '0' && is_digit(s[i + 1])) {
    return fmt::format(
        "{}: a leading zero is ambiguous (octal in YAML 1.1); write the decimal "
        "number without it, or 0o... for octal",
        quoted(s));
  }
  if (i == s.size()) return "expected an integer, got " + quoted(s);
  unsigned long long magnitude = 0;
  const auto [ptr, ec] = std::from_chars(s.data() + i, s.data() + s.size(), magnitude, base);
  if (ptr != s.data() + s.size() || (ec != std::errc{} && ec != std::errc::result_out_of_range))
    return "expected an integer, got " + quoted(s);
  constexpr unsigned long long kMax =
      static_cast<unsigned long long>(std::numeric_limits<long>::max());
  if (ec == std::errc::result_out_of_range || magnitude > kMax + (negative ? 1 : 0))
    return quoted(s) + " is beyond the range of a 64-bit integer";
  value = negative ? static_cast<long>(0ull - magnitude) : static_cast<long>(magnitude);
  return {};
}

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string path, ValueMap* values)
    : node_(node), file_(std::move(file)), path_(std::move(path)), values_(values) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError(file_, path_, "expected a mapping of keys" + line_of(node_));
  }
}

std::string YamlMap::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlMap::fail(const std::string& key, const std::string& reason) const {
  const YAML::Node n = has(key) ? node_[key] : YAML::Node();
  throw ConfigError(file_, key_path(key), reason + (has(key) ? line_of(n) : std::string()));
}

bool YamlMap::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

void YamlMap::record(const std::string& key, const std::string& text) const {
  if (values_ != nullptr) (*values_)[key_path(key)] = text;
}

YamlMap YamlMap::map(const std::string& key) {
  read_.push_back(key);
  return YamlMap(has(key) ? node_[key] : YAML::Node(), file_, key_path(key), values_);
}

YAML::Node YamlMap::node(const std::string& key) {
  read_.push_back(key);
  return has(key) ? node_[key] : YAML::Node();
}

double YamlMap::number_of(const YAML::Node& n, const std::string& key) const {
  double value = 0.0;
  const std::string reason = parse_yaml_number(n, value);
  if (!reason.empty()) fail(key, reason);
  return value;
}

long YamlMap::integer_of(const YAML::Node& n, const std::string& key) const {
  long value = 0;
  const std::string reason = parse_yaml_integer(n, value);
  if (!reason.empty()) fail(key, reason);
  return value;
}

double YamlMap::number(const std::string& key, double fallback) {
  read_.push_back(key);
  const double value = has(key) ? number_of(node_[key], key) : fallback;
  record(key, number_text(value));
  return value;
}

double YamlMap::number(const std::string& key) {
  if (!has(key)) fail(key, "required key is missing");
  return number(key, 0.0);
}

double YamlMap::number_in(const std::string& key, double fallback, double lo, double hi,
                          bool lo_open) {
  const double value = number(key, fallback);
  if (value < lo || value > hi || (lo_open && value == lo)) {
    fail(key,
         fmt::format("{:g} is out of range {}{:g}, {:g}]", value, lo_open ? "(" : "[", lo, hi));
  }
  return value;
}

long YamlMap::integer_in(const std::string& key, long fallback, long lo, long hi) {
  read_.push_back(key);
  const long value = has(key) ? integer_of(node_[key], key) : fallback;
  if (value < lo || value > hi)
    fail(key, fmt::format("{} is out of range [{}, {}]", value, lo, hi));
  record(key, fmt::format("{}", value));
  return value;
}

bool YamlMap::boolean(const std::string& key, bool fallback) {
  read_.push_back(key);
  bool value = fallback;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, value))
      fail(key, "expected true or false, got " + got(n));
  }
  record(key, value ? "true" : "false");
  return value;
}

std::string YamlMap::string(const std::string& key, const std::string& fallback) {
  read_.push_back(key);
  std::string value = fallback;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (!n.IsScalar()) fail(key, "expected a string");
    value = n.Scalar();
    // A "\0" escape would cut a path or name short where the C library sees it.
    if (value.find('\0') != std::string::npos) fail(key, "contains a NUL character");
  }
  record(key, value);
  return value;
}

std::string YamlMap::string(const std::string& key) {
  if (!has(key)) fail(key, "required key is missing");
  return string(key, "");
}

std::string YamlMap::choice(const std::string& key, const std::string& fallback,
                            std::initializer_list<const char*> choices) {
  std::string value = string(key, fallback);
  for (const char* c : choices) {
    if (value == c) return value;
  }
  std::string list;
  for (const char* c : choices) list += (list.empty() ? "" : ", ") + std::string(c);
  // std::as_const: for a non-const string, argument-dependent lookup would pick std::quoted.
  fail(key, fmt::format("{} is not one of: {}", quoted(std::as_const(value)), list));
}

std::vector<std::string> YamlMap::strings(const std::string& key) {
  read_.push_back(key);
  std::vector<std::string> out;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (!n.IsSequence()) fail(key, "expected a list of strings");
    for (const auto& item : n) {
      if (!item.IsScalar()) fail(key, "expected a list of strings");
      if (item.Scalar().find('\0') != std::string::npos) fail(key, "contains a NUL character");
      out.push_back(item.Scalar());
    }
  }
  record(key, strings_text(out));
  return out;
}

std::string YamlMap::path_value(const std::string& key, const std::string& fallback) {
  const bool given = has(key);
  std::string value = string(key, fallback);
  // The fallback is taken as it is (hal.sim.urdf's is robot.urdf, already resolved).
  if (given && !value.empty() && !std::filesystem::path(value).is_absolute()) {
    value = (std::filesystem::path(file_).parent_path() / value).lexically_normal().string();
  }
  record(key, value);
  return value;
}

Eigen::VectorXd YamlMap::vector(const std::string& key, Eigen::Index size,
                                const Eigen::VectorXd& fallback) {
  read_.push_back(key);
  Eigen::VectorXd v = fallback;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (n.IsScalar()) {
      v = Eigen::VectorXd::Constant(size, number_of(n, key));
    } else {
      if (!n.IsSequence()) fail(key, "expected a number or a list of numbers");
      if (static_cast<Eigen::Index>(n.size()) != size) {
        fail(key, fmt::format("expected {} values (one per joint), got {}", size, n.size()));
      }
      v.resize(size);
      for (Eigen::Index i = 0; i < size; ++i) v[i] = number_of(n[static_cast<std::size_t>(i)], key);
    }
  }
  record(key, vector_text(v));
  return v;
}

Eigen::MatrixXd YamlMap::matrix(const std::string& key, Eigen::Index size,
                                const Eigen::MatrixXd& fallback) {
  read_.push_back(key);
  Eigen::MatrixXd m = fallback;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (n.IsScalar()) {
      m = number_of(n, key) * Eigen::MatrixXd::Identity(size, size);
    } else {
      if (!n.IsSequence()) fail(key, "expected a number, a list (the diagonal) or a list of rows");
      const bool rows = n.size() > 0 && n[0].IsSequence();
      if (static_cast<Eigen::Index>(n.size()) != size) {
        fail(key, fmt::format("expected a {0}x{0} matrix: {0} {1}, got {2}", size,
                              rows ? "rows" : "diagonal entries", n.size()));
      }
      m = Eigen::MatrixXd::Zero(size, size);
      for (Eigen::Index i = 0; i < size; ++i) {
        const YAML::Node row = n[static_cast<std::size_t>(i)];
        if (!rows) {
          m(i, i) = number_of(row, key);
          continue;
        }
        if (!row.IsSequence() || static_cast<Eigen::Index>(row.size()) != size) {
          fail(key, fmt::format("row {} must have {} numbers", i + 1, size));
        }
        for (Eigen::Index j = 0; j < size; ++j)
          m(i, j) = number_of(row[static_cast<std::size_t>(j)], key);
      }
    }
  }
  record(key, matrix_text(m));
  return m;
}

void YamlMap::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& item : node_) {
    const std::string key = item.first.Scalar();
    if (std::find(read_.begin(), read_.end(), key) == read_.end()) {
      throw ConfigError(file_, key_path(key), "unknown key" + line_of(item.first));
    }
  }
}

}  // namespace ctracc::config::detail
