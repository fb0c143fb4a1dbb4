#include "ctracc/app/watch_view.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string_view>
#include <vector>

#include "ctracc/app/status_text.hpp"

namespace ctracc::app {
namespace {

using nlohmann::json;

// ANSI select graphic rendition (ECMA-48 8.3.117): bold, reverse red, reset.
constexpr std::string_view kBold = "\x1b[1m";
constexpr std::string_view kFaultBanner = "\x1b[1;37;41m";
constexpr std::string_view kReset = "\x1b[0m";

const json* member(const json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// Element j of a numeric list, NaN where there is none (shown as "-").
double element(const json* list, std::size_t j) {
  if (list == nullptr || !list->is_array() || j >= list->size() || !(*list)[j].is_number())
    return std::nan("");
  return (*list)[j].get<double>();
}

double number_of(const json* v) {
  return v != nullptr && v->is_number() ? v->get<double>() : std::nan("");
}

std::string number(double v, const char* spec) {
  return std::isnan(v) ? std::string("-") : fmt::format(fmt::runtime(spec), v);
}

std::string text_of(const json* v) {
  if (v == nullptr || v->is_null()) return "-";
  if (v->is_string()) return v->get<std::string>();
  return v->dump();
}

// Cuts a line to `width` visible columns. The line is ASCII but for the units (·, ²) and the
// ANSI sequences, which take no column; a cut line keeps its colour reset.
std::string fit(const std::string& line, std::size_t width, bool color) {
  std::string out;
  std::size_t columns = 0;
  for (std::size_t i = 0; i < line.size();) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (c == 0x1b) {  // CSI ... final byte in 0x40..0x7e
      std::size_t end = i + 2;
      while (end < line.size() && (line[end] < 0x40 || line[end] > 0x7e)) ++end;
      out.append(line, i, end + 1 - i);
      i = end + 1;
      continue;
    }
    std::size_t length = 1;  // UTF-8: the lead byte tells the length
    if (c >= 0xf0) {
      length = 4;
    } else if (c >= 0xe0) {
      length = 3;
    } else if (c >= 0xc0) {
      length = 2;
    }
    if (columns == width) {
      if (color) out += kReset;
      return out;
    }
    out.append(line, i, length);
    ++columns;
    i += length;
  }
  return out;
}

std::string latency_part(const json* latency, const char* key, const char* label) {
  const json* s = latency != nullptr ? member(*latency, key) : nullptr;
  const json* p99 = s != nullptr ? member(*s, "p99") : nullptr;
  if (p99 == nullptr || !p99->is_number()) return std::string(label) + " -";
  std::string text = std::string(label) + " p99 " + format_duration_ns(p99->get<double>());
  const json* max = member(*s, "max");
  if (max != nullptr && max->is_number())
    text += " (max " + format_duration_ns(max->get<double>()) + ")";
  return text;
}

}  // namespace

std::string effort_bar(double tau_Nm, double limit_Nm, std::size_t cells) {
  std::string left(cells, ' '), right(cells, ' ');
  if (!(limit_Nm > 0.0) || !std::isfinite(limit_Nm) || std::isnan(tau_Nm)) {
    return "[" + left + "?" + right + "]";
  }
  const double share = std::min(std::abs(tau_Nm) / limit_Nm, 1.0);
  // Rounded to the nearest cell; any torque at all shows at least one.
  auto filled = static_cast<std::size_t>(std::lround(share * static_cast<double>(cells)));
  if (share > 0.0) filled = std::max<std::size_t>(filled, 1);
  const bool saturated = std::abs(tau_Nm) >= limit_Nm * (1.0 - 1e-9);
  std::string bar(filled, '#');
  if (saturated && filled > 0) bar.back() = '!';
  if (tau_Nm < 0.0) {
    std::reverse(bar.begin(), bar.end());
    left.replace(cells - filled, filled, bar);
  } else {
    right.replace(0, filled, bar);
  }
  return "[" + left + "|" + right + "]";
}

std::string render_watch(const json& status, const WatchViewOptions& options) {
  std::vector<std::string> lines;
  const bool color = options.color;

  // The state, upper case so that it reads from across the room.
  std::string state = text_of(member(status, "state"));
  std::transform(state.begin(), state.end(), state.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  const json* stopping = member(status, "stopping");
  if (stopping != nullptr && stopping->is_boolean() && stopping->get<bool>()) state += " (STOP)";
  const double loop_t = number_of(member(status, "loop_time_s"));
  std::string head = fmt::format("ctraccd  {}{}{}   t = {} s", color ? kBold : "", state,
                                 color ? kReset : "", number(loop_t, "{:.3f}"));
  if (const json* rate = member(status, "rate_hz"); rate != nullptr && rate->is_number())
    head += fmt::format(", {:g} Hz", rate->get<double>());
  if (const json* up = member(status, "uptime_s"); up != nullptr && up->is_number())
    head += fmt::format(", up {:.1f} s", up->get<double>());
  if (const json* config = member(status, "config"); config != nullptr && config->is_string())
    head += ", config " + config->get<std::string>();
  lines.push_back(head);

  const json* joints = member(status, "joints");
  const json* fault = member(status, "fault");
  if (fault == nullptr || fault->is_null()) {
    lines.push_back("fault: none");
  } else {
    const std::string text =
        "FAULT: " + describe_fault(*fault, joints != nullptr ? *joints : json());
    lines.push_back(color ? std::string(kFaultBanner) + text + std::string(kReset) : text);
  }

  const json* q = member(status, "q");
  const json* qd = member(status, "qd");
  const json* tau = member(status, "tau");
  const json* rho = member(status, "rho");
  const json* limits = member(status, "limits");
  const json* effort = limits != nullptr ? member(*limits, "effort_limit_Nm") : nullptr;
  std::size_t n = 0;
  for (const json* list : {joints, q, qd, tau}) {
    if (list != nullptr && list->is_array()) n = std::max(n, list->size());
  }
  std::size_t name_width = 6;
  for (std::size_t j = 0; j < n; ++j) {
    const json* name =
        joints != nullptr && joints->is_array() && j < joints->size() ? &(*joints)[j] : nullptr;
    name_width = std::max(name_width, text_of(name).size());
  }
  const std::size_t bar_width = 2 * options.bar_cells + 3;
  const std::string bar_title = " effort ";
  const std::size_t dashes = bar_width > bar_title.size() ? bar_width - bar_title.size() : 0;
  lines.push_back(fmt::format("{:<{}} {:>10} {:>10} {:>10} {:>9}  {}{}{}  {:>4} {:>10}", "joint",
                              name_width, "q rad", "qd rad", "e rad", "tau N·m",
                              std::string(dashes / 2, '-'), bar_title,
                              std::string(dashes - dashes / 2, '-'), "%", "rho"));
  for (std::size_t j = 0; j < n; ++j) {
    const json* name =
        joints != nullptr && joints->is_array() && j < joints->size() ? &(*joints)[j] : nullptr;
    const double qj = element(q, j), qdj = element(qd, j), tj = element(tau, j);
    const double limit = element(effort, j);
    const double percent = limit > 0.0 ? 100.0 * tj / limit : std::nan("");
    lines.push_back(fmt::format("{:<{}} {:>10} {:>10} {:>10} {:>9}  {}  {:>4} {:>10}",
                                text_of(name), name_width, number(qj, "{:.6f}"),
                                number(qdj, "{:.6f}"), number(qdj - qj, "{:.3g}"),
                                number(tj, "{:.2f}"), effort_bar(tj, limit, options.bar_cells),
                                number(percent, "{:.0f}"), number(element(rho, j), "{:.3g}")));
  }

  const json* latency = member(status, "latency");
  lines.push_back("latency: " + latency_part(latency, "wake_ns", "wake") + ", " +
                  latency_part(latency, "compute_ns", "compute"));
  const json* overruns = member(status, "overruns");
  const json* missed = member(status, "missed_periods");
  if (overruns != nullptr && overruns->is_number()) {
    const auto late = overruns->get<std::uint64_t>();
    std::string text = fmt::format("overruns: {} late tick{}", late, late == 1 ? "" : "s");
    if (missed != nullptr && missed->is_number())
      text += fmt::format(", {} periods missed", missed->get<std::uint64_t>());
    lines.push_back(text);
  }

  if (const json* bus = member(status, "bus"); bus != nullptr && bus->is_object()) {
    const auto count = [bus](const char* key) { return text_of(member(*bus, key)); };
    lines.push_back(fmt::format("bus: {} frames sent, {} received, {} malformed, {} errors",
                                count("frames_sent"), count("frames_received"), count("malformed"),
                                count("errors")));
    for (const char* key : {"interfaces", "drives"}) {
      const json* list = member(*bus, key);
      if (list == nullptr || !list->is_array()) continue;
      for (const json& line : *list) lines.push_back("  " + text_of(&line));
    }
  }
  if (const json* log = member(status, "log"); log != nullptr) {
    lines.push_back(log->is_object()
                        ? fmt::format("log: {}, {} rows, {} dropped", text_of(member(*log, "path")),
                                      text_of(member(*log, "rows")),
                                      text_of(member(*log, "dropped")))
                        : std::string("log: off"));
  }
  // A stream only once there has been one (session 0: none since the daemon started).
  if (const json* stream = member(status, "stream");
      stream != nullptr && stream->is_object() && text_of(member(*stream, "session")) != "0") {
    lines.push_back(fmt::format(
        "stream: session {}, {}, setpoint {}, last end {}", text_of(member(*stream, "session")),
        text_of(member(*stream, "active")) == "true" ? "active" : "inactive",
        text_of(member(*stream, "applied_sequence")), text_of(member(*stream, "ended"))));
  }

  std::string out;
  for (const std::string& line : lines) out += fit(line, options.width, color) + '\n';
  return out;
}

std::string render_watch_unreachable(const std::string& reason, const WatchViewOptions& options) {
  const std::string banner = "ctraccd  NOT REACHABLE";
  std::string out =
      fit(options.color ? std::string(kFaultBanner) + banner + std::string(kReset) : banner,
          options.width, options.color) +
      '\n';
  out += fit(reason, options.width, false) + '\n';
  out += fit("watch keeps trying (Ctrl-C to quit)", options.width, false) + '\n';
  return out;
}

}  // namespace ctracc::app
