#pragma once
// The daemon's control socket: a Unix-domain stream socket on which `ctraccctl` (or any client,
// e.g. `socat - UNIX-CONNECT:/run/ctracc/ctracc.sock`) sends newline-delimited JSON requests
// {"cmd": "status"} and reads one reply line per request (docs/OPERATIONS.md, "Control socket
// protocol"). The server runs on its own thread, never on the loop thread; a client that sends
// garbage, too long a line or nothing at all gets an error reply or is disconnected, and the
// daemon runs on.

#include <sys/types.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "ctracc/app/control_handler.hpp"
#include "ctracc/app/unix_listener.hpp"

namespace ctracc::app {

/// Where ctraccd listens and ctraccctl connects unless told otherwise (systemd's
/// RuntimeDirectory=ctracc creates /run/ctracc).
inline constexpr const char* kDefaultControlSocketPath = "/run/ctracc/ctracc.sock";

/// Thrown by ControlSocketServer::start(): the message names the socket path and the reason.
class ControlSocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ControlSocketServerOptions {
  std::string path = kDefaultControlSocketPath;
  /// Permission bits of the socket file (within 0777, set by bind(2) itself: never by a chmod
  /// that could follow a symbolic link); connecting needs write permission, so 0660 lets the
  /// daemon's user and group in.
  mode_t mode = 0660;
  /// Connections served at once. One more is always accepted: the connection idle the longest
  /// is closed to make room (after its complete requests are answered), with
  /// {"ok": false, "error": "too many clients ...", "retry": true}. Idle clients can never lock
  /// the operator out.
  std::size_t max_clients = 16;
  /// A request line longer than this (without its newline) gets an error reply and the client
  /// is disconnected.
  std::size_t max_line_bytes = std::size_t{64} * 1024;
  /// A client that does not complete a request line within this time after connecting or after
  /// its previous reply, or does not read a reply within this time, is disconnected.
  double idle_timeout_s = 30.0;
};

/// Counters of the server since start() (any thread may read them).
struct ControlSocketStats {
  std::uint64_t connections = 0;       ///< accepted and served
  std::uint64_t rejected_clients = 0;  ///< closed to make room: max_clients were connected
  std::uint64_t requests = 0;          ///< well-formed requests passed to the handler
  std::uint64_t malformed = 0;         ///< lines answered with an error without the handler
  std::uint64_t oversized = 0;         ///< lines over max_line_bytes (client disconnected)
  std::uint64_t timeouts = 0;          ///< clients disconnected by idle_timeout_s
};

/// The control socket server. Not real-time; start() and stop() from the daemon's main thread.
class ControlSocketServer {
 public:
  using Options = ControlSocketServerOptions;

  /// `handler` must outlive the server (or at least its stop()).
  ControlSocketServer(ControlHandler& handler, Options options);
  ~ControlSocketServer();  ///< stop()
  ControlSocketServer(const ControlSocketServer&) = delete;
  ControlSocketServer& operator=(const ControlSocketServer&) = delete;

  /// Creates the socket file (removing a stale one nobody listens on), sets its mode, listens
  /// and starts the server thread. Throws ControlSocketError when the path is too long, its
  /// directory is missing or not writable, another process is listening on it, it exists and is
  /// not a socket, or a system call fails. Throws std::logic_error when already running.
  void start();

  /// Stops the thread, closes every connection and removes the socket file (only if it is still
  /// the one start() created). Safe to call twice and without start().
  void stop() noexcept;

  bool running() const noexcept { return thread_.joinable(); }
  const Options& options() const noexcept { return options_; }
  ControlSocketStats stats() const noexcept;

 private:
  void run() noexcept;

  ControlHandler& handler_;
  Options options_;
  std::unique_ptr<UnixListener> listener_;
  int listen_fd_ = -1;  // listener_'s
  int wake_fd_ = -1;    // eventfd: stop() wakes the poll
  std::thread thread_;

  std::atomic<std::uint64_t> connections_{0};
  std::atomic<std::uint64_t> rejected_clients_{0};
  std::atomic<std::uint64_t> requests_{0};
  std::atomic<std::uint64_t> malformed_{0};
  std::atomic<std::uint64_t> oversized_{0};
  std::atomic<std::uint64_t> timeouts_{0};
};

/// The reply to one request line, as the server sends it (without the newline): parses the line,
/// refuses anything but a JSON object with a string "cmd", otherwise asks the handler. Sets
/// `malformed` when the handler was not asked. Never throws (a reply that cannot be serialised
/// becomes an error reply). Exposed for tests and for an in-process client.
/// `peer`, when given, is the client's {"uid", "pid"} as the kernel reports them (SO_PEERCRED):
/// the request reaches the handler with it as "peer", whatever the client wrote there.
/// `subscription`, when given, is set when the reply makes the connection a subscription
/// (ControlHandler::subscription_lines), with its interval and whether events come too.
std::string control_reply_line(ControlHandler& handler, const std::string& line, bool& malformed,
                               const nlohmann::json* peer = nullptr,
                               std::optional<SubscriptionCursor>* subscription = nullptr);

}  // namespace ctracc::app
