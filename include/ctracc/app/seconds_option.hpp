#pragma once
// A command-line option that is a number of seconds (ctraccd --duration, ctraccctl --timeout).
// CLI11's own conversion takes "nan", "inf", "-1" and "1e400": each of them once meant "run
// forever" or "no daemon". The whole text must be one finite number.

#include <string>

namespace ctracc::app {

enum class SecondsRange {
  kZeroOrMore,  ///< 0 allowed (ctraccd --duration: 0 runs until stopped)
  kPositive,    ///< more than 0 (ctraccctl --timeout)
};

/// What is wrong with `text` as a number of seconds in `range` ("'nan' is not a finite number of
/// seconds"), or an empty string when it is fine. For a CLI11 validator.
std::string seconds_option_problem(const std::string& text, SecondsRange range);

}  // namespace ctracc::app
