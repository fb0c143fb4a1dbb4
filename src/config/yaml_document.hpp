#pragma once
// A configuration file from disk to a checked yaml-cpp tree (docs/CONFIG.md, "Limits"). Private
// to the config module.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

namespace ctracc::config::detail {

/// Parses a file into its root mapping. Before yaml-cpp sees it: the file must be a regular,
/// readable file of at most kMaxConfigFileBytes, UTF-8 without NUL bytes, nested at most
/// kMaxNestingDepth levels (an iterative scan). After parsing: duplicate keys and keys that are
/// lists or mappings are refused at every level, and the tree (aliases included) must stay
/// within kMaxNestingDepth levels and kMaxDocumentNodes nodes. Every refusal is a ConfigError
/// naming the file and the line or key path.
YAML::Node load_yaml_file(const std::string& file);

/// Nodes visited in the tree check at most (aliases count each time they are used, so a
/// "billion laughs" document is refused instead of walked).
inline constexpr std::size_t kMaxDocumentNodes = std::size_t{1} << 20;

/// The whole content of a regular file of at most `max_bytes`; on failure returns false and
/// sets `error` ("no such file", "is a directory", "cannot read: Permission denied", "is
/// 2000000 bytes, more than ...").
bool read_regular_file(const std::string& path, std::size_t max_bytes, std::string& content,
                       std::string& error);

}  // namespace ctracc::config::detail
