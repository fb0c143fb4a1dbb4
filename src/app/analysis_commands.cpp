#include "ctracc/app/analysis_commands.hpp"

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <numbers>
#include <ostream>

#include "ctracc/app/json_eigen.hpp"
#include "ctracc/app/metrics_report.hpp"
#include "ctracc/app/offline_run.hpp"
#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/control/riccati.hpp"
#include "ctracc/telemetry/csv_log_file.hpp"
#include "ctracc/telemetry/telemetry_csv_reader.hpp"

namespace ctracc::app {
namespace {

void write_csv(const telemetry::TelemetryLog& log, const std::string& path) {
  telemetry::CsvLogFile file(path, log.layout());
  for (std::size_t i = 0; i < log.size(); ++i) file.append(log.row(i));
  if (!file.close()) throw std::runtime_error(file.error_message());
}

void print_fault(std::ostream& out, const OfflineRunResult& r) {
  if (r.fault.cause == safety::FaultCause::kNone) return;
  out << fmt::format("case {}: safety fault latched: {}; the reaction ran from then on\n",
                     control::to_string(r.control_case), safety::describe(r.fault));
}

control::ControlCase parse_case(const std::string& name) {
  const auto c = control::parse_control_case(name);
  if (!c)
    throw std::invalid_argument(fmt::format("--case: '{}' is not one of ct, ct_af, ctracc", name));
  return *c;
}

}  // namespace

int run_riccati_command(const RiccatiCommandArgs& args, std::ostream& out, std::ostream& err) {
  try {
    const config::Config cfg = config::load_config_file(args.config);
    const control::CtraccOptions& c = cfg.controller;
    const control::RiccatiProblem problem{c.Kp, c.Kv, c.Q, c.R_inv, c.xi};
    control::RiccatiSolution s;
    try {
      s = control::solve_riccati(problem, c.riccati);
    } catch (const std::exception& e) {
      throw config::ConfigError(cfg.file, "controller.hinf", e.what());
    }
    if (args.json) {
      nlohmann::json doc;
      doc["P"] = json_rows(s.P);
      doc["eigenvalues"] = json_vector(s.P_eigenvalues);
      doc["residual"] = s.residual_norm;
      doc["relative_residual"] = s.relative_residual;
      out << doc.dump() << '\n';
      return 0;
    }
    const Eigen::IOFormat fmt_matrix(8, 0, "  ", "\n", "  ", "", "", "");
    out << "P (solution of (12): A'P + PA + Q + P B (1/xi I - R^-1) B'P = 0)\n"
        << s.P.format(fmt_matrix) << "\n";
    out << "eigenvalues of P: " << s.P_eigenvalues.transpose() << "\n";
    out << fmt::format(
        "residual ||A'P + PA + Q + P B (1/xi I - R^-1) B'P||_F = {:.3e} (relative {:.3e})\n",
        s.residual_norm, s.relative_residual);
    out << "closed-loop eigenvalues of A - B (R^-1 - 1/xi I) B'P: "
        << s.closed_loop_eigenvalues.transpose() << "\n";
    return 0;
  } catch (const std::exception& e) {
    err << "ctracc riccati: " << e.what() << '\n';
    return 2;
  }
}

int run_sim_command(const SimCommandArgs& args, std::ostream& out, std::ostream& err) {
  config::Config cfg;
  control::ControlCase control_case;
  // Everything a bad configuration or option can make fail is checked here (status 2) before
  // the run (status 1 for what fails during it).
  try {
    cfg = config::load_config_file(args.config);
    config::validate_controller(cfg);
    // The file's controller.case unless --case names another.
    control_case =
        args.control_case.empty() ? cfg.controller.control_case : parse_case(args.control_case);
    check_offline_run(cfg, args.duration_s);
  } catch (const std::exception& e) {
    err << "ctracc sim: " << e.what() << '\n';
    return 2;
  }
  try {
    const OfflineRunResult r = run_offline(cfg, control_case, args.duration_s);
    if (!args.out_csv.empty()) write_csv(r.log, args.out_csv);
    if (args.json) {
      out << metrics_json(control::to_string(control_case), r.metrics).dump() << '\n';
      return 0;
    }
    print_metrics_table(out, {control::to_string(control_case)}, {r.metrics});
    print_fault(out, r);
    out << fmt::format("{} ticks ({:.1f} s simulated) in {:.3f} s of wall time{}\n", r.ticks,
                       static_cast<double>(r.ticks) / cfg.loop.rate_hz, r.wall_time_s,
                       args.out_csv.empty() ? "" : "; telemetry in " + args.out_csv);
    return 0;
  } catch (const std::exception& e) {
    err << "ctracc sim: " << e.what() << '\n';
    return 1;
  }
}

int run_compare_command(const CompareCommandArgs& args, std::ostream& out, std::ostream& err) {
  config::Config cfg;
  try {
    cfg = config::load_config_file(args.config);
    config::validate_controller(cfg);
    check_offline_run(cfg, args.duration_s);
  } catch (const std::exception& e) {
    err << "ctracc compare: " << e.what() << '\n';
    return 2;
  }
  try {
    std::vector<std::string> names;
    std::vector<telemetry::TrackingMetrics> metrics;
    // The three cases are independent runs: one thread each.
    const control::ControlCase cases[] = {control::ControlCase::kComputedTorque,
                                          control::ControlCase::kAdaptiveFuzzy,
                                          control::ControlCase::kCtracc};
    const auto wall_start = std::chrono::steady_clock::now();
    std::vector<std::future<OfflineRunResult>> futures;
    for (const auto c : cases) {
      futures.push_back(std::async(
          std::launch::async, [&cfg, c, &args] { return run_offline(cfg, c, args.duration_s); }));
    }
    std::vector<OfflineRunResult> runs;
    runs.reserve(futures.size());
    for (auto& f : futures) runs.push_back(f.get());
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    for (const auto& r : runs) {
      names.emplace_back(control::to_string(r.control_case));
      metrics.push_back(r.metrics);
    }
    out << "Table 1 style: tracking errors of the three cases of Section 4 (" << cfg.file << ")\n";
    print_metrics_table(out, names, metrics, 0);
    for (const auto& r : runs) print_fault(out, r);
    out << fmt::format(
        "three runs of {:.1f} s each in {:.3f} s of wall time (in parallel, simulation only)\n",
        static_cast<double>(runs[0].ticks) / cfg.loop.rate_hz, wall);
    if (!args.out_dir.empty()) {
      for (const auto& r : runs) {
        const std::string name = control::to_string(r.control_case);
        for (const auto& f : plot_log(r.log, args.out_dir, name, "case " + name))
          out << "wrote " << f << '\n';
      }
    }
    return 0;
  } catch (const std::exception& e) {
    err << "ctracc compare: " << e.what() << '\n';
    return 1;
  }
}

int run_report_command(const ReportCommandArgs& args, std::ostream& out, std::ostream& err) {
  try {
    if (args.period_s && !(*args.period_s > 0.0))
      throw std::invalid_argument("--period: must be positive");
    telemetry::TrackingMetricsOptions options;
    options.period_s = args.period_s.value_or(2.0 * std::numbers::pi);
    // A post-mortem dump holds well under a period: its rows are then the window, and it says so.
    options.allow_short_window = true;
    if (args.state == "all") {
      options.state.reset();
    } else if (const auto state = telemetry::parse_row_state(args.state)) {
      options.state = *state;
    } else {
      throw std::invalid_argument(fmt::format("--state: '{}' is not a state ({}) nor all",
                                              args.state, telemetry::row_state_list()));
    }
    const telemetry::TelemetryLog log = telemetry::read_telemetry_csv(args.csv);
    // A cut-short last row (a crash, a full disk) is left out by the reader: say so.
    for (const std::string& w : log.warnings()) err << "ctracc report: warning: " << w << '\n';
    const telemetry::TrackingMetrics m = telemetry::compute_tracking_metrics(log, options);
    if (args.json) {
      nlohmann::json doc = metrics_json(args.csv, m);
      doc["warnings"] = log.warnings();
      out << doc.dump() << '\n';
    } else {
      out << fmt::format("{}: {} rows, t = {:.3f} to {:.3f} s; period T = {:.4f} s\n", args.csv,
                         log.size(), log.time_s(0), log.time_s(log.size() - 1), options.period_s);
      print_metrics_table(out, {"log"}, {m});
    }
    if (!args.out_dir.empty()) {
      const std::string stem = std::filesystem::path(args.csv).stem().string();
      for (const auto& f : plot_log(log, args.out_dir, stem, stem))
        (args.json ? err : out) << "wrote " << f << '\n';
    }
    return 0;
  } catch (const std::exception& e) {
    err << "ctracc report: " << e.what() << '\n';
    return 2;
  }
}

}  // namespace ctracc::app
