#pragma once
// The assignments of a systemd unit (or systemd-networkd) file, for tests that check what a
// shipped file says; and the copy of a unit that systemd-analyze can verify here, with the
// exposure score its `security` verb gives it.

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "../app/run_command.hpp"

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

/// A copy of `unit_text` as `dir`/`name` whose `ExecStart=<program> ` runs `binary` instead
/// (systemd-analyze verify refuses a unit whose program does not exist); its path, or "" when
/// the text has no such setting at the start of a line (a comment that names it does not count).
inline std::string unit_copy_running(std::string unit_text, const std::string& program,
                                     const std::string& binary, const std::string& dir,
                                     const std::string& name) {
  const std::string from = "\nExecStart=" + program + " ";
  const auto at = unit_text.find(from);
  if (at == std::string::npos) return "";
  unit_text.replace(at, from.size(), "\nExecStart=" + binary + " ");
  const std::string path = dir + "/" + name;  // verify takes the unit's name from the file's
  std::ofstream(path) << unit_text;
  return path;
}

/// The "Overall exposure level" of `systemd-analyze security --offline=true` for the unit file
/// at `path` (0 = locked down, 10 = unprotected), or -1; `output` receives what it printed.
inline double unit_exposure(const std::string& path, std::string* output) {
  const CommandResult r =
      run_command("systemd-analyze security --offline=true --no-pager " + path + " 2>&1");
  *output = r.out + r.err;
  const std::string name = path.substr(path.rfind('/') + 1);
  const std::string marker = "Overall exposure level for " + name + ": ";
  const auto at = output->find(marker);
  return at == std::string::npos ? -1.0 : std::stod(output->substr(at + marker.size()));
}

}  // namespace ctracc::test
