#include "ctracc/app/control_socket_server.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <utility>
#include <vector>

#include "ctracc/app/file_descriptor.hpp"
#include "ctracc/app/unix_listener.hpp"
#include "ctracc/common/errno_text.hpp"

namespace ctracc::app {
namespace {

using Clock = std::chrono::steady_clock;

std::string error_line(const std::string& message) {
  nlohmann::json reply = {{"ok", false}, {"error", message}};
  return reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// An error whose request was not executed: "retry": true tells a client that sending it again
// on a new connection is safe (docs/PROTOCOLS.md, "Control socket").
std::string error_line_with_retry(const std::string& message) {
  nlohmann::json reply = {{"ok", false}, {"error", message}, {"retry", true}};
  return reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// nlohmann's messages start with "[json.exception.parse_error.101] "; the rest says where.
std::string parse_error_text(const char* what) {
  std::string_view text(what);
  if (!text.empty() && text.front() == '[') {
    const auto end = text.find("] ");
    if (end != std::string_view::npos) text.remove_prefix(end + 2);
  }
  return std::string(text);
}

struct Client {
  explicit Client(int descriptor) : fd(descriptor) {
    // Who connected, for the event log (docs/OPERATIONS.md, "Events").
    ucred cred{};
    socklen_t size = sizeof cred;
    if (::getsockopt(descriptor, SOL_SOCKET, SO_PEERCRED, &cred, &size) == 0) {
      peer = {{"uid", cred.uid}, {"pid", cred.pid}};
    } else {
      peer = nlohmann::json::object();
    }
  }
  FileDescriptor fd;
  nlohmann::json peer;
  std::string in;           // received bytes not yet answered
  std::size_t scanned = 0;  // bytes of `in` known to hold no newline
  std::string out;          // reply bytes not yet sent
  std::size_t out_sent = 0;
  Clock::time_point deadline;  // idle_timeout_s from the last progress
  bool peer_closed = false;    // read returned 0: answer complete lines, then close
  bool close_after_write = false;
  bool dead = false;
  // A subscription (ControlHandler::subscription_lines): its cursor and the next push.
  std::optional<SubscriptionCursor> subscription;
  Clock::time_point next_push;
};

}  // namespace

std::string control_reply_line(ControlHandler& handler, const std::string& line, bool& malformed,
                               const nlohmann::json* peer,
                               std::optional<SubscriptionCursor>* subscription) {
  malformed = true;
  try {
    nlohmann::json request;
    try {
      request = nlohmann::json::parse(line);
    } catch (const nlohmann::json::parse_error& e) {
      return error_line("request is not JSON: " + parse_error_text(e.what()));
    } catch (const nlohmann::json::out_of_range& e) {
      // A number beyond double (1e400) is valid JSON text that nlohmann refuses with its own
      // exception type: the request is refused as malformed, not as an internal error.
      return error_line("request is not JSON: " + parse_error_text(e.what()));
    }
    if (!request.is_object()) {
      return error_line(std::string("request is not a JSON object but ") + request.type_name());
    }
    const auto cmd = request.find("cmd");
    if (cmd == request.end()) return error_line("request has no \"cmd\"");
    if (!cmd->is_string()) return error_line("request \"cmd\" is not a string");
    malformed = false;
    if (peer != nullptr) {
      request["peer"] = *peer;
    } else {
      request.erase("peer");  // only the server knows who the peer is
    }
    nlohmann::json reply = handler.handle(request);
    const auto ok = reply.is_object() ? reply.find("ok") : reply.end();
    if (!reply.is_object() || ok == reply.end() || !ok->is_boolean()) {
      return error_line("internal error: the daemon's reply to \"" + cmd->get<std::string>() +
                        "\" has no boolean \"ok\"");
    }
    if (subscription != nullptr && ok->get<bool>() && reply.value("subscribed", false)) {
      SubscriptionCursor cursor;
      cursor.interval_s = reply.value("interval_s", cursor.interval_s);
      cursor.events = reply.value("events", cursor.events);
      cursor.after_event = reply.value("after", std::uint64_t{0});
      *subscription = cursor;
    }
    return reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  } catch (const std::exception& e) {
    return error_line(std::string("internal error: ") + e.what());
  } catch (...) {
    return error_line("internal error");
  }
}

ControlSocketServer::ControlSocketServer(ControlHandler& handler, Options options)
    : handler_(handler), options_(std::move(options)) {}

ControlSocketServer::~ControlSocketServer() {
  stop();
}

void ControlSocketServer::start() {
  if (running()) throw std::logic_error("ControlSocketServer::start: already running");
  const std::string& path = options_.path;
  if (options_.max_clients == 0) throw ControlSocketError("control socket: max_clients is 0");
  if (options_.max_line_bytes == 0) throw ControlSocketError("control socket: max_line_bytes is 0");
  if (!(options_.idle_timeout_s > 0.0) || !std::isfinite(options_.idle_timeout_s)) {
    throw ControlSocketError("control socket: idle_timeout_s must be positive and finite");
  }
  std::unique_ptr<UnixListener> listener;
  try {
    const int backlog = static_cast<int>(std::clamp<std::size_t>(options_.max_clients, 16, 512));
    listener =
        std::make_unique<UnixListener>("control socket", path, SOCK_STREAM, options_.mode, backlog);
  } catch (const UnixListenerError& e) {
    throw ControlSocketError(e.what());
  }
  auto fail = [&](const std::string& what, int error) {
    throw ControlSocketError("control socket " + path + ": " + what + ": " +
                             common::errno_text(error));
  };
  FileDescriptor wake(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (wake.get() < 0) fail("eventfd()", errno);

  listener_ = std::move(listener);
  listen_fd_ = listener_->fd();
  wake_fd_ = wake.release();
  try {
    thread_ = std::thread([this] { run(); });
  } catch (const std::system_error& e) {
    listener_.reset();
    ::close(wake_fd_);
    listen_fd_ = wake_fd_ = -1;
    throw ControlSocketError("control socket " + path + ": cannot start its thread: " + e.what());
  }
}

void ControlSocketServer::stop() noexcept {
  if (thread_.joinable()) {
    const std::uint64_t one = 1;
    while (::write(wake_fd_, &one, sizeof one) < 0 && errno == EINTR) {
    }
    thread_.join();
  }
  listener_.reset();  // closes it and removes its file (only if still ours)
  listen_fd_ = -1;
  if (wake_fd_ >= 0) {
    ::close(wake_fd_);
    wake_fd_ = -1;
  }
}

ControlSocketStats ControlSocketServer::stats() const noexcept {
  ControlSocketStats s;
  s.connections = connections_.load(std::memory_order_relaxed);
  s.rejected_clients = rejected_clients_.load(std::memory_order_relaxed);
  s.requests = requests_.load(std::memory_order_relaxed);
  s.malformed = malformed_.load(std::memory_order_relaxed);
  s.oversized = oversized_.load(std::memory_order_relaxed);
  s.timeouts = timeouts_.load(std::memory_order_relaxed);
  return s;
}

void ControlSocketServer::run() noexcept {
  // Signals belong to the daemon's main thread, whatever mask this thread inherited.
  sigset_t all;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, nullptr);
  pthread_setname_np(pthread_self(), "ctracc-control");

  const auto idle = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.idle_timeout_s));
  const std::size_t max_line = options_.max_line_bytes;
  std::vector<std::unique_ptr<Client>> clients;
  std::vector<pollfd> fds;
  char buffer[16384];

