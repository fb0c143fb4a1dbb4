#pragma once

#include <stdexcept>
#include <string>

namespace ctracc::config {

/// A configuration that cannot be used. The message has the form
/// "FILE: key.path: reason", or "FILE: reason" for the file itself (docs/CONFIG.md); the daemon
/// exits with status 2 on it.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& key_path, const std::string& reason);
  const std::string& file() const noexcept { return file_; }
  const std::string& key_path() const noexcept { return key_path_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_;
  std::string key_path_;
  std::string reason_;
};

}  // namespace ctracc::config
