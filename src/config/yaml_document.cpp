#include "yaml_document.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <system_error>
#include <vector>

#include "ctracc/config/config_error.hpp"
#include "yaml_text_limits.hpp"

namespace ctracc::config::detail {
namespace {

int line_number(const YAML::Node& n) {
  return n.Mark().line + 1;
}

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

// UTF-8 only: yaml-cpp would take a UTF-16/32 byte-order mark (or NUL bytes) as another
// encoding, and a NUL byte cuts strings short where the C library sees them.
void check_encoding(const std::string& text, const std::string& file) {
  const auto bom = [&](const char* b, std::size_t n) {
    return text.size() >= n && std::memcmp(text.data(), b, n) == 0;
  };
  if (bom("\xFE\xFF", 2) || bom("\xFF\xFE", 2))
    throw ConfigError(file, "", "is UTF-16 or UTF-32 text; a configuration file is UTF-8");
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(nul), '\n');
    throw ConfigError(file, fmt::format("line {}", line),
                      "contains a NUL byte (a configuration file is UTF-8 text)");
  }
}

// Duplicate and non-scalar keys at every level, and the depth and size of the tree as yaml-cpp
// built it (aliases share nodes: `&a [*a]` is a cycle, and a chain of aliases can multiply the
// nodes). Iterative, depth first, in document order.
void check_tree(const YAML::Node& root, const std::string& file) {
  struct Item {
    YAML::Node node;
    std::string path;
    int depth;
  };
  std::vector<Item> stack;
  stack.push_back({root, "", 1});
  std::size_t visited = 0;
  std::vector<Item> children;
  while (!stack.empty()) {
    Item item = std::move(stack.back());
    stack.pop_back();
    visited += 1 + item.node.size();  // the collection and its entries
    if (visited > kMaxDocumentNodes) {
      throw ConfigError(file, "",
                        fmt::format("the document has more than {} nodes (counting each use of "
                                    "an alias)",
                                    kMaxDocumentNodes));
    }
    if (item.depth > kMaxNestingDepth) {
      throw ConfigError(
          file, fmt::format("line {}", line_number(item.node)),
          fmt::format("nested deeper than {} levels (through aliases)", kMaxNestingDepth));
    }
    children.clear();
    if (item.node.IsMap()) {
      std::map<std::string, int> seen;  // key -> line
      for (const auto& kv : item.node) {
        if (!kv.first.IsScalar()) {
          throw ConfigError(file, item.path.empty() ? "" : item.path,
                            fmt::format("a key must be a name, not a list or mapping (line {})",
                                        line_number(kv.first)));
        }
        const std::string path = join(item.path, kv.first.Scalar());
        const int line = line_number(kv.first);
        const auto [at, inserted] = seen.emplace(kv.first.Scalar(), line);
        if (!inserted) {
          throw ConfigError(file, path,
                            fmt::format("duplicate key (lines {} and {})", at->second, line));
        }
        if (kv.second.IsMap() || kv.second.IsSequence())
          children.push_back({kv.second, path, item.depth + 1});
      }
    } else if (item.node.IsSequence()) {
      std::size_t i = 0;
      for (const auto& child : item.node) {
        if (child.IsMap() || child.IsSequence())
          children.push_back({child, item.path + "[" + std::to_string(i) + "]", item.depth + 1});
        ++i;
      }
    }
    for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back(*it);
  }
}

}  // namespace

bool read_regular_file(const std::string& path, std::size_t max_bytes, std::string& content,
                       std::string& error) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec) {
    error = ec == std::errc::no_such_file_or_directory ? std::string("no such file")
                                                       : "cannot read: " + ec.message();
    return false;
  }
  if (fs::is_directory(status)) {
    error = "is a directory, not a file";
    return false;
  }
  if (!fs::is_regular_file(status)) {
    error = "is not a regular file";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot read: " + std::string(std::strerror(errno));
    return false;
  }
  // In pieces, up to one byte more than allowed (whatever the file's size said when stat-ed).
  // Straight into the string (the loader also runs on threads with small stacks).
  constexpr std::size_t kPiece = std::size_t{64} * 1024;
  content.clear();
  while (content.size() <= max_bytes) {
    const std::size_t at = content.size();
    content.resize(at + kPiece);
    in.read(content.data() + at, static_cast<std::streamsize>(kPiece));
    content.resize(at + static_cast<std::size_t>(in.gcount()));
    if (!in) break;
  }
  if (in.bad()) {
    error = "cannot read: " + std::string(std::strerror(errno));
    return false;
  }
  if (content.size() > max_bytes) {
    error = fmt::format("is larger than {} bytes (the limit for this file)", max_bytes);
    return false;
  }
  return true;
}

YAML::Node load_yaml_file(const std::string& file) {
  std::string text;
  std::string error;
  if (!read_regular_file(file, kMaxConfigFileBytes, text, error)) {
    if (error.rfind("is larger", 0) == 0) {
      error = fmt::format("is larger than {} bytes (1 MiB), the limit of a configuration file",
                          kMaxConfigFileBytes);
    }
    throw ConfigError(file, "", error);
  }
  check_encoding(text, file);
  check_nesting_depth(text, file);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file, "",
                      fmt::format("YAML syntax error at line {}, column {}: {}", e.mark.line + 1,
                                  e.mark.column + 1, e.msg));
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, "", fmt::format("YAML error: {}", e.msg));
  }
  if (!root.IsDefined() || root.IsNull()) return YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(file, "", "the document must be a mapping of sections");
  check_tree(root, file);
  return root;
}

}  // namespace ctracc::config::detail
