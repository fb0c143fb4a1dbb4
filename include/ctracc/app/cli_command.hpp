#pragma once
// The command word of a program with subcommands (ctraccctl, ctracc). CLI11 answers an unknown
// word, or none, with "A subcommand is required"; these say which word was not understood and
// what the commands are.

#include <CLI/CLI.hpp>
#include <map>
#include <string>

namespace ctracc::app {

/// After the subcommands are added, before parse(): at most one command, and what the top level
/// cannot place is kept (remaining()) for command_problem() to name. The subcommands were made
/// before this, so they still refuse what they do not know.
inline void expect_one_command(CLI::App& app) {
  app.require_subcommand(0, 1);
  app.allow_extras();
}

/// After parse(): empty when one command was given and nothing was left over; else the error
/// ("ctraccctl: unknown command 'bogus'; the commands: status, enable, ... (ctraccctl --help)").
inline std::string command_problem(CLI::App& app, const std::string& program) {
  std::string commands;
  for (const CLI::App* sub : app.get_subcommands({})) {
    commands += (commands.empty() ? "" : ", ") + sub->get_name();
  }
  const std::string list = "; the commands: " + commands + " (" + program + " --help)";
  const std::vector<std::string> rest = app.remaining();
  if (!rest.empty()) {
    const std::string& word = rest.front();
    if (!word.empty() && word[0] == '-') {
      return program + ": unknown option '" + word + "' (" + program + " --help)";
    }
    return program + ": unknown command '" + word + "'" + list;
  }
  if (app.get_subcommands().empty()) return program + ": a command is required" + list;
  return {};
}

/// Placeholders in --help that say what is wanted (FILE, SECONDS, Q1,Q2,...) rather than CLI11's
/// TEXT and FLOAT: every option of `app` and of its subcommands whose name (--config, or a
/// positional's name) is in `names` gets that type name. A positional named for what it is
/// (FILE, NODE) is given "" (just its name).
inline void name_placeholders(CLI::App& app, const std::map<std::string, std::string>& names) {
  for (CLI::Option* o : app.get_options()) {
    const auto it = names.find(o->get_name());
    if (it != names.end()) o->type_name(it->second);
  }
  for (CLI::App* sub : app.get_subcommands({})) name_placeholders(*sub, names);
}

}  // namespace ctracc::app
