#include "ctracc/scope/prometheus_text.hpp"

#include <fmt/format.h>

#include <cmath>

#include "ctracc/app/daemon_state_machine.hpp"

namespace ctracc::scope {
namespace {

// A sample value as the format reads it (Go's ParseFloat): the shortest text that round-trips,
// and +Inf, -Inf, NaN spelled so.
std::string value_text(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  return fmt::format("{}", v);
}

class Exposition {
 public:
  // # HELP and # TYPE once per metric family, before its samples.
  void family(const std::string& name, const char* type, const std::string& help) {
    out_ += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
  }
  void sample(const std::string& name, const std::string& labels, const std::string& value) {
    out_ += labels.empty() ? fmt::format("{} {}\n", name, value)
                           : fmt::format("{}{{{}}} {}\n", name, labels, value);
  }
  void sample(const std::string& name, const std::string& labels, double value) {
    sample(name, labels, value_text(value));
  }
  void counter(const std::string& name, const std::string& help, std::uint64_t value) {
    family(name, "counter", help);
    sample(name, "", std::to_string(value));
  }
  void gauge(const std::string& name, const std::string& help, double value) {
    family(name, "gauge", help);
    sample(name, "", value);
  }
  // A histogram from the reply's cumulative buckets (ns), in seconds.
  void histogram(const std::string& name, const std::string& help, const nlohmann::json& h) {
    family(name, "histogram", help);
    const nlohmann::json& le = h.at("le_ns");
    const nlohmann::json& below = h.at("cumulative");
    for (std::size_t k = 0; k < le.size(); ++k) {
      sample(name + "_bucket", fmt::format("le=\"{}\"", value_text(le.at(k).get<double>() * 1e-9)),
             std::to_string(below.at(k).get<std::uint64_t>()));
    }
    const auto count = h.at("count").get<std::uint64_t>();
    sample(name + "_bucket", "le=\"+Inf\"", std::to_string(count));
    sample(name + "_sum", "", h.at("sum_ns").get<double>() * 1e-9);
    sample(name + "_count", "", std::to_string(count));
  }
  std::string text() && { return std::move(out_); }

 private:
  std::string out_;
};

}  // namespace

std::string escape_label_value(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (const char c : value) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string prometheus_text(const nlohmann::json* metrics, const ScopeFigures& figures) {
  Exposition e;
  e.gauge("ctracc_up", "1 when ctracc-scope's last request to ctraccd was answered, else 0",
          metrics != nullptr ? 1.0 : 0.0);
  e.counter("ctracc_scope_poll_failures_total",
            "requests of ctracc-scope to ctraccd's control socket that failed",
            figures.poll_failures);
  if (metrics == nullptr) return std::move(e).text();
  const nlohmann::json& m = *metrics;

  e.gauge("ctracc_uptime_seconds", "time since ctraccd's loop started",
          m.at("uptime_s").get<double>());
  e.counter("ctracc_loop_ticks_total", "ticks the control loop has run",
            m.at("ticks").get<std::uint64_t>());
  e.counter("ctracc_loop_overruns_total", "ticks that found their deadline already passed",
            m.at("overruns").get<std::uint64_t>());
  e.counter("ctracc_loop_missed_periods_total", "loop periods skipped in total",
            m.at("missed_periods").get<std::uint64_t>());
  e.histogram("ctracc_loop_wake_latency_seconds",
              "how late the loop thread woke after its deadline, every tick",
              m.at("histograms").at("wake"));
  e.histogram("ctracc_loop_compute_seconds",
              "the tick's own time, from wake-up to the command sent",
              m.at("histograms").at("compute"));

  const std::string state = m.at("state").get<std::string>();
  e.family("ctracc_state", "gauge", "1 for the daemon's state (docs/OPERATIONS.md, \"States\")");
  for (int s = 0; s < app::kDaemonStateCount; ++s) {
    const std::string name = app::to_string(static_cast<app::DaemonState>(s));
    e.sample("ctracc_state", fmt::format("state=\"{}\"", escape_label_value(name)),
             name == state ? 1.0 : 0.0);
  }
  e.gauge("ctracc_fault_latched", "1 while a fault is latched (until ctraccctl reset)",
          m.at("fault").is_null() ? 0.0 : 1.0);
  e.family("ctracc_faults_total", "counter", "faults latched since start, by cause");
  for (const auto& [cause, count] : m.at("faults_by_cause").items()) {
    e.sample("ctracc_faults_total", fmt::format("cause=\"{}\"", escape_label_value(cause)),
             std::to_string(count.get<std::uint64_t>()));
  }
  e.family("ctracc_reloads_total", "counter", "configuration reloads, by result");
  e.sample("ctracc_reloads_total", "result=\"applied\"",
           std::to_string(m.at("reloads").at("applied").get<std::uint64_t>()));
  e.sample("ctracc_reloads_total", "result=\"refused\"",
           std::to_string(m.at("reloads").at("refused").get<std::uint64_t>()));

  const nlohmann::json& bus = m.at("bus");
  e.counter("ctracc_bus_frames_sent_total", "CAN frames sent (0 on the sim HAL)",
            bus.at("frames_sent").get<std::uint64_t>());
  e.counter("ctracc_bus_frames_received_total", "CAN frames received",
            bus.at("frames_received").get<std::uint64_t>());
  e.counter("ctracc_bus_malformed_frames_total", "CAN frames received that did not decode",
            bus.at("malformed").get<std::uint64_t>());
  e.counter("ctracc_bus_errors_total", "bus and send errors",
            bus.at("errors").get<std::uint64_t>());
  e.counter("ctracc_events_lost_total", "loop events lost to a full event ring",
            m.at("events_lost").get<std::uint64_t>());

  const nlohmann::json& log = m.at("log");
  if (!log.is_null()) {
    e.counter("ctracc_telemetry_rows_total", "telemetry rows written to the log file",
              log.at("rows").get<std::uint64_t>());
    e.counter("ctracc_telemetry_dropped_total",
              "telemetry rows not in the file (ring full or write failed)",
              log.at("dropped").get<std::uint64_t>());
  }

  const nlohmann::json& joints = m.at("joints");
  e.family("ctracc_joint_tracking_error_rms_radians", "gauge",
           fmt::format("RMS of q_d - q over ctracc-scope's samples of the last {} s",
                       value_text(figures.window_s)));
  for (std::size_t j = 0; j < joints.size() && j < figures.tracking_error_rms_rad.size(); ++j) {
    e.sample("ctracc_joint_tracking_error_rms_radians",
             fmt::format("joint=\"{}\"", escape_label_value(joints.at(j).get<std::string>())),
             figures.tracking_error_rms_rad[j]);
  }
  e.gauge("ctracc_scope_window_samples", "samples of ctraccd in ctracc-scope's window",
          static_cast<double>(figures.samples));
  return std::move(e).text();
}

}  // namespace ctracc::scope
