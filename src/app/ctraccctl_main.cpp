// ctraccctl: talks to a running ctraccd over its control socket (docs/OPERATIONS.md). The
// command line is parsed here; everything else is run_ctl_command() in control_client.cpp.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <string>

#include "ctracc/app/build_info.hpp"
#include "ctracc/app/cli_command.hpp"
#include "ctracc/app/control_client.hpp"
#include "ctracc/app/guarded_main.hpp"
#include "ctracc/app/sdo_value.hpp"
#include "ctracc/app/seconds_option.hpp"
#include "ctracc/app/vector_parsing.hpp"

namespace {

int run_main(int argc, char** argv) {
  using namespace ctracc::app;
  CtlInvocation invocation;
  CLI::App app{"ctraccctl: control a running ctraccd through its control socket"};
  app.set_version_flag("--version", version_text("ctraccctl"),
                       "print the version and git revision");
  app.add_option("--socket", invocation.client.socket_path, "control socket of the daemon")
      ->capture_default_str();
  app.add_option("--timeout", invocation.client.timeout_s, "seconds to wait for a reply")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](const std::string& t) { return seconds_option_problem(t, SecondsRange::kPositive); },
          ""));

  const struct {
    const char* name;
    const char* help;
  } commands[] = {
      {"status", "state, fault, timing statistics, rho per joint, log and bus counters"},
      {"enable", "power the drives and hold the arm where it is"},
      {"move", "move smoothly to --to q1,...,qn and hold there"},
      {"track", "approach the configured trajectory's start, then track it"},
      {"play",
       "approach the start of FILE.csv (t,q1,...,qn), follow it, hold at its end (--loop: "
       "repeat it until hold, disable or a stop)"},
      {"hold", "decelerate within the limits and hold where the arm comes to rest"},
      {"teach",
       "hand guiding from holding: gravity compensation and damping, soft-limit walls (hold "
       "ends it)"},
      {"disable", "come to rest, hold, then leave power (safety.disable_action)"},
      {"estop", "emergency stop: latch a fault and apply the fault reaction"},
      {"reset", "clear a latched fault (CiA 402 drives in Fault are reset too)"},
      {"reload", "read the configuration file again and apply it (like SIGHUP)"},
      {"stats", "the statistics of status (--json: the reply object as is)"},
      {"dump", "the post-mortem records of the latched fault, as CSV"},
      {"events",
       "the last events (state changes, faults, overruns, commands, reloads), one a line "
       "(--follow: and every new one)"},
      {"sdo",
       "read or write an object of a CiA 402 drive: sdo read NODE INDEX:SUB [--type T], sdo "
       "write NODE INDEX:SUB VALUE --type T (NODE: a node-ID or a joint name; reads while "
       "disabled or faulted, writes while disabled)"},
      {"subscribe",
       "the loop's state every --interval and every new event, as JSON lines, until the daemon "
       "ends (or --count samples)"},
      {"watch",
       "a live view of the loop, redrawn ten times a second: state and fault, per joint q, qd, "
       "error, torque against the effort limit and rho, latency, bus (Ctrl-C to quit)"},
  };
  std::string to, max_velocity, max_acceleration, play_file;
  double duration_s = 0.0;
  bool play_loop = false;
  std::string sdo_op, sdo_node, sdo_address, sdo_value, sdo_type = "auto", sdo_interface;
  for (const auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    sub->add_flag("--json", invocation.json, "print the daemon's reply as one JSON object");
    if (std::string(c.name) == "dump") {
      sub->add_option("--out", invocation.out_file, "write the CSV to this file (default stdout)");
    }
    if (std::string(c.name) == "move") {
      sub->add_option("--to", to, "target positions, rad (m), one per joint: q1,q2,...")
          ->required();
      sub->add_option("--duration", duration_s,
                      "take this long, s (default: as fast as the limits allow)")
          ->check(CLI::Validator(
              [](const std::string& t) {
                return seconds_option_problem(t, SecondsRange::kPositive);
              },
              ""));
      sub->add_option("--max-velocity", max_velocity,
                      "rad/s (m/s): one value or one per joint, at most motion.max_velocity_rad_s");
      sub->add_option("--max-acceleration", max_acceleration,
                      "rad/s^2 (m/s^2): one value or one per joint, at most "
                      "motion.max_acceleration_rad_s2");
    }
    if (std::string(c.name) == "events") {
      sub->add_option("--last", invocation.last, "print this many of the latest events")
          ->capture_default_str()
          ->check(CLI::Range(std::size_t{1}, std::size_t{100000}).description("1 ... 100000"));
      sub->add_flag("--follow", invocation.follow,
                    "then print every new event until the daemon ends (or Ctrl-C)");
    }
    if (std::string(c.name) == "subscribe") {
      sub->add_option("--interval", invocation.subscribe_interval_s, "a sample every this long, s")
          ->capture_default_str()
          ->check(CLI::Range(0.01, 10.0).description("0.01 ... 10"));
      sub->add_flag("!--no-events", invocation.subscribe_events, "samples only, no events");
      sub->add_option("--count", invocation.count, "stop after this many samples (0: never)")
          ->capture_default_str();
    }
    if (std::string(c.name) == "watch") {
      sub->add_option("--interval", invocation.watch_interval_s, "redraw every this long, s")
          ->capture_default_str()
          ->check(CLI::Range(0.02, 10.0).description("0.02 ... 10"));
      sub->add_flag("--once", invocation.once,
                    "print one screen and exit (no cursor movement; exit 3 without a daemon)");
    }
    if (std::string(c.name) == "play") {
      sub->add_option("FILE", play_file,
                      "CSV of t (s, strictly increasing) and one position per joint, rad (m)")
          ->required();
      sub->add_flag("--loop", play_loop,
                    "repeat the file for ever (its last row must repeat its first; the spline "
                    "is periodic, so velocity and acceleration are continuous across the wrap)");
    }
    if (std::string(c.name) == "sdo") {
      sub->add_option("OP", sdo_op, "read or write")
          ->required()
          ->check(CLI::IsMember({"read", "write"}).description(""));
      sub->add_option("NODE", sdo_node, "the drive's node-ID (1..127) or its joint's name")
          ->required();
      sub->add_option("INDEX:SUB", sdo_address,
                      "the object, hexadecimal: 6041:00, 0x1018:2, 1008 (sub-index 0)")
          ->required();
      sub->add_option("VALUE", sdo_value,
                      "write: a number (decimal or 0x hex), the text (string) or hex bytes "
                      "(bytes)");
      sub->add_option("--type", sdo_type,
                      "u8, u16, u32, i8, i16, i32, string, bytes; auto (read only): a number up "
                      "to 4 bytes, else the text or the bytes")
          ->capture_default_str();
      sub->add_option("--interface", sdo_interface,
                      "the CAN interface, when the node-ID is on more than one");
    }
    sub->callback([&invocation, sub] { invocation.command = sub->get_name(); });
  }
  name_placeholders(app, {{"--socket", "PATH"},
                          {"--timeout", "SECONDS"},
                          {"--duration", "SECONDS"},
                          {"--to", "Q1,Q2,..."},
                          {"--max-velocity", "V|V1,V2,..."},
                          {"--max-acceleration", "A|A1,A2,..."},
                          {"--out", "FILE"},
                          {"--last", "N"},
                          {"--type", "TYPE"},
                          {"--interface", "IFACE"},
                          {"--interval", "SECONDS"},
                          {"FILE", ""},
                          {"OP", "read|write"},
                          {"NODE", ""},
                          {"INDEX:SUB", ""},
                          {"VALUE", ""}});
  expect_one_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, std::cout, std::cerr);
    return code == 0 ? kCtlExitOk : kCtlExitUsage;
  }
  if (const std::string problem = command_problem(app, "ctraccctl"); !problem.empty()) {
    std::cerr << problem << "\n";
    return kCtlExitUsage;
  }
  if (invocation.command == "move") {
    // The numbers are checked here (finite, well formed); the daemon checks them against the
    // robot (one per joint, within the limits).
    try {
      invocation.arguments["to"] = parse_vector(to, "--to");
      if (duration_s > 0.0) invocation.arguments["duration_s"] = duration_s;
      if (!max_velocity.empty()) {
        const std::vector<double> v = parse_vector(max_velocity, "--max-velocity");
        invocation.arguments["max_velocity_rad_s"] =
            v.size() == 1 ? nlohmann::json(v[0]) : nlohmann::json(v);
      }
      if (!max_acceleration.empty()) {
        const std::vector<double> a = parse_vector(max_acceleration, "--max-acceleration");
        invocation.arguments["max_acceleration_rad_s2"] =
            a.size() == 1 ? nlohmann::json(a[0]) : nlohmann::json(a);
      }
    } catch (const std::exception& e) {
      std::cerr << "ctraccctl: move: " << e.what() << '\n';
      return kCtlExitUsage;
    }
  }
  if (invocation.command == "play") {
    // The daemon reads the file; its working directory is not ours.
    std::error_code ec;
    const std::filesystem::path path = std::filesystem::absolute(play_file, ec);
    if (ec) {
      std::cerr << "ctraccctl: play: " << play_file << ": " << ec.message() << '\n';
      return kCtlExitUsage;
    }
    invocation.arguments["file"] = path.lexically_normal().string();
    if (play_loop) invocation.arguments["loop"] = true;
  }
  if (invocation.command == "sdo") {
    // The address, the type and the value's form are checked here; the daemon checks them
    // again, and the drive has the last word.
    try {
      const SdoAddress a = parse_sdo_address(sdo_address);
      const SdoValueType type = parse_sdo_type(sdo_type);
      nlohmann::json& r = invocation.arguments;
      r["op"] = sdo_op;
      r["index"] = a.index;
      r["sub"] = a.subindex;
      r["type"] = sdo_type;
      const bool numeric =
          !sdo_node.empty() && sdo_node.find_first_not_of("0123456789") == std::string::npos;
      if (numeric && sdo_node.size() <= 3) {
        r["node"] = std::stoi(sdo_node);
      } else {
        r["joint"] = sdo_node;
      }
      if (!sdo_interface.empty()) r["interface"] = sdo_interface;
      if (sdo_op == "write") {
        if (sdo_value.empty() && type != SdoValueType::kString) {
          throw std::invalid_argument("write needs a VALUE");
        }
        (void)encode_sdo_value(type, sdo_value);  // its form and range, before sending
        r["value"] = sdo_value;
      } else if (!sdo_value.empty()) {
        throw std::invalid_argument("read takes no VALUE");
      }
    } catch (const std::exception& e) {
      std::cerr << "ctraccctl: sdo: " << e.what() << '\n';
      return kCtlExitUsage;
    }
  }
  invocation.terminal = ::isatty(STDOUT_FILENO) == 1;
  return run_ctl_command(invocation, std::cout, std::cerr);
}

}  // namespace

int main(int argc, char** argv) {
  return ctracc::app::guarded_main("ctraccctl", run_main, argc, argv);
}
