#include "value_text.hpp"

#include <fmt/format.h>

namespace ctracc::config::detail {

std::string number_text(double value) {
  return fmt::format("{:.17g}", value);
}

std::string vector_text(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i == 0 ? "" : ", ") + number_text(v[i]);
  return s + "]";
}

std::string vector_text(const std::vector<double>& v) {
  return vector_text(
      Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
}

std::string matrix_text(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s += i == 0 ? "" : ", ";
    s += vector_text(Eigen::VectorXd(m.row(i).transpose()));
  }
  return s + "]";
}

std::string strings_text(const std::vector<std::string>& s) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.size(); ++i) out += (i == 0 ? "" : ", ") + s[i];
  return out + "]";
}

std::string fnv1a_hex(std::string_view bytes) {
  // FNV-1a, 64 bit: offset basis 14695981039346656037, prime 1099511628211.
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

}  // namespace ctracc::config::detail
