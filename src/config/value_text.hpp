#pragma once
// The canonical text of an effective configuration value (Config::values): the same value gives
// the same text however the file wrote it (100 and 1e2; a scalar gain and its diagonal matrix).
// Private to the config module.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ctracc::config::detail {

/// {:.17g}: round-trips every double ("100", "0.20000000000000001", "inf").
std::string number_text(double value);
/// [a, b, ...] of number_text.
std::string vector_text(const Eigen::VectorXd& v);
std::string vector_text(const std::vector<double>& v);
/// [[a, b], [c, d]] row by row.
std::string matrix_text(const Eigen::MatrixXd& m);
/// [a, b] verbatim.
std::string strings_text(const std::vector<std::string>& s);

/// 64-bit FNV-1a of `bytes`, as 16 lower-case hex digits.
std::string fnv1a_hex(std::string_view bytes);

}  // namespace ctracc::config::detail
