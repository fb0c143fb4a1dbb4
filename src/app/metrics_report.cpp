#include "ctracc/app/metrics_report.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <stdexcept>

namespace ctracc::app {

nlohmann::json metrics_json(const std::string& case_name, const telemetry::TrackingMetrics& m) {
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& j : m.joints)
    joints.push_back({{"Ep", j.Ep}, {"Ev", j.Ev}, {"max_abs_e", j.max_abs_e}});
  return {{"case", case_name},
          {"joints", joints},
          {"state", m.state},
          {"rows_counted", m.rows_counted},
          {"rows_total", m.rows_total},
          {"window_samples", m.window_samples},
          {"window_s", {m.window_start_s, m.window_end_s}},
          {"short_window", m.short_window}};
}

std::string counted_rows_text(const telemetry::TrackingMetrics& m) {
  const std::string rows = m.state == "all" ? fmt::format("all {} rows", m.rows_total)
                                            : fmt::format("the {} rows in state {} of {}",
                                                          m.rows_counted, m.state, m.rows_total);
  if (m.short_window) {
    return fmt::format(
        "Ep, Ev over {} (they span {:.4f} s, less than one period: all of them); "
        "max|e| over them",
        rows, m.window_end_s - m.window_start_s);
  }
  return fmt::format(
      "Ep, Ev over the last period of {} ({} samples, t = {:.4f} to {:.4f} s); "
      "max|e| over all of them",
      rows, m.window_samples, m.window_start_s, m.window_end_s);
}

void print_metrics_table(std::ostream& out, const std::vector<std::string>& case_names,
                         const std::vector<telemetry::TrackingMetrics>& metrics, int baseline) {
  out << fmt::format("{:<8} {:>5} {:>14} {:>14} {:>12}", "case", "joint", "Ep (rad^2)",
                     "Ev (rad/s)^2", "max|e| (rad)");
  if (baseline >= 0) out << fmt::format(" {:>9} {:>9} {:>9}", "dEp %", "dEv %", "dmax %");
  out << '\n';
  const auto improvement = [](double value, double base) {
    return base > 0.0 ? 100.0 * (base - value) / base : 0.0;
  };
  for (std::size_t c = 0; c < metrics.size(); ++c) {
    for (std::size_t j = 0; j < metrics[c].joints.size(); ++j) {
      const auto& m = metrics[c].joints[j];
      out << fmt::format("{:<8} {:>5} {:>14.6g} {:>14.6g} {:>12.6g}", case_names[c], j + 1, m.Ep,
                         m.Ev, m.max_abs_e);
      if (baseline >= 0) {
        const auto& b = metrics[static_cast<std::size_t>(baseline)].joints[j];
        out << fmt::format(" {:>9.1f} {:>9.1f} {:>9.1f}", improvement(m.Ep, b.Ep),
                           improvement(m.Ev, b.Ev), improvement(m.max_abs_e, b.max_abs_e));
      }
      out << '\n';
    }
  }
  // Which rows: one line when every case counted the same ones (the usual compare), else one
  // a case.
  bool same = true;
  for (std::size_t c = 1; c < metrics.size(); ++c)
    same = same && counted_rows_text(metrics[c]) == counted_rows_text(metrics[0]);
  for (std::size_t c = 0; c < metrics.size(); ++c) {
    if (same && c > 0) break;
    out << fmt::format("{}{}, eq. (24)\n", same ? "" : case_names[c] + ": ",
                       counted_rows_text(metrics[c]));
  }
  if (baseline >= 0) {
    out << fmt::format("(d…%: reduction relative to case {})\n",
                       case_names[static_cast<std::size_t>(baseline)]);
  }
}

