#include "strict_number.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <system_error>

namespace ctracc::model::detail {
namespace {

// urdfdom splits xyz="..." at spaces only (a tab or line break inside makes it fail), so the
// numbers of a triple are separated by spaces here too.
bool is_separator(char c) {
  return c == ' ';
}

// One token without surrounding white space; the reason is about the token only.
std::string parse_token(std::string_view token, double& value) {
  if (token.empty()) return "'' is not a number";
  std::string_view digits = token;
  // std::from_chars takes a leading '-' but not '+', which strtod and urdfdom's cast accept.
  if (digits.front() == '+') {
    digits.remove_prefix(1);
    if (digits.empty() || digits.front() == '-' || digits.front() == '+') {
      return fmt::format("{} is not a finite number", quoted_for_message(token));
    }
  }
  double parsed = 0.0;
  const char* const end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, parsed, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    return fmt::format("{} is outside the range of a double", quoted_for_message(token));
  }
  if (ec != std::errc{} || ptr != end || !std::isfinite(parsed)) {
    return fmt::format("{} is not a finite number", quoted_for_message(token));
  }
  value = parsed;
  return {};
}

}  // namespace

std::string parse_finite_number(std::string_view text, double& value) {
  // No white space around a single number: urdfdom's own cast reads "2.5 " as 0.
  return parse_token(text, value);
}

std::string parse_finite_numbers(std::string_view text, std::span<double> values) {
  std::size_t count = 0;
  std::string_view rest = text;
  for (;;) {
    while (!rest.empty() && is_separator(rest.front())) rest.remove_prefix(1);
    if (rest.empty()) break;
    std::size_t length = 0;
    while (length < rest.size() && !is_separator(rest[length])) ++length;
    const std::string_view token = rest.substr(0, length);
    rest.remove_prefix(length);
    if (count < values.size()) {
      double value = 0.0;
      const std::string reason = parse_token(token, value);
      if (!reason.empty()) return fmt::format("{}: {}", quoted_for_message(text), reason);
      values[count] = value;
    }
    ++count;  // counting on past the expected number only for the message
  }
  if (count != values.size()) {
    return fmt::format("{} has {} number{}, {} expected", quoted_for_message(text), count,
                       count == 1 ? "" : "s", values.size());
  }
  return {};
}

std::string quoted_for_message(std::string_view text) {
  return "'" + shortened_for_message(text) + "'";
}

std::string shortened_for_message(std::string_view text) {
  constexpr std::size_t kShown = 40;
  std::string out;
  std::size_t shown = 0;
  for (char c : text) {
    // Cut only before the first byte of a UTF-8 sequence, never inside one.
    const bool continuation = (static_cast<unsigned char>(c) & 0xC0U) == 0x80U;
    if (shown >= kShown && !continuation) {
      out += "...";
      break;
    }
    switch (c) {
      case '\t':
        out += "\\t";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        out += c;
    }
    ++shown;
  }
  return out;
}

}  // namespace ctracc::model::detail
