#include "ctracc/app/control_client.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <thread>
#include <utility>

#include "ctracc/app/status_text.hpp"
#include "ctracc/app/watch_view.hpp"

namespace ctracc::app {
namespace {

using Clock = std::chrono::steady_clock;

Clock::time_point deadline_after(double timeout_s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(std::min(timeout_s, 1e7)));
}

// Waits for `events` on fd until the deadline; false on timeout.
bool wait_for(int fd, short events, Clock::time_point deadline) {
  for (;;) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return false;
    pollfd p{fd, events, 0};
    const int n = ::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left, 60'000)));
    if (n > 0) return true;
    if (n < 0 && errno != EINTR) return true;  // let the following call report the error
  }
}

std::string connect_error(const std::string& path, int error, double timeout_s) {
  switch (error) {
    case ENOENT:
      return fmt::format("ctraccd is not running: no control socket at {}", path);
    case ECONNREFUSED:
      return fmt::format(
          "ctraccd is not running: nobody is listening on {} (a stale socket, or not a socket)",
          path);
    case EACCES:
    case EPERM:
      return fmt::format(
          "permission denied on the control socket {}: use the daemon's group (ctracc) or root",
          path);
    case EAGAIN:
    case ETIMEDOUT:
      return fmt::format("ctraccd does not accept connections on {} (waited {} s)", path,
                         timeout_s);
    case ENOTDIR:
      return fmt::format("ctraccd is not running: a component of {} is not a directory", path);
    default:
      return fmt::format("cannot connect to the control socket {}: {}", path, std::strerror(error));
  }
}

// One request on a new connection; again, on another, while the daemon answers "retry": true
// (it closed the connection to make room before reading the request: nothing was executed), up
// to 5 times within the timeout. An estop must get through while other clients hold the slots.
nlohmann::json request_with_retry(const ControlClientOptions& options,
                                  const nlohmann::json& request) {
  const auto deadline = deadline_after(options.timeout_s);
  for (int attempt = 1;; ++attempt) {
    ControlClient client(options);
    nlohmann::json reply = client.request(request);
    const auto retry = reply.find("retry");
    const bool again = !reply["ok"].get<bool>() && retry != reply.end() && retry->is_boolean() &&
                       retry->get<bool>();
    if (!again || attempt == 5 || Clock::now() >= deadline) return reply;
    std::this_thread::sleep_for(std::chrono::milliseconds(5 * attempt));
  }
}

}  // namespace

ControlClient::ControlClient(Options options) : options_(std::move(options)) {
  const std::string& path = options_.socket_path;
  if (path.empty()) throw ControlConnectError("the control socket path is empty");
  sockaddr_un address{};
  if (path.size() >= sizeof address.sun_path) {
    throw ControlConnectError(fmt::format("the control socket path {} is longer than {} bytes",
                                          path, sizeof address.sun_path - 1));
  }
  if (!(options_.timeout_s > 0.0)) throw ControlConnectError("the timeout must be positive");
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, path.data(), path.size());
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw ControlConnectError(fmt::format("socket(): {}", std::strerror(errno)));
  // A Unix-domain connect blocks only while the server's backlog is full; SO_SNDTIMEO bounds it.
  timeval tv{};
  const double t = std::min(options_.timeout_s, 1e6);
  tv.tv_sec = static_cast<time_t>(t);
  tv.tv_usec = static_cast<suseconds_t>((t - std::floor(t)) * 1e6);
  ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  int result = 0;
  do {
    result = ::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  } while (result != 0 && errno == EINTR);
  if (result != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw ControlConnectError(connect_error(path, error, options_.timeout_s));
  }
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

ControlClient::~ControlClient() {
  if (fd_ >= 0) ::close(fd_);
}

