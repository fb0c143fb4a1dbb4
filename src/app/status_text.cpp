#include "ctracc/app/status_text.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <string_view>
#include <utility>
#include <vector>

namespace ctracc::app {
namespace {

using nlohmann::json;

std::string number_text(const json& v) {
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_null()) return "-";
  return v.dump();
}

// Any value on one line: strings bare, arrays as [a, b], objects as {key value, ...}.
std::string value_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i > 0) out += ", ";
      out += value_text(v[i]);
    }
    return out + "]";
  }
  if (v.is_object()) {
    std::string out;
    for (const auto& [key, item] : v.items()) {
      if (!out.empty()) out += ", ";
      out += key + " " + value_text(item);
    }
    return "{" + out + "}";
  }
  return number_text(v);
}

// The fields of `object` not in `known`, as ", key value" each.
std::string extra_fields(const json& object, std::initializer_list<std::string_view> known) {
  std::string out;
  for (const auto& [key, item] : object.items()) {
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    out += ", " + key + " " + value_text(item);
  }
  return out;
}

std::string duration_of(const json& v) {
  return v.is_number() ? format_duration_ns(v.get<double>()) : value_text(v);
}

std::string latency_text(const json& s) {
  if (!s.is_object()) return value_text(s);
  std::string out;
  const std::pair<const char*, const char*> percentiles[] = {
      {"p50", "p50"}, {"p99", "p99"}, {"p999", "p99.9"}, {"max", "max"}};
  for (const auto& [key, label] : percentiles) {
    if (!s.contains(key)) continue;
    if (!out.empty()) out += "  ";
    out += std::string(label) + " " + duration_of(s[key]);
  }
  std::string tail;
  if (s.contains("mean")) tail += "mean " + duration_of(s["mean"]);
  if (s.contains("count"))
    tail += (tail.empty() ? "" : ", ") + number_text(s["count"]) + " samples";
  if (!tail.empty()) out += (out.empty() ? "" : "  ") + std::string("(") + tail + ")";
  return out + extra_fields(s, {"p50", "p99", "p999", "max", "mean", "count"});
}

std::string uptime_text(const json& v) {
  if (!v.is_number()) return value_text(v);
  const double s = v.get<double>();
  if (!(s >= 60.0) || !std::isfinite(s)) return fmt::format("{:.1f} s", s);
  const auto whole = static_cast<std::uint64_t>(s);
  const std::uint64_t days = whole / 86400, hours = whole / 3600 % 24, minutes = whole / 60 % 60,
                      seconds = whole % 60;
  std::string parts;
  if (days > 0) parts += fmt::format("{} d ", days);
  if (days > 0 || hours > 0) parts += fmt::format("{} h ", hours);
  parts += fmt::format("{} min {} s", minutes, seconds);
  return fmt::format("{} ({:.0f} s)", parts, s);
}

bool is_numeric_vector(const json& v) {
  return v.is_array() && !v.empty() && std::all_of(v.begin(), v.end(), [](const json& x) {
           return x.is_number() || x.is_null();
         });
}

class Lines {
 public:
  void add(std::string label, std::string value) {
    items_.emplace_back(std::move(label), std::move(value));
  }
  void add_raw(std::string line) { items_.emplace_back(std::string(), std::move(line)); }
  std::string str() const {
    std::size_t width = 0;
    for (const auto& [label, value] : items_) width = std::max(width, label.size());
    std::string out;
    for (const auto& [label, value] : items_) {
      if (label.empty()) {
        out += value + "\n";
      } else {
        out += fmt::format("{:<{}} {}\n", label + ":", width + 1, value);
      }
    }
    return out;
  }

 private:
  std::vector<std::pair<std::string, std::string>> items_;
};

}  // namespace

std::string format_duration_ns(double ns) {
  if (!std::isfinite(ns)) return fmt::format("{} ns", ns);
  const double a = std::abs(ns);
  if (a < 1e3) return fmt::format("{:.0f} ns", ns);
  if (a < 1e6) return fmt::format("{:.1f} us", ns * 1e-3);
  if (a < 1e9) return fmt::format("{:.2f} ms", ns * 1e-6);
  return fmt::format("{:.2f} s", ns * 1e-9);
}

