// `ctracc`: the offline tools (model, riccati, sim, compare, report). Thin: every subcommand is a
// run_*_command function in the app library, reachable by tests.

#include <CLI/CLI.hpp>
#include <iostream>

#include "ctracc/app/analysis_commands.hpp"
#include "ctracc/app/build_info.hpp"
#include "ctracc/app/cli_command.hpp"
#include "ctracc/app/guarded_main.hpp"
#include "ctracc/app/model_command.hpp"

namespace {

int run_main(int argc, char** argv) {
  using namespace ctracc::app;
  CLI::App app{"ctracc: offline tools of the CTRACC joint-servo controller"};
  app.set_version_flag("--version", version_text("ctracc"), "print the version and git revision");

  ModelCommandArgs model_args;
  CLI::App* model =
      app.add_subcommand("model", "Print D(q), h, G and inverse dynamics of a URDF chain");
  model->add_option("--urdf", model_args.urdf, "URDF file")->required();
  model->add_option("--base", model_args.base_link, "Base link (default: the root)");
  model->add_option("--tip", model_args.tip_link, "Tip link (default: the single leaf)");
  model->add_option("--gravity", model_args.gravity,
                    "Gravity \"x,y,z\" in m/s^2 (default 0,0,-9.81)");
  model->add_option("--q", model_args.q, "Joint positions \"q1,...\"")->required();
  model->add_option("--dq", model_args.dq, "Joint velocities (default 0)");
  model->add_option("--ddq", model_args.ddq, "Joint accelerations (default 0)");
  model->add_flag("--json", model_args.json, "Print one JSON object");

  RiccatiCommandArgs riccati_args;
  CLI::App* riccati =
      app.add_subcommand("riccati", "Solve the Riccati-like equation (12) of a configuration");
  riccati->add_option("--config", riccati_args.config, "YAML configuration")->required();
  riccati->add_flag("--json", riccati_args.json, "Print one JSON object");

  SimCommandArgs sim_args;
  double sim_duration = 0.0;
  CLI::App* sim =
      app.add_subcommand("sim", "Run one case on the simulated plant, faster than real time");
  sim->add_option("--config", sim_args.config, "YAML configuration")->required();
  sim->add_option("--case", sim_args.control_case,
                  "ct | ct_af | ctracc (default: the configuration's controller.case)");
  CLI::Option* sim_duration_opt =
      sim->add_option("--duration", sim_duration, "Simulated time, s (default: run.duration_s)");
  sim->add_option("--out", sim_args.out_csv, "Telemetry CSV to write");
  sim->add_flag("--json", sim_args.json, "Print one JSON object with the metrics");

  CompareCommandArgs compare_args;
  double compare_duration = 0.0;
  CLI::App* compare =
      app.add_subcommand("compare", "Run the paper's three cases and print a Table-1 style table");
  compare->add_option("--config", compare_args.config, "YAML configuration")->required();
  compare->add_option("--out-dir", compare_args.out_dir, "Directory for the plots (PNG)");
  CLI::Option* compare_duration_opt =
      compare->add_option("--duration", compare_duration, "Simulated time per case, s");

  ReportCommandArgs report_args;
  double report_period = 0.0;
  CLI::App* report =
      app.add_subcommand("report", "Metrics and plots of a telemetry CSV (ctracc sim or ctraccd)");
  report->add_option("csv", report_args.csv, "Telemetry CSV")->required();
  CLI::Option* report_period_opt = report->add_option(
      "--period", report_period, "Trajectory period for eq. (24), s (default 2π)");
  report->add_option("--out-dir", report_args.out_dir, "Directory for the plots");
  report
      ->add_option("--state", report_args.state,
                   "Count the rows in this state (disabled, holding, moving, tracking, "
                   "stopping, disabling, faulted, stopped, streaming, teach), or all")
      ->capture_default_str()
      ->type_name("STATE");
  report->add_flag("--json", report_args.json, "Print one JSON object with the metrics");

  name_placeholders(app, {{"--urdf", "FILE"},
                          {"--base", "LINK"},
                          {"--tip", "LINK"},
                          {"--gravity", "X,Y,Z"},
                          {"--q", "Q1,Q2,..."},
                          {"--dq", "DQ1,DQ2,..."},
                          {"--ddq", "DDQ1,DDQ2,..."},
                          {"--config", "FILE"},
                          {"--case", "CASE"},
                          {"--duration", "SECONDS"},
                          {"--period", "SECONDS"},
                          {"--out", "FILE"},
                          {"--out-dir", "DIR"},
                          {"csv", "FILE"}});
  expect_one_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (const std::string problem = command_problem(app, "ctracc"); !problem.empty()) {
    std::cerr << problem << "\n";
    return 2;
  }
  if (model->parsed()) return run_model_command(model_args, std::cout, std::cerr);
  if (riccati->parsed()) return run_riccati_command(riccati_args, std::cout, std::cerr);
  if (sim->parsed()) {
    if (sim_duration_opt->count() > 0) sim_args.duration_s = sim_duration;
    return run_sim_command(sim_args, std::cout, std::cerr);
  }
  if (compare->parsed()) {
    if (compare_duration_opt->count() > 0) compare_args.duration_s = compare_duration;
    return run_compare_command(compare_args, std::cout, std::cerr);
  }
  if (report->parsed()) {
    if (report_period_opt->count() > 0) report_args.period_s = report_period;
    return run_report_command(report_args, std::cout, std::cerr);
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  return ctracc::app::guarded_main("ctracc", run_main, argc, argv);
}
