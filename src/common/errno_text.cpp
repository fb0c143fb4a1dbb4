#include "ctracc/common/errno_text.hpp"

#include <system_error>

namespace ctracc::common {

std::string errno_text(int error_number) {
  return std::generic_category().message(error_number);
}

}  // namespace ctracc::common
