#pragma once
// The offline tools of `ctracc`: riccati, sim, compare, report. Each returns the exit status
// (0; 2 for bad input, with one line on `err`; 1 when a run fails).

#include <iosfwd>
#include <optional>
#include <string>

namespace ctracc::app {

struct RiccatiCommandArgs {
  std::string config;
  bool json = false;
};
int run_riccati_command(const RiccatiCommandArgs& args, std::ostream& out, std::ostream& err);

struct SimCommandArgs {
  std::string config;
  std::string control_case;  ///< ct, ct_af, ctracc; empty: the configuration's controller.case
  std::optional<double> duration_s;
  std::string out_csv;  ///< empty: no CSV
  bool json = false;
};
int run_sim_command(const SimCommandArgs& args, std::ostream& out, std::ostream& err);

struct CompareCommandArgs {
  std::string config;
  std::string out_dir;  ///< empty: no plots
  std::optional<double> duration_s;
};
int run_compare_command(const CompareCommandArgs& args, std::ostream& out, std::ostream& err);

struct ReportCommandArgs {
  std::string csv;
  std::optional<double> period_s;  ///< default 2π (the paper's trajectory)
  std::string out_dir;             ///< empty: no plots
  bool json = false;
  std::string state = "tracking";  ///< the rows counted: a state's name, or "all"
};
int run_report_command(const ReportCommandArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ctracc::app