std::string describe_fault(const json& fault, const json& joints) {
  if (fault.is_null()) return "none";
  if (!fault.is_object()) return value_text(fault);
  std::string out = fault.contains("cause") ? value_text(fault["cause"]) : "fault";
  if (fault.contains("joint") && fault["joint"].is_number_integer()) {
    const auto joint = fault["joint"].get<std::int64_t>();
    out += fmt::format(" on joint {}", joint);
    if (joints.is_array() && joint >= 1 && static_cast<std::size_t>(joint) <= joints.size() &&
        joints[joint - 1].is_string()) {
      out += " (" + joints[joint - 1].get<std::string>() + ")";
    }
  }
  std::vector<std::string> details;
  // A fault without a value (an estop, a drive fault) reports value 0 and limit 0: a limit
  // fault never has both, since the value crossed the limit.
  const auto is_zero = [&](const char* key) {
    return fault.contains(key) && fault[key].is_number() && fault[key].get<double>() == 0.0;
  };
  const bool no_value = is_zero("value") && is_zero("limit");
  if (fault.contains("value") && !no_value)
    details.push_back("value " + number_text(fault["value"]));
  if (fault.contains("limit") && !no_value)
    details.push_back("limit " + number_text(fault["limit"]));
  if (fault.contains("code")) {
    const json& code = fault["code"];
    if (code.is_number_unsigned() || code.is_number_integer()) {
      if (code.get<std::int64_t>() != 0)
        details.push_back(fmt::format("code 0x{:X}", code.get<std::int64_t>()));
    } else {
      details.push_back("code " + value_text(code));
    }
  }
  std::string when;
  if (fault.contains("tick")) when = "at tick " + number_text(fault["tick"]);
  if (fault.contains("time_s") && fault["time_s"].is_number()) {
    when += fmt::format("{}t = {:.3f} s{}", when.empty() ? "at " : " (",
                        fault["time_s"].get<double>(), when.empty() ? "" : ")");
  }
  if (!when.empty()) details.push_back(when);
  for (std::size_t i = 0; i < details.size(); ++i) out += (i == 0 ? ": " : ", ") + details[i];
  return out + extra_fields(fault, {"cause", "joint", "value", "limit", "code", "tick", "time_s"});
}