  // Sends what is pending without blocking; false when the connection is broken.
  auto flush = [&](Client& c, Clock::time_point now) {
    while (c.out_sent < c.out.size()) {
      const ssize_t n = ::send(c.fd.get(), c.out.data() + c.out_sent, c.out.size() - c.out_sent,
                               MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        c.out_sent += static_cast<std::size_t>(n);
        c.deadline = now + idle;
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
      return false;
    }
    c.out.clear();
    c.out_sent = 0;
    return true;
  };

  // Answers the next complete line, if any and if no reply is still pending (one reply in
  // flight per client bounds the memory a client that does not read can tie up).
  auto answer = [&](Client& c, Clock::time_point now) {
    while (c.out.empty() && !c.close_after_write) {
      const auto newline = c.in.find('\n', c.scanned);
      if (newline == std::string::npos) {
        c.scanned = c.in.size();
        if (c.in.size() > max_line) {
          c.out = error_line("request line longer than " + std::to_string(max_line) + " bytes");
          c.out += '\n';
          c.close_after_write = true;
          c.in.clear();
          c.scanned = 0;
          oversized_.fetch_add(1, std::memory_order_relaxed);
        }
        return;
      }
      std::string line = c.in.substr(0, newline);
      c.in.erase(0, newline + 1);
      c.scanned = 0;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.size() > max_line) {
        c.out = error_line("request line longer than " + std::to_string(max_line) + " bytes");
        c.out += '\n';
        c.close_after_write = true;
        oversized_.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      bool malformed = false;
      std::optional<SubscriptionCursor> subscribed;
      c.out = control_reply_line(handler_, line, malformed, &c.peer, &subscribed);
      c.out += '\n';
      if (subscribed) {
        c.subscription = subscribed;
        c.next_push = now + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(subscribed->interval_s));
      }
      (malformed ? malformed_ : requests_).fetch_add(1, std::memory_order_relaxed);
      c.deadline = now + idle;
      if (!flush(c, now)) c.dead = true;
      if (c.dead) return;
    }
  };

