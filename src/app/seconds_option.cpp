#include "ctracc/app/seconds_option.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace ctracc::app {

std::string seconds_option_problem(const std::string& text, SecondsRange range) {
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (begin == end || ptr != end || (ec != std::errc{} && ec != std::errc::result_out_of_range))
    return "'" + text + "' is not a number of seconds";
  if (ec == std::errc::result_out_of_range || !std::isfinite(value))
    return "'" + text + "' is not a finite number of seconds";
  if (range == SecondsRange::kZeroOrMore && value < 0.0)
    return "'" + text + "' is negative (0 runs until stopped)";
  if (range == SecondsRange::kPositive && !(value > 0.0))
    return "'" + text + "' must be more than 0 s";
  return {};
}

}  // namespace ctracc::app