nlohmann::json ControlClient::request(const nlohmann::json& request) {
  const std::string line =
      request.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  const auto deadline = deadline_after(options_.timeout_s);
  const std::string timeout_text = fmt::format("no reply from ctraccd on {} within {} s",
                                               options_.socket_path, options_.timeout_s);

  std::size_t sent = 0;
  while (sent < line.size()) {
    const ssize_t n = ::send(fd_, line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      if (!wait_for(fd_, POLLOUT, deadline)) throw ControlClientError(timeout_text);
    } else if (n < 0 && (errno == EPIPE || errno == ECONNRESET)) {
      // The daemon closed the connection: what it said before closing (e.g. "too many
      // clients") is still to be read, and is the answer, rather than "Broken pipe".
      break;
    } else {
      throw ControlClientError(fmt::format("sending to ctraccd on {} failed: {}",
                                           options_.socket_path, std::strerror(errno)));
    }
  }
  const bool request_sent = sent == line.size();
  const std::string reply_line = read_line(deadline, timeout_text, [&] {
    return std::string(!request_sent ? "ctraccd closed the connection before the request was sent"
                       : pending_.empty()
                           ? "ctraccd closed the connection without a reply"
                           : "ctraccd closed the connection in the middle of a reply");
  });
  nlohmann::json reply;
  try {
    reply = nlohmann::json::parse(reply_line);
  } catch (const nlohmann::json::parse_error& e) {
    throw ControlClientError(std::string("malformed reply from ctraccd: ") + e.what());
  }
  if (!reply.is_object() || !reply.contains("ok") || !reply["ok"].is_boolean()) {
    throw ControlClientError("malformed reply from ctraccd: not an object with a boolean \"ok\"");
  }
  return reply;
}

std::string ControlClient::read_line(std::chrono::steady_clock::time_point deadline,
                                     const std::string& timeout_text,
                                     const std::function<std::string()>& closed_text) {
  std::size_t scanned = 0;
  for (;;) {
    const auto newline = pending_.find('\n', scanned);
    if (newline != std::string::npos) {
      std::string line = pending_.substr(0, newline);
      pending_.erase(0, newline + 1);
      return line;
    }
    scanned = pending_.size();
    if (pending_.size() > options_.max_reply_bytes) {
      throw ControlClientError(
          fmt::format("the reply from ctraccd is longer than {} bytes", options_.max_reply_bytes));
    }
    char buffer[65536];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n > 0) {
      pending_.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || (n < 0 && errno == ECONNRESET)) {
      throw ControlClientError(closed_text());
    } else if (errno == EINTR) {
      continue;
    } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
      if (!wait_for(fd_, POLLIN, deadline)) throw ControlClientError(timeout_text);
    } else {
      throw ControlClientError(fmt::format("reading from ctraccd on {} failed: {}",
                                           options_.socket_path, std::strerror(errno)));
    }
  }
}

nlohmann::json ControlClient::next_message(double timeout_s) {
  const std::string line = read_line(
      deadline_after(timeout_s),
      fmt::format("nothing from ctraccd on {} within {} s", options_.socket_path, timeout_s),
      [] { return std::string(kClosedText); });
  nlohmann::json message = nlohmann::json::parse(line, nullptr, false);
  if (!message.is_object())
    throw ControlClientError("malformed line from ctraccd: not a JSON object");
  return message;
}