  auto receive = [&](Client& c) {
    for (int rounds = 0; rounds < 4; ++rounds) {  // bounded: other clients get their turn
      const ssize_t n = ::recv(c.fd.get(), buffer, sizeof buffer, MSG_DONTWAIT);
      if (n > 0) {
        c.in.append(buffer, static_cast<std::size_t>(n));
        if (c.in.find('\n', c.scanned) != std::string::npos || c.in.size() > max_line) return;
        continue;
      }
      if (n == 0) {
        c.peer_closed = true;
        return;
      }
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) c.dead = true;
      return;
    }
  };

  // Answers what is complete; a client that closed its side (or that we close after an error
  // reply) is done once nothing is left to send.
  auto settle = [&](Client& c, Clock::time_point now) {
    if (c.dead) return;
    answer(c, now);
    if (!c.dead && c.out.empty() && (c.close_after_write || c.peer_closed)) c.dead = true;
  };

  auto reap = [&] {
    clients.erase(std::remove_if(clients.begin(), clients.end(),
                                 [](const std::unique_ptr<Client>& c) { return c->dead; }),
                  clients.end());
  };

  // At max_clients a new connection is never turned away (that locked the operator out: 16 idle
  // connections and `ctraccctl estop` got nothing): the connection that made no progress for
  // the longest (the oldest deadline: connected, or last answered, longest ago) is closed to
  // make room. What it already sent is answered first, so a request that arrived is never
  // dropped; then it is told why and closed.
  const std::string room_notice =
      error_line_with_retry("too many clients (" + std::to_string(options_.max_clients) +
                            " connected): this connection, the longest idle, is closed to make "
                            "room for a new one; try again") +
      "\n";
  auto evict_one = [&](Clock::time_point now) {
    Client* victim = nullptr;
    for (const auto& c : clients) {
      if (!c->dead && (victim == nullptr || c->deadline < victim->deadline)) victim = c.get();
    }
    if (victim == nullptr) return;
    Client& c = *victim;
    if (!c.peer_closed && c.out.empty()) receive(c);
    answer(c, now);
    if (!c.dead && c.out.empty()) {
      c.out = room_notice;
      flush(c, now);
    }
    c.dead = true;
    rejected_clients_.fetch_add(1, std::memory_order_relaxed);
  };

