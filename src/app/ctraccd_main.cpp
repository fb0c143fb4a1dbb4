// ctraccd: the real-time joint-servo controller daemon. Thin: run_daemon_process does the work.

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "ctracc/app/build_info.hpp"
#include "ctracc/app/daemon_process.hpp"
#include "ctracc/app/guarded_main.hpp"
#include "ctracc/app/seconds_option.hpp"

namespace {

int run_main(int argc, char** argv) {
  using namespace ctracc::app;
  CLI::App app{"ctraccd: real-time CTRACC joint-servo controller daemon"};
  app.set_version_flag("--version", version_text("ctraccd"), "print the version and git revision");
  DaemonOptions options;
  std::string check_path;
  double duration = 0.0;
  bool enable = false;
  std::string log_path, socket_path, state_dir;
  app.add_option("--config", options.config_path, "YAML configuration")->type_name("FILE");
  // `--check-config FILE` (the documented form) or `--check-config --config FILE`.
  CLI::Option* check_opt =
      app.add_option("--check-config", check_path,
                     "Validate the configuration (Riccati included) and exit; FILE may be given "
                     "here instead of with --config")
          ->expected(0, 1)
          ->type_name("[FILE]");
  CLI::Option* duration_opt =
      app.add_option("--duration", duration,
                     "Stop this long after tracking began (a shorter trajectory holds its end "
                     "meanwhile), s (0: run until stopped)")
          ->type_name("SECONDS")
          ->check(CLI::Validator(
              [](const std::string& t) {
                return seconds_option_problem(t, SecondsRange::kZeroOrMore);
              },
              ""));
  CLI::Option* enable_opt = app.add_flag("--enable", enable, "Approach and track at once");
  CLI::Option* log_opt =
      app.add_option("--log", log_path, "Telemetry CSV (overrides telemetry.log_path)")
          ->type_name("FILE");
  CLI::Option* socket_opt =
      app.add_option("--socket", socket_path, "Control socket (overrides control_socket.path)")
          ->type_name("PATH");
  CLI::Option* state_opt =
      app.add_option("--state-dir", state_dir, "State directory (overrides state_dir)")
          ->type_name("DIR");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadConfig;
  }
  if (!check_path.empty()) {
    if (!options.config_path.empty() && options.config_path != check_path) {
      std::cerr << "ctraccd: --check-config " << check_path << " and --config "
                << options.config_path << " name different files\n";
      return kExitBadConfig;
    }
    options.config_path = check_path;
  }
  if (options.config_path.empty()) {
    std::cerr << "ctraccd: --config FILE is required\nRun with --help for more information.\n";
    return kExitBadConfig;
  }
  if (duration_opt->count() > 0) options.duration_s = duration;
  if (enable_opt->count() > 0) options.enable_on_start = enable;
  if (log_opt->count() > 0) options.log_path = log_path;
  if (socket_opt->count() > 0) options.socket_path = socket_path;
  if (state_opt->count() > 0) options.state_dir = state_dir;
  return check_opt->count() > 0 ? check_config(options) : run_daemon_process(options);
}

}  // namespace

int main(int argc, char** argv) {
  return ctracc::app::guarded_main("ctraccd", run_main, argc, argv);
}
