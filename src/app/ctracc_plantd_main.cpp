// ctracc-plantd: plays the servo drives of a configuration's hal.socketcan on CAN interfaces,
// with the true plant of its hal.sim behind them. Thin: run_plantd_process does the work.

#include <CLI/CLI.hpp>
#include <iostream>

#include "ctracc/app/build_info.hpp"
#include "ctracc/app/guarded_main.hpp"
#include "ctracc/app/plantd_process.hpp"

namespace {

int run_main(int argc, char** argv) {
  using namespace ctracc::app;
  CLI::App app{
      "ctracc-plantd: emulates the CiA 402 / MIT drives of hal.socketcan on CAN interfaces, "
      "with the simulated plant of hal.sim behind them (docs/CONFIG.md, hal.plantd)"};
  app.set_version_flag("--version", version_text("ctracc-plantd"),
                       "print the version and git revision");
  PlantdOptions options;
  double duration = 0.0;
  app.add_option("--config", options.config_path, "YAML configuration (the daemon's)")
      ->required()
      ->type_name("FILE");
  app.add_option("--interface", options.interfaces,
                 "CAN interface replacing the configuration's, in order (repeat for each)")
      ->type_name("NAME");
  CLI::Option* duration_opt =
      app.add_option("--duration", duration, "exit after this long, s")->type_name("SECONDS");
  app.add_option("--fifo-priority", options.fifo_priority, "SCHED_FIFO priority (0: normal)")
      ->check(CLI::Range(0, 99));
  // Fault injection (times in s from the first cyclic exchange; joints from 1; mode-stuck,
  // sdo-abort and device-type act from power-on).
  const struct {
    const char* name;
    const char* placeholder;  // what --help shows instead of CLI11's TEXT
    const char* help;
  } faults[] = {
      {"drop-replies", "FRACTION[@T]", "drop this fraction of the cyclic replies from T on"},
      {"delay-replies", "DELAY_S[@T]", "send every cyclic reply DELAY_S late from T on"},
      {"silence", "JOINT[@T|@power-on]",
       "the joint's drive transmits nothing from T on (from power-on: not even its boot-up "
       "message)"},
      {"mute-heartbeat", "JOINT[@T][+FOR_S]",
       "the joint's CiA 402 drive produces no heartbeat from T on, for FOR_S (default for ever)"},
      {"mode-stuck", "JOINT", "the joint's CiA 402 drive never switches modes (6061h stays 0)"},
      {"sdo-abort", "JOINT:INDEX[:CODE]",
       "the joint's CiA 402 drive aborts every SDO download to INDEX with CODE (default "
       "08000000h)"},
      {"device-type", "JOINT[:VALUE]",
       "the joint's CiA 402 drive reports VALUE as its device type 1000h (default 00000191h)"},
      {"drive-fault", "JOINT[:CODE][@T]",
       "the joint's drive faults at T (EMCY CODE, default 2310h)"},
      {"stop-after", "T", "no drive transmits anything from T on"},
      {"seed", "N", "seed of the drop decisions"},
  };
  for (const auto& f : faults) {
    const std::string name = f.name;
    app.add_option_function<std::string>(
           "--" + name,
           [&options, name](const std::string& value) { options.faults.emplace_back(name, value); },
           f.help)
        ->type_name(f.placeholder);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kPlantdExitBadConfig;
  }
  if (duration_opt->count() > 0) options.duration_s = duration;
  return run_plantd_process(options);
}

}  // namespace

int main(int argc, char** argv) {
  return ctracc::app::guarded_main("ctracc-plantd", run_main, argc, argv);
}
