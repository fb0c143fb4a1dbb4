#include "ctracc/app/vector_parsing.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace ctracc::app {

std::vector<double> parse_vector(const std::string& text, const std::string& option,
                                 std::size_t expected_size) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t first = item.find_first_not_of(" \t");
    const std::size_t last = item.find_last_not_of(" \t");
    if (first == std::string::npos) {
      throw UsageError(
          fmt::format("{}: empty element {} in \"{}\"", option, values.size() + 1, text));
    }
    const std::string token = item.substr(first, last - first + 1);
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || (errno != ERANGE && !std::isfinite(value))) {
      throw UsageError(fmt::format("{}: \"{}\" is not a finite number", option, token));
    }
    // strtod reports ERANGE for overflow (±HUGE_VAL), for underflow to 0, and (glibc) for a
    // subnormal result, which is the nearest double and is kept.
    if (errno == ERANGE && std::isinf(value)) {
      throw UsageError(
          fmt::format("{}: \"{}\" is beyond the range of a double (1.8e308)", option, token));
    }
    if (errno == ERANGE && value == 0.0) {
      throw UsageError(fmt::format(
          "{}: \"{}\" is below the smallest double (4.9e-324); write 0 for 0", option, token));
    }
    values.push_back(value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (expected_size != 0 && values.size() != expected_size) {
    throw UsageError(fmt::format("{}: expected {} values (one per joint), got {}", option,
                                 expected_size, values.size()));
  }
  return values;
}

}  // namespace ctracc::app