  for (;;) {
    const Clock::time_point now = Clock::now();
    fds.clear();
    fds.push_back({wake_fd_, POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    Clock::time_point next_deadline = Clock::time_point::max();
    for (const auto& c : clients) {
      short events = 0;
      if (!c->out.empty()) {
        events = POLLOUT;
      } else if (!c->peer_closed) {
        events = POLLIN;
      }
      fds.push_back({c->fd.get(), events, 0});
      next_deadline = std::min(next_deadline, c->deadline);
      if (c->subscription) next_deadline = std::min(next_deadline, c->next_push);
    }
    int timeout_ms = -1;
    if (next_deadline != Clock::time_point::max()) {
      const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next_deadline - now);
      timeout_ms = static_cast<int>(std::clamp<std::int64_t>(wait.count(), 0, 60'000));
    }
    const int ready = ::poll(fds.data(), fds.size(), timeout_ms);
    if (ready < 0 && errno != EINTR) break;  // cannot happen with valid descriptors
    if (fds[0].revents != 0) break;          // stop()

    const Clock::time_point after = Clock::now();
    if (ready > 0) {
      for (std::size_t i = 0; i < clients.size(); ++i) {
        Client& c = *clients[i];
        const short revents = fds[i + 2].revents;
        if (revents == 0) continue;
        if ((revents & (POLLNVAL | POLLERR)) != 0) {
          c.dead = true;
          continue;
        }
        // POLLHUP with a reply pending: the send fails (EPIPE) and the client goes.
        if ((revents & (POLLOUT | POLLHUP)) != 0 && !c.out.empty() && !flush(c, after)) {
          c.dead = true;
        }
        if ((revents & (POLLIN | POLLHUP)) != 0 && c.out.empty() && !c.dead) receive(c);
      }
    }

    for (auto& client : clients) {
      Client& c = *client;
      settle(c, after);
      if (c.dead) continue;
      if (c.subscription && after >= c.next_push) {
        // The next push; while the last one is still unread it is skipped, not queued: a
        // subscriber that does not read ties up one push of memory, then its idle timeout.
        const auto interval = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(c.subscription->interval_s));
        if (c.out.empty()) {
          c.out = handler_.subscription_lines(*c.subscription);
          if (!flush(c, after)) c.dead = true;
        } else {
          ++c.subscription->skipped;
        }
        c.next_push += interval;
        if (c.next_push < after) c.next_push = after + interval;  // no burst after a stall
        if (c.dead) continue;
      }
      if (after >= c.deadline) {
        if (c.out.empty()) {
          const std::string reply = error_line("idle timeout: no complete request within " +
                                               std::to_string(options_.idle_timeout_s) + " s") +
                                    "\n";
          [[maybe_unused]] const ssize_t sent =
              ::send(c.fd.get(), reply.data(), reply.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        }
        timeouts_.fetch_add(1, std::memory_order_relaxed);
        c.dead = true;
      }
    }
    // Reaped before accepting: a connection that closed in this round frees its slot for the
    // ones accepted below (reaped a round later, quick connect/request/close clients found the
    // server full).
    reap();

    if (ready > 0 && (fds[1].revents & POLLIN) != 0) {
      // At most max_clients per round, so that a flood of connections cannot keep the thread
      // from the clients it has.
      for (std::size_t k = 0; k < options_.max_clients; ++k) {
        const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) break;  // EAGAIN, or a connection that vanished before accept
        if (clients.size() >= options_.max_clients) {
          // Full: first look for connections closed since the poll (a quick client closes its
          // last connection just before it opens the next), then make room.
          for (auto& client : clients) {
            if (!client->peer_closed && client->out.empty() && !client->dead) receive(*client);
            settle(*client, after);
          }
          reap();
        }
        if (clients.size() >= options_.max_clients) {
          evict_one(after);
          reap();
        }
        clients.push_back(std::make_unique<Client>(fd));
        Client& c = *clients.back();
        c.deadline = after + idle;
        connections_.fetch_add(1, std::memory_order_relaxed);
        // A request sent right behind the connect (ctraccctl does) is answered now, before a
        // burst of connections behind it could make this one the longest idle.
        receive(c);
        settle(c, after);
        if (c.dead) clients.pop_back();
      }
    }
  }
  clients.clear();
}

}  // namespace ctracc::app
