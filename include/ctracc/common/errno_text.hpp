#pragma once
// The text of an errno value for an error message ("No such file or directory"). Not real-time
// (it builds a std::string).

#include <string>

namespace ctracc::common {

/// The C library's description of `error_number` (std::generic_category's message: the text
/// strerror gives, but safe to call from several threads at once).
std::string errno_text(int error_number);

}  // namespace ctracc::common