namespace {

// `ctraccctl subscribe [--interval S] [--no-events] [--count N]`: the subscription's lines as
// the daemon sends them (JSON, one a line), until the daemon ends or N samples.
int run_subscribe(const CtlInvocation& invocation, std::ostream& out, std::ostream& err) {
  std::unique_ptr<ControlClient> client;
  try {
    client = std::make_unique<ControlClient>(invocation.client);
  } catch (const ControlConnectError& e) {
    err << "ctraccctl: " << e.what() << '\n';
    return kCtlExitNoDaemon;
  }
  const nlohmann::json reply = client->request({{"cmd", "subscribe"},
                                                {"interval_s", invocation.subscribe_interval_s},
                                                {"events", invocation.subscribe_events}});
  if (!reply.value("ok", false)) {
    err << "ctraccctl: subscribe: " << reply.value("error", std::string("refused")) << '\n';
    return kCtlExitFailed;
  }
  // A push is due every interval; several missed in a row mean the daemon has stalled.
  const double timeout = std::max(5.0, 10.0 * invocation.subscribe_interval_s);
  std::size_t samples = 0;
  for (;;) {
    nlohmann::json message;
    try {
      message = client->next_message(timeout);
    } catch (const ControlClientError& e) {
      if (std::string(e.what()) == ControlClient::kClosedText) return kCtlExitOk;
      err << "ctraccctl: subscribe: " << e.what() << '\n';
      return kCtlExitFailed;
    }
    out << message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    out.flush();
    if (message.contains("sample") && ++samples == invocation.count) return kCtlExitOk;
  }
}

// `ctraccctl events [--last N] [--follow]`: one line per event, "TIME EVENT: MESSAGE".
int run_events(const CtlInvocation& invocation, std::ostream& out, std::ostream& err) {
  std::uint64_t after = 0;
  bool first = true;
  for (;;) {
    nlohmann::json reply;
    try {
      reply = request_with_retry(invocation.client,
                                 {{"cmd", "events"}, {"after", after}, {"max", 10000}});
    } catch (const ControlConnectError& e) {
      if (!first) return kCtlExitOk;  // followed until the daemon ended
      err << "ctraccctl: " << e.what() << '\n';
      return kCtlExitNoDaemon;
    }
    if (!reply.value("ok", false)) {
      err << "ctraccctl: events: " << reply.value("error", std::string("refused")) << '\n';
      return kCtlExitFailed;
    }
    const nlohmann::json& events = reply["events"];
    std::size_t skip = 0;
    if (first && events.size() > invocation.last) skip = events.size() - invocation.last;
    for (std::size_t k = 0; k < events.size(); ++k) {
      const nlohmann::json& e = events[k];
      after = std::max(after, e.value("sequence", std::uint64_t{0}));
      if (k < skip) continue;
      if (invocation.json) {
        out << e.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
      } else {
        out << e.value("time", std::string()) << ' ' << e.value("event", std::string()) << ": "
            << e.value("message", std::string()) << '\n';
      }
    }
    out.flush();
    first = false;
    if (!invocation.follow) return kCtlExitOk;
    std::this_thread::sleep_for(std::chrono::duration<double>(invocation.follow_interval_s));
  }
}

// Set by SIGINT, SIGTERM and SIGHUP while watch runs: it then restores the terminal and ends.
volatile std::sig_atomic_t g_watch_stop = 0;

extern "C" void watch_stop_handler(int) {
  g_watch_stop = 1;
}

// The handlers of watch for as long as it runs (no SA_RESTART: a sleeping poll wakes up), and
// the terminal's alternate screen and cursor given back whichever way it ends.
class WatchSession {
 public:
  WatchSession(std::ostream& out, bool terminal) : out_(out), terminal_(terminal) {
    g_watch_stop = 0;
    struct sigaction action {};
    action.sa_handler = watch_stop_handler;
    sigemptyset(&action.sa_mask);
    for (std::size_t i = 0; i < std::size(kSignals); ++i)
      sigaction(kSignals[i], &action, &previous_[i]);
    // DEC private modes 1049 (alternate screen) and 25 (cursor), as xterm and tmux have them.
    if (terminal_) out_ << "\x1b[?1049h\x1b[?25l" << std::flush;
  }
  ~WatchSession() {
    if (terminal_) out_ << "\x1b[?25h\x1b[?1049l" << std::flush;
    for (std::size_t i = 0; i < std::size(kSignals); ++i)
      sigaction(kSignals[i], &previous_[i], nullptr);
  }
  WatchSession(const WatchSession&) = delete;
  WatchSession& operator=(const WatchSession&) = delete;

  // Sleeps up to `seconds`, less when a stop signal arrives; false once one has.
  bool sleep(double seconds) const {
    const Clock::time_point until = deadline_after(seconds);
    while (g_watch_stop == 0) {
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(until - Clock::now()).count();
      if (left <= 0) break;
      ::poll(nullptr, 0, static_cast<int>(std::min<std::int64_t>(left, 1000)));
    }
    return g_watch_stop == 0;
  }

 private:
  static constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};
  std::ostream& out_;
  bool terminal_;
  struct sigaction previous_[std::size(kSignals)]{};
};

