#pragma once
// Strict reading of the numbers in URDF attributes (private to the model module). urdfdom reads
// them with a lexical cast that leaves 0 behind on "abc", "nan" or "1e999" and gives no error;
// these functions accept a number only if the whole attribute is one.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace ctracc::model::detail {

/// Reads `text` as one finite decimal number: an optional sign, digits with an optional
/// fraction and exponent (std::from_chars, general format), nothing else (no white space).
/// Returns the empty string and sets `value` on success; otherwise the reason, e.g.
/// "'abc' is not a finite number". Refused: empty text, trailing characters ("5.464xyz"),
/// nan, inf, hexadecimal, and values outside the range of double ("1e999", "1e-999").
std::string parse_finite_number(std::string_view text, double& value);

/// Reads exactly values.size() finite numbers separated by spaces (URDF's xyz="0 0 1"; any
/// number of spaces around and between them; urdfdom refuses tabs and line breaks there). Returns
/// the empty string on success, otherwise the reason, e.g.
/// "'0 0' has 2 numbers, 3 expected" or "'1 nan 0': 'nan' is not a finite number".
std::string parse_finite_numbers(std::string_view text, std::span<double> values);

/// `text` for a message: shortened to about 40 characters ("..." after them, never inside a
/// UTF-8 sequence) and with tabs and line breaks shown as \t, \n and \r (an attribute may be
/// megabytes long or span lines).
std::string shortened_for_message(std::string_view text);

/// shortened_for_message(text) in single quotes: 'abc'.
std::string quoted_for_message(std::string_view text);

}  // namespace ctracc::model::detail