std::string render_status(const json& reply) {
  Lines lines;
  if (!reply.is_object()) {
    lines.add("reply", value_text(reply));
    return lines.str();
  }
  std::set<std::string> shown = {"ok"};
  auto take = [&](const char* key) -> const json* {
    if (!reply.contains(key)) return nullptr;
    shown.insert(key);
    return &reply[key];
  };

  if (const json* v = take("state")) lines.add("state", value_text(*v));
  if (const json* v = take("config")) lines.add("config", value_text(*v));
  if (const json* v = take("uptime_s")) lines.add("uptime", uptime_text(*v));
  if (const json* v = take("rate_hz")) lines.add("rate", number_text(*v) + " Hz");
  if (const json* v = take("ticks")) lines.add("ticks", number_text(*v));
  if (const json* v = take("loop_time_s")) {
    lines.add("loop time",
              v->is_number() ? fmt::format("{:.3f} s", v->get<double>()) : value_text(*v));
  }
  const json joints = reply.contains("joints") ? reply["joints"] : json();
  if (const json* v = take("fault")) lines.add("fault", describe_fault(*v, joints));
  if (const json* v = take("latency")) {
    if (v->is_object()) {
      if (v->contains("wake_ns")) lines.add("wake latency", latency_text((*v)["wake_ns"]));
      if (v->contains("compute_ns")) lines.add("compute time", latency_text((*v)["compute_ns"]));
      for (const auto& [key, item] : v->items()) {
        if (key != "wake_ns" && key != "compute_ns")
          lines.add("latency " + key, latency_text(item));
      }
    } else {
      lines.add("latency", value_text(*v));
    }
  }
  const json* overruns = take("overruns");
  const json* missed = take("missed_periods");
  if (overruns != nullptr || missed != nullptr) {
    std::string text;
    if (overruns != nullptr) text = number_text(*overruns) + " ticks late";
    if (missed != nullptr)
      text += (text.empty() ? "" : ", ") + number_text(*missed) + " periods missed";
    lines.add("overruns", text);
  }

  // Per-joint vectors: a table with one column per joint.
  std::size_t n = 0;
  if (joints.is_array()) {
    n = joints.size();
  } else if (reply.contains("rho") && reply["rho"].is_array()) {
    n = reply["rho"].size();
  }
  std::vector<std::string> per_joint;
  if (n > 0) {
    for (const char* key : {"q", "dq", "qd", "dqd", "tau", "rho"}) {
      if (reply.contains(key) && is_numeric_vector(reply[key]) && reply[key].size() == n) {
        per_joint.push_back(key);
      }
    }
    for (const auto& [key, item] : reply.items()) {
      if (shown.count(key) == 0 && key != "joints" && is_numeric_vector(item) && item.size() == n &&
          std::find(per_joint.begin(), per_joint.end(), key) == per_joint.end()) {
        per_joint.push_back(key);
      }
    }
  }
  if (!per_joint.empty() || joints.is_array()) {
    shown.insert("joints");
    std::size_t width = 10;
    std::vector<std::string> names;
    for (std::size_t j = 0; j < n; ++j) {
      names.push_back(joints.is_array() ? value_text(joints[j]) : std::to_string(j + 1));
      width = std::max(width, names.back().size());
    }
    std::string header;
    for (const auto& name : names) header += fmt::format(" {:>{}}", name, width);
    lines.add("joints", header.empty() ? "-" : header.substr(1));
    for (const auto& key : per_joint) {
      shown.insert(key);
      std::string row;
      for (const json& x : reply[key]) {
        row += fmt::format(" {:>{}}", x.is_null() ? "-" : fmt::format("{:.6g}", x.get<double>()),
                           width);
      }
      lines.add("  " + key, row.substr(1));
    }
  }

  if (const json* v = take("log")) {
    if (v->is_null()) {
      lines.add("log", "off");
    } else if (v->is_object()) {
      std::string text = v->contains("path") ? value_text((*v)["path"]) : std::string("-");
      if (v->contains("rows")) text += ", " + number_text((*v)["rows"]) + " rows";
      if (v->contains("dropped")) text += ", " + number_text((*v)["dropped"]) + " dropped";
      lines.add("log", text + extra_fields(*v, {"path", "rows", "dropped"}));
    } else {
      lines.add("log", value_text(*v));
    }
  }
  if (const json* v = take("bus")) {
    if (v->is_object()) {
      std::vector<std::string> parts;
      const std::pair<const char*, const char*> known[] = {{"frames_sent", "frames sent"},
                                                           {"frames_received", "received"},
                                                           {"malformed", "malformed"},
                                                           {"errors", "errors"}};
      for (const auto& [key, label] : known) {
        if (v->contains(key)) parts.push_back(std::string(label) + " " + number_text((*v)[key]));
      }
      std::string text;
      for (std::size_t i = 0; i < parts.size(); ++i) text += (i == 0 ? "" : ", ") + parts[i];
      const std::string extra = extra_fields(*v, {"frames_sent", "frames_received", "malformed",
                                                  "errors", "drives", "interfaces", "emcy"});
      lines.add("bus", text.empty() && !extra.empty() ? extra.substr(2) : text + extra);
      // What the bus said at start: a line per interface and per drive.
      for (const char* key : {"interfaces", "drives"}) {
        if (const auto d = v->find(key); d != v->end() && d->is_array()) {
          for (const json& line : *d) lines.add_raw("  " + value_text(line));
        }
      }
      // The drives' last EMCYs, oldest first: "EMCY j1 2310h continuous over-current (...)".
      if (const auto e = v->find("emcy"); e != v->end() && e->is_array()) {
        for (const json& x : *e) {
          if (!x.is_object()) continue;
          const auto field = [&x](const char* k) {
            return x.contains(k) ? value_text(x[k]) : std::string("?");
          };
          lines.add_raw("  EMCY " + field("time") + " " + field("joint") + ": " + field("code") +
                        "h " + field("text") + "; error register " + field("error_register") +
                        "h; manufacturer " + field("manufacturer"));
        }
      }
    } else {
      lines.add("bus", value_text(*v));
    }
  }

  // Whatever else the daemon sent, in key order; nested objects one line per member.
  for (const auto& [key, item] : reply.items()) {
    if (shown.count(key) != 0) continue;
    if (item.is_object() && !item.empty()) {
      for (const auto& [sub, value] : item.items()) {
        std::string path = key;
        path += '.';
        path += sub;
        lines.add(path, value_text(value));
      }
    } else {
      lines.add(key, value_text(item));
    }
  }
  return lines.str();
}

