#pragma once
// The client side of the control socket (docs/OPERATIONS.md, "Control socket protocol"), and
// the commands of `ctraccctl` built on it; ctraccctl_main.cpp only parses the command line.

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>
#include <string>

#include "ctracc/app/control_socket_server.hpp"

namespace ctracc::app {

/// The exchange with the daemon failed after connecting: timeout, connection closed without a
/// reply, a reply that is not a JSON object, a reply over the size limit.
class ControlClientError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The daemon could not be reached: no socket file, nobody listening, no permission.
class ControlConnectError : public ControlClientError {
 public:
  using ControlClientError::ControlClientError;
};

struct ControlClientOptions {
  std::string socket_path = kDefaultControlSocketPath;
  /// For connecting and for each reply (a reload prepares a controller; an enable waits for the
  /// loop to take the new reference).
  double timeout_s = 30.0;
  /// A longer reply line is refused (a post-mortem dump of 500 ticks is well under 1 MiB).
  std::size_t max_reply_bytes = std::size_t{64} << 20;
};

/// One connection to the daemon's control socket; request() may be called repeatedly.
class ControlClient {
 public:
  using Options = ControlClientOptions;

  /// Connects; throws ControlConnectError naming the path and what is wrong.
  explicit ControlClient(Options options);
  ~ControlClient();
  ControlClient(const ControlClient&) = delete;
  ControlClient& operator=(const ControlClient&) = delete;

  /// Sends `request` as one line and returns the reply object (which may be {"ok": false, ...}).
  /// Throws ControlClientError.
  nlohmann::json request(const nlohmann::json& request);
  /// The next line the daemon sends, as a JSON object, without sending anything: a
  /// subscription's pushes (docs/OPERATIONS.md, "Subscriptions"). Throws ControlClientError on
  /// a timeout of `timeout_s`, a closed connection or a line that is not a JSON object.
  nlohmann::json next_message(double timeout_s);

  const Options& options() const noexcept { return options_; }

  /// What next_message() throws when the daemon closes the connection (a subscription's end).
  static constexpr const char* kClosedText = "ctraccd closed the connection";

 private:
  /// The next line (without its newline), read until `deadline`; ControlClientError with
  /// `timeout_text` after it, with closed_text() when the daemon closes the connection.
  std::string read_line(std::chrono::steady_clock::time_point deadline,
                        const std::string& timeout_text,
                        const std::function<std::string()>& closed_text);

  Options options_;
  int fd_ = -1;
  std::string pending_;  // bytes after the last reply line
};

/// Exit codes of ctraccctl (docs/OPERATIONS.md, "Exit codes").
inline constexpr int kCtlExitOk = 0;
inline constexpr int kCtlExitFailed =
    1;  ///< the daemon refused ({"ok": false}) or the exchange failed
inline constexpr int kCtlExitUsage = 2;     ///< bad command line
inline constexpr int kCtlExitNoDaemon = 3;  ///< the daemon is not running / not reachable

/// One ctraccctl invocation, as parsed from the command line.
struct CtlInvocation {
  /// One of kCtlCommands (others: kCtlExitUsage).
  std::string command;
  /// More fields of the request ({"to": [...], "duration_s": 2} for move).
  nlohmann::json arguments = nlohmann::json::object();
  ControlClientOptions client;
  bool json = false;     ///< print the reply object as is (one line)
  std::string out_file;  ///< dump: write the CSV here instead of to `out`
  /// events: print the last this many, then (follow) every new one until the daemon ends.
  std::size_t last = 20;
  bool follow = false;
  /// events --follow: how often to ask, s.
  double follow_interval_s = 0.2;
  /// watch: how often to redraw, s; one screen without cursor movement (once); whether `out`
  /// is a terminal (the screen then takes the terminal's alternate screen and its width).
  double watch_interval_s = 0.1;
  bool once = false;
  bool terminal = false;
  /// subscribe: the push interval, s; events too; stop after this many samples (0: until the
  /// daemon ends).
  double subscribe_interval_s = 0.1;
  bool subscribe_events = true;
  std::size_t count = 0;
};

/// The commands ctraccctl knows, in the order of its help.
inline constexpr const char* kCtlCommands[] = {
    "status", "enable", "move",  "track", "play",   "hold", "teach", "disable",  "estop",
    "reset",  "reload", "stats", "dump",  "events", "sdo",  "watch", "subscribe"};

/// Runs one ctraccctl command: sends {"cmd": command}, prints the reply to `out` (status and
/// stats as text, or as JSON with `json`; dump as CSV), errors as one line on `err` prefixed
/// "ctraccctl: ". Returns the exit code. Never throws.
int run_ctl_command(const CtlInvocation& invocation, std::ostream& out, std::ostream& err);

}  // namespace ctracc::app
