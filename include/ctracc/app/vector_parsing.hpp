#pragma once
// Parsing of numeric vectors given on command lines ("0.1,-0.2,3e-1").

#include <stdexcept>
#include <string>
#include <vector>

namespace ctracc::app {

/// Thrown for a malformed command-line value (a vector of the wrong size, a duration out of
/// range); the message names the option.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses comma-separated finite numbers (whitespace allowed around them). `option` names the
/// command-line option in error messages. If `expected_size` is non-zero, the count must match.
/// A subnormal number (1e-310) is a finite number and is taken as it is; refused are nan, inf,
/// values beyond the range of a double (1e400) and those below its smallest (1e-400, which
/// would be read as 0).
std::vector<double> parse_vector(const std::string& text, const std::string& option,
                                 std::size_t expected_size = 0);

}  // namespace ctracc::app
