#include "ctracc/config/config_error.hpp"

namespace ctracc::config {

ConfigError::ConfigError(const std::string& file, const std::string& key_path,
                         const std::string& reason)
    : std::runtime_error(file + ": " + (key_path.empty() ? reason : key_path + ": " + reason)),
      file_(file),
      key_path_(key_path),
      reason_(reason) {}

}  // namespace ctracc::config