namespace {

// A gnuplot string in single quotes: a quote inside is doubled (gnuplot's syntax), so any path
// can be named.
std::string gnuplot_quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

// Runs gnuplot (found on PATH, no shell in between) on `script` given through its stdin; its
// output goes to a temporary file and comes back as the error text when it fails.
void run_gnuplot(const std::string& script) {
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw std::runtime_error(std::string("cannot run gnuplot: socketpair: ") +
                             std::strerror(errno));
  FILE* log = std::tmpfile();
  if (log == nullptr) {
    close(sv[0]);
    close(sv[1]);
    throw std::runtime_error(std::string("cannot run gnuplot: tmpfile: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sv[1], 0);
  posix_spawn_file_actions_adddup2(&actions, fileno(log), 1);
  posix_spawn_file_actions_adddup2(&actions, fileno(log), 2);
  char arg0[] = "gnuplot";
  char* argv[] = {arg0, nullptr};
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  close(sv[1]);
  if (spawned != 0) {
    close(sv[0]);
    std::fclose(log);
    throw std::runtime_error(std::string("cannot run gnuplot (is Debian's gnuplot-nox "
                                         "installed?): ") +
                             std::strerror(spawned));
  }
  // A socket rather than a pipe: send() with MSG_NOSIGNAL, so a gnuplot that exits early is an
  // EPIPE here, not a SIGPIPE that kills the caller.
  std::size_t sent = 0;
  while (sent < script.size()) {
    const ssize_t n = ::send(sv[0], script.data() + sent, script.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // gnuplot stopped reading: its status and output say why
    sent += static_cast<std::size_t>(n);
  }
  close(sv[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::string output;
  std::rewind(log);
  char buf[512];
  while (std::fgets(buf, sizeof buf, log) != nullptr) output += buf;
  std::fclose(log);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || sent < script.size()) {
    throw std::runtime_error("gnuplot failed: " + (output.empty() ? "no output" : output));
  }
}

}  // namespace

std::vector<std::string> plot_log(const telemetry::TelemetryLog& log, const std::string& dir,
                                  const std::string& stem, const std::string& title) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  // The data goes in the script itself, as a datablock (gnuplot 5): no .dat or .gp file is
  // left beside the figures.
  std::string gp = "$data << EOD\n";
  for (std::size_t i = 0; i < log.size(); ++i) {
    const auto row = log.row(i);
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (k > 0) gp += ' ';
      gp += fmt::format("{:.9g}", row[k]);
    }
    gp += '\n';
  }
  gp += "EOD\n";
  const std::size_t n = log.dof();
  const auto col = [&](telemetry::Quantity q, std::size_t j) {
    return log.layout().index(q, j) + 1;
  };
  std::vector<std::string> files;
  gp += fmt::format(
      "set terminal pngcairo size 1000,{} font 'sans,10'\nset grid\nset key top right\n", 300 * n);
  struct Figure {
    const char* suffix;
    const char* label;
    telemetry::Quantity desired;
    telemetry::Quantity actual;
    bool has_desired;
  };
  const Figure figures[] = {
      {"position", "position (rad)", telemetry::Quantity::kQd, telemetry::Quantity::kQ, true},
      {"velocity", "velocity (rad/s)", telemetry::Quantity::kDqd, telemetry::Quantity::kDq, true},
      {"torque", "torque (N m)", telemetry::Quantity::kTau, telemetry::Quantity::kTau, false},
  };
  for (const Figure& fig : figures) {
    const std::string png = (fs::path(dir) / fmt::format("{}_{}.png", stem, fig.suffix)).string();
    files.push_back(png);
    gp += fmt::format("set output {}\nset multiplot layout {},1 title {}\n", gnuplot_quoted(png), n,
                      gnuplot_quoted(title + " — " + fig.suffix));
    for (std::size_t j = 0; j < n; ++j) {
      gp += fmt::format("set xlabel 't (s)'\nset ylabel 'joint {} {}'\n", j + 1, fig.label);
      if (fig.has_desired) {
        gp += fmt::format(
            "plot $data using 1:{} with lines lw 2 title 'desired', $data using 1:{} with lines "
            "title 'actual'\n",
            col(fig.desired, j), col(fig.actual, j));
      } else {
        gp +=
            fmt::format("plot $data using 1:{} with lines title 'commanded'\n", col(fig.actual, j));
      }
    }
    gp += "unset multiplot\n";
  }
  gp += "set output\n";  // closes the last PNG before gnuplot exits
  run_gnuplot(gp);
  return files;
}

}  // namespace ctracc::app
