#pragma once
// The assignments of a systemd unit (or systemd-networkd) file, for tests that check what a
// shipped file says.

#include <map>
#include <sstream>
#include <string>

namespace ctracc::test {

/// "Section.Key" -> its values in order, joined by '|' (a key may be assigned several times);
/// comments and blank lines skipped.
inline std::map<std::string, std::string> unit_file_settings(const std::string& text) {
  std::map<std::string, std::string> settings;
  std::istringstream in(text);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string& values = settings[section + "." + line.substr(0, eq)];
    values += (values.empty() ? "" : "|") + line.substr(eq + 1);
  }
  return settings;
}

}  // namespace ctracc::test