// The terminal's width (columns), or 100 for anything else.
std::size_t terminal_width(bool terminal) {
  winsize size{};
  if (terminal && ::ioctl(STDOUT_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 0)
    return size.ws_col;
  return 100;
}

// `ctraccctl watch [--interval S] [--once]`: the status as one screen (watch_view.hpp), redrawn
// every interval until Ctrl-C; the daemon going away shows as a banner, and watch keeps trying.
int run_watch(const CtlInvocation& invocation, std::ostream& out, std::ostream& err) {
  WatchSession session(out, invocation.terminal && !invocation.once);
  std::optional<ControlClient> client;
  do {
    WatchViewOptions view;
    view.width = terminal_width(invocation.terminal);
    view.color = invocation.terminal;
    std::string screen;
    try {
      if (!client) client.emplace(invocation.client);
      const nlohmann::json reply = client->request({{"cmd", "status"}});
      if (!reply.value("ok", false)) {
        err << "ctraccctl: watch: status: " << reply.value("error", std::string("refused")) << '\n';
        return kCtlExitFailed;
      }
      screen = render_watch(reply, view);
    } catch (const ControlClientError& e) {
      client.reset();  // connect again on the next round
      if (invocation.once) {
        err << "ctraccctl: " << e.what() << '\n';
        return dynamic_cast<const ControlConnectError*>(&e) != nullptr ? kCtlExitNoDaemon
                                                                       : kCtlExitFailed;
      }
      screen = render_watch_unreachable(e.what(), view);
    }
    if (invocation.once) {
      out << screen << std::flush;
      return kCtlExitOk;
    }
    // Home, then every line cleared to its end, then the rest of the screen (ECMA-48 CUP, EL,
    // ED): a redraw without the flicker of clearing first.
    std::string frame = invocation.terminal ? "\x1b[H" : "";
    for (std::size_t start = 0; start < screen.size();) {
      std::size_t end = screen.find('\n', start);
      if (end == std::string::npos) end = screen.size();  // a last line without its newline
      frame.append(screen, start, end - start);
      frame += invocation.terminal ? "\x1b[K\n" : "\n";
      start = end + 1;
    }
    if (invocation.terminal) frame += "\x1b[J";
    out << frame << std::flush;
  } while (session.sleep(invocation.watch_interval_s));
  return kCtlExitOk;
}

}  // namespace

int run_ctl_command(const CtlInvocation& invocation, std::ostream& out, std::ostream& err) {
  const std::string& command = invocation.command;
  if (std::find(std::begin(kCtlCommands), std::end(kCtlCommands), command) ==
      std::end(kCtlCommands)) {
    err << "ctraccctl: unknown command '" << command << "'\n";
    return kCtlExitUsage;
  }
  if (!invocation.out_file.empty() && command != "dump") {
    err << "ctraccctl: --out is an option of dump only\n";
    return kCtlExitUsage;
  }
  if (command == "watch") {
    try {
      return run_watch(invocation, out, err);
    } catch (const std::exception& e) {
      err << "ctraccctl: watch: " << e.what() << '\n';
      return kCtlExitFailed;
    }
  }
  if (command == "subscribe") {
    try {
      return run_subscribe(invocation, out, err);
    } catch (const std::exception& e) {
      err << "ctraccctl: subscribe: " << e.what() << '\n';
      return kCtlExitFailed;
    }
  }
  if (command == "events") {
    try {
      return run_events(invocation, out, err);
    } catch (const std::exception& e) {
      err << "ctraccctl: events: " << e.what() << '\n';
      return kCtlExitFailed;
    }
  }
  try {
    nlohmann::json request = invocation.arguments;
    request["cmd"] = command;
    const nlohmann::json reply = request_with_retry(invocation.client, request);
    if (invocation.json)
      out << reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    if (!reply["ok"].get<bool>()) {
      const auto error = reply.find("error");
      err << "ctraccctl: " << command << ": "
          << (error != reply.end() && error->is_string() ? error->get<std::string>()
                                                         : std::string("refused (no reason given)"))
          << '\n';
      return kCtlExitFailed;
    }
    if (invocation.json) return kCtlExitOk;
    if (command == "status" || command == "stats") {
      out << render_status(reply);
    } else if (command == "dump") {
      if (invocation.out_file.empty()) {
        write_dump_csv(reply, out);
      } else {
        std::ofstream file(invocation.out_file, std::ios::out | std::ios::trunc);
        if (!file) {
          err << "ctraccctl: dump: cannot write " << invocation.out_file << ": "
              << std::strerror(errno) << '\n';
          return kCtlExitFailed;
        }
        const std::size_t rows = write_dump_csv(reply, file);
        file.close();
        if (!file) {
          err << "ctraccctl: dump: writing " << invocation.out_file << " failed\n";
          return kCtlExitFailed;
        }
        const nlohmann::json fault = reply.contains("fault") ? reply["fault"] : nlohmann::json();
        out << "wrote " << rows << " post-mortem records (fault: " << describe_fault(fault)
            << ") to " << invocation.out_file << '\n';
      }
    } else {
      out << render_command_reply(command, reply) << '\n';
    }
    return kCtlExitOk;
  } catch (const ControlConnectError& e) {
    err << "ctraccctl: " << e.what() << '\n';
    return kCtlExitNoDaemon;
  } catch (const std::exception& e) {
    err << "ctraccctl: " << command << ": " << e.what() << '\n';
    return kCtlExitFailed;
  }
}

}  // namespace ctracc::app
