// ctraccctl: talks to a running ctraccd over its control socket (docs/OPERATIONS.md). The
// command line is parsed here; everything else is run_ctl_command() in control_client.cpp.

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "ctracc/app/control_client.hpp"
#include "ctracc/app/seconds_option.hpp"

int main(int argc, char** argv) {
  using namespace ctracc::app;
  CtlInvocation invocation;
  CLI::App app{"ctraccctl: control a running ctraccd through its control socket"};
  app.require_subcommand(1, 1);
  app.add_option("--socket", invocation.client.socket_path, "control socket of the daemon")
      ->capture_default_str();
  app.add_option("--timeout", invocation.client.timeout_s, "seconds to wait for a reply")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](const std::string& t) { return seconds_option_problem(t, SecondsRange::kPositive); },
          "SECONDS"));

  const struct {
    const char* name;
    const char* help;
  } commands[] = {
      {"status", "state, fault, timing statistics, rho per joint, log and bus counters"},
      {"enable", "approach the trajectory's start and track it"},
      {"disable", "stop tracking: hold still"},
      {"estop", "emergency stop: latch a fault and apply the fault reaction"},
      {"reset", "clear a latched fault (CiA 402 drives in Fault are reset too)"},
      {"reload", "read the configuration file again and apply it (like SIGHUP)"},
      {"stats", "the statistics of status (--json: the reply object as is)"},
      {"dump", "the post-mortem records of the latched fault, as CSV"},
  };
  for (const auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    sub->add_flag("--json", invocation.json, "print the daemon's reply as one JSON object");
    if (std::string(c.name) == "dump") {
      sub->add_option("--out", invocation.out_file, "write the CSV to this file (default stdout)");
    }
    sub->callback([&invocation, sub] { invocation.command = sub->get_name(); });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, std::cout, std::cerr);
    return code == 0 ? kCtlExitOk : kCtlExitUsage;
  }
  return run_ctl_command(invocation, std::cout, std::cerr);
}