std::string render_command_reply(const std::string& command, const json& reply) {
  std::string out = command + ": ok";
  if (!reply.is_object()) return out;
  if (command == "sdo" && reply.contains("index") && reply["index"].is_number_unsigned()) {
    // "joint 'j1' (node 1 on can0) 1008h:00h = 'ctracc-plantd CiA 402 drive' (27 bytes: 63 ...)"
    const auto index = reply["index"].get<unsigned>();
    const auto sub = reply.value("sub", 0u);
    std::string line = fmt::format("joint {} (node {} on {}) {:04X}h:{:02X}h",
                                   value_text(reply.value("joint", json("?"))),
                                   number_text(reply.value("node", json(0))),
                                   value_text(reply.value("interface", json("?"))), index, sub);
    if (!reply.contains("value")) return line + " written";
    const json& v = reply["value"];
    line += " = " + (v.is_string() && reply.value("type", std::string()) != "bytes"
                         ? "'" + v.get<std::string>() + "'"
                         : value_text(v));
    if (v.is_number_unsigned()) line += fmt::format(" ({:X}h)", v.get<std::uint64_t>());
    if (reply.contains("bytes") && reply.contains("size")) {
      line +=
          fmt::format(" ({} bytes: {})", number_text(reply["size"]), value_text(reply["bytes"]));
    }
    return line;
  }
  if (reply.contains("state")) out += ", state " + value_text(reply["state"]);
  if (reply.contains("approach_s") && reply["approach_s"].is_number()) {
    out += fmt::format(", approach move {:.2f} s", reply["approach_s"].get<double>());
  }
  if (reply.contains("duration_s") && reply["duration_s"].is_number()) {
    out += fmt::format(", {:.2f} s", reply["duration_s"].get<double>());
  }
  if (reply.contains("trajectory_s")) {
    out += reply["trajectory_s"].is_number()
               ? fmt::format(", then the trajectory {:.2f} s", reply["trajectory_s"].get<double>())
               : std::string(", then the trajectory until hold, disable or a stop");
  }
  if (reply.contains("config")) out += ", config " + value_text(reply["config"]);
  if (reply.contains("message")) out += ": " + value_text(reply["message"]);
  return out + extra_fields(reply, {"ok", "command", "state", "approach_s", "duration_s",
                                    "trajectory_s", "config", "message"});
}

std::size_t write_dump_csv(const json& reply, std::ostream& out) {
  if (!reply.is_object() || !reply.contains("columns") || !reply["columns"].is_array() ||
      reply["columns"].empty()) {
    throw ReplyFormatError("the dump reply has no \"columns\" list");
  }
  const json& columns = reply["columns"];
  for (const json& c : columns) {
    if (!c.is_string())
      throw ReplyFormatError("the dump reply has a column name that is not a string");
  }
  const json empty = json::array();
  const json& rows = reply.contains("rows") ? reply["rows"] : empty;
  if (!rows.is_array()) throw ReplyFormatError("the dump reply's \"rows\" is not a list");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].is_array() || rows[i].size() != columns.size()) {
      throw ReplyFormatError(
          fmt::format("dump row {} does not have {} values", i + 1, columns.size()));
    }
    for (const json& x : rows[i]) {
      // A string is the state column's word: letters and '_' only, so it cannot break the CSV.
      const bool word = x.is_string() && !x.get<std::string>().empty() &&
                        x.get<std::string>().find_first_not_of("abcdefghijklmnopqrstuvwxyz_") ==
                            std::string::npos;
      if (!x.is_number() && !x.is_null() && !word) {
        throw ReplyFormatError(
            fmt::format("dump row {} holds a value that is neither a number nor a state", i + 1));
      }
    }
  }
  std::string line;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    line += (c == 0 ? "" : ",") + columns[c].get<std::string>();
  }
  out << line << '\n';
  for (const json& row : rows) {
    line.clear();
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c > 0) line += ',';
      if (row[c].is_string()) {
        line += row[c].get<std::string>();
      } else {
        line += row[c].is_null() ? std::string("nan") : fmt::format("{}", row[c].get<double>());
      }
    }
    out << line << '\n';
  }
  return rows.size();
}

}  // namespace ctracc::app
