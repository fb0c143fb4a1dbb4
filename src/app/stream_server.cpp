#include "ctracc/app/stream_server.hpp"

#include <fmt/format.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <vector>

#include "ctracc/app/daemon.hpp"
#include "ctracc/client/stream_protocol.hpp"

namespace ctracc::app {
namespace {

using Clock = std::chrono::steady_clock;
namespace wire = ctracc::client;

static_assert(
    static_cast<int>(DaemonState::kStreaming) == static_cast<int>(wire::ArmState::kStreaming) &&
        static_cast<int>(DaemonState::kTeach) == static_cast<int>(wire::ArmState::kTeach) &&
        static_cast<int>(DaemonState::kStopped) == static_cast<int>(wire::ArmState::kStopped) &&
        static_cast<int>(DaemonState::kFaulted) == static_cast<int>(wire::ArmState::kFaulted),
    "the wire's arm states are the daemon's (docs/STREAMING.md)");

std::string joint_label(const std::vector<std::string>& names, std::size_t j) {
  return j < names.size() ? names[j] : fmt::format("joint {}", j + 1);
}

// Why the loop ended a stream, in the words the client reads.
std::string end_text(const StreamView& s, const std::vector<std::string>& names) {
  const char* state = to_string(static_cast<DaemonState>(s.end_state));
  switch (s.end) {
    case StreamEnd::kNone:
      return "";
    case StreamEnd::kClientEnded:
      return "the client ended the stream";
    case StreamEnd::kServerRefused:
      return "refused";
    case StreamEnd::kTimeout:
      return fmt::format("no setpoint for {:.1f} ms (timeout {:.1f} ms): decelerating to hold",
                         s.end_value * 1e3, s.end_limit * 1e3);
    case StreamEnd::kLimits: {
      traj::LimitBreach b;
      b.joint = static_cast<std::size_t>(std::max(s.end_joint, 0));
      b.quantity = static_cast<traj::LimitBreach::Quantity>(s.end_quantity);
      b.value = s.end_value;
      b.limit = s.end_limit;
      b.t_s = s.end_t_s;
      return "the interpolated reference breaks a limit: " +
             traj::describe(b, joint_label(names, b.joint)) + " (of the interval)";
    }
    case StreamEnd::kStartTooFar:
      return fmt::format(
          "the first setpoint is {:.6g} rad from the held position on {} "
          "(streaming.start_tolerance_rad: {:g})",
          s.end_value, joint_label(names, static_cast<std::size_t>(std::max(s.end_joint, 0))),
          s.end_limit);
    case StreamEnd::kState:
      return fmt::format("a stream starts from holding; the daemon is {} (ctraccctl enable)",
                         state);
    case StreamEnd::kPreempted:
      return fmt::format("ended by the daemon: now {}", state);
    case StreamEnd::kQueueFull:
      return "more setpoints ahead of the reference than streaming.queue_records (does the "
             "client's clock run faster than the daemon's?)";
  }
  return "ended";
}

}  // namespace

// The one client that owns the stream, and what its next setpoint is checked against.
class StreamServer::Session {
 public:
  Session(int fd, std::uint64_t id, Daemon& daemon)
      : fd_(fd),
        id_(id),
        dof_(daemon.stream_channel()->dof()),
        limits_(daemon.stream_limits()),
        names_(daemon.joint_names()),
        record_(StreamChannel::record_size(dof_)),
        previous_q_(dof_, 0.0),
        previous_dq_(dof_, 0.0) {}
  ~Session() {
    // What the client sent and was not read yet goes first: a Unix socket closed with unread
    // data resets the connection, and the client would lose the last reply (the refusal).
    char discard[256];
    while (::recv(fd_, discard, sizeof discard, MSG_DONTWAIT) > 0) {
    }
    ::close(fd_);
  }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  int fd() const noexcept { return fd_; }
  std::uint64_t id() const noexcept { return id_; }
  const std::vector<std::string>& names() const noexcept { return names_; }
  bool started() const noexcept { return started_; }

  // Checks `s` and fills the loop's record; the reason on refusal, else empty.
  std::string prepare(const wire::Setpoint& s, double max_interval_s) {
    if (s.kind == wire::SetpointKind::kEnd) {
      fill_header(StreamRecordKind::kEnd, s.sequence, 0.0);
      return {};
    }
    if (s.q.size() != dof_)
      return fmt::format("the setpoint has {} joints; the arm has {}", s.q.size(), dof_);
    if (s.sequence == 0) return "sequence 0: a sequence starts at 1 or above";
    if (started_ && s.sequence <= last_sequence_)
      return fmt::format("sequence {} after {}: it must increase", s.sequence, last_sequence_);
    double h = 0.0;
    if (started_) {
      if (s.client_time_ns <= last_time_ns_)
        return fmt::format("client time {} ns after {} ns: it must increase", s.client_time_ns,
                           last_time_ns_);
      h = static_cast<double>(s.client_time_ns - last_time_ns_) * 1e-9;
      if (h > max_interval_s)
        return fmt::format(
            "{:.1f} ms since the previous setpoint, more than "
            "streaming.max_interval_s ({:.1f} ms)",
            h * 1e3, max_interval_s * 1e3);
    }
    fill_header(StreamRecordKind::kSample, s.sequence, h);
    double* q = record_.data() + StreamChannel::kHeader;
    double* dq = q + dof_;
    double* ddq = dq + dof_;
    for (std::size_t j = 0; j < dof_; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      const std::string name = joint_label(names_, j);
      if (!std::isfinite(s.q[j])) return fmt::format("{}: q is not finite", name);
      if (!(s.q[j] >= limits_.position_lower_rad[i] && s.q[j] <= limits_.position_upper_rad[i]))
        return fmt::format("{}: position {:.6g} rad outside [{:g}, {:g}] (the position limits)",
                           name, s.q[j], limits_.position_lower_rad[i],
                           limits_.position_upper_rad[i]);
      q[j] = s.q[j];
      // The sample's own derivatives, else backward differences (docs/STREAMING.md).
      const bool given_v = !s.dq.empty(), given_a = !s.ddq.empty();
      dq[j] = given_v ? s.dq[j] : (h > 0.0 ? (s.q[j] - previous_q_[j]) / h : 0.0);
      ddq[j] = given_a ? s.ddq[j] : (h > 0.0 ? (dq[j] - previous_dq_[j]) / h : 0.0);
      if (!std::isfinite(dq[j]) || !std::isfinite(ddq[j]))
        return fmt::format("{}: dq or ddq is not finite", name);
      if (std::abs(dq[j]) > limits_.max_velocity_rad_s[i])
        return fmt::format("{}: velocity {:.6g} rad/s ({}) beyond motion.max_velocity_rad_s {:g}",
                           name, dq[j], given_v ? "given" : "from the position step",
                           limits_.max_velocity_rad_s[i]);
      if (std::abs(ddq[j]) > limits_.max_acceleration_rad_s2[i])
        return fmt::format(
            "{}: acceleration {:.6g} rad/s² ({}) beyond motion.max_acceleration_rad_s2 {:g}", name,
            ddq[j], given_a ? "given" : "differenced", limits_.max_acceleration_rad_s2[i]);
    }
    if (!started_) {
      // The loop plans the first interval from rest: the stream starts at rest.
      std::fill(dq, dq + dof_, 0.0);
      std::fill(ddq, ddq + dof_, 0.0);
    }
    std::copy(q, q + dof_, previous_q_.begin());
    std::copy(dq, dq + dof_, previous_dq_.begin());
    started_ = true;
    last_sequence_ = s.sequence;
    last_time_ns_ = s.client_time_ns;
    return {};
  }

  // The record prepare() filled, or a kRefused one.
  const std::vector<double>& record() const noexcept { return record_; }
  void make_refusal() { fill_header(StreamRecordKind::kRefused, last_sequence_ + 1, 0.0); }

  // Messages queued for the loop and not answered yet, in order: a reply is due for each once
  // the loop has taken it (by this deadline).
  struct Pending {
    std::uint64_t sequence;
    Clock::time_point deadline;
  };
  std::deque<Pending> pending;

 private:
  void fill_header(StreamRecordKind kind, std::uint64_t sequence, double h) {
    record_[0] = static_cast<double>(kind);
    record_[1] = StreamChannel::bits(sequence);
    record_[2] = h;
    record_[3] = StreamChannel::bits(id_);
  }

  int fd_;
  std::uint64_t id_;
  std::size_t dof_;
  traj::ReferenceLimits limits_;  // as configured when the client connected
  std::vector<std::string> names_;
  std::vector<double> record_;
  std::vector<double> previous_q_, previous_dq_;
  bool started_ = false;
  std::uint64_t last_sequence_ = 0;
  std::int64_t last_time_ns_ = 0;
};

namespace {

void send_message(int fd, const wire::StateMessage& message) {
  std::vector<std::uint8_t> bytes;
  wire::encode(message, bytes);
  // MSG_NOSIGNAL: a client gone never raises SIGPIPE; MSG_DONTWAIT: a client that does not read
  // cannot stall the server (its reply is dropped; it is refused at its next setpoint anyway).
  [[maybe_unused]] const ssize_t n =
      ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

wire::StateMessage state_message(const LoopView& v, std::uint64_t session,
                                 wire::StreamStatus status, std::string reason) {
  wire::StateMessage m;
  m.status = status;
  m.state = static_cast<wire::ArmState>(v.state);
  m.applied_sequence = v.stream.session == session ? v.stream.applied_sequence : 0;
  m.tick = v.tick;
  m.loop_time_s = v.loop_time_s;
  m.fault_cause = static_cast<std::uint16_t>(v.fault.cause);
  m.fault_joint = static_cast<std::int16_t>(v.fault.joint);
  m.q.assign(v.q.data(), v.q.data() + v.q.size());
  m.dq.assign(v.dq.data(), v.dq.data() + v.dq.size());
  m.tau.assign(v.tau.data(), v.tau.data() + v.tau.size());
  m.qd.assign(v.qd.data(), v.qd.data() + v.qd.size());
  m.reason = std::move(reason);
  return m;
}

}  // namespace

StreamServer::StreamServer(Daemon& daemon, Options options)
    : daemon_(daemon),
      options_(std::move(options)),
      listener_("stream socket", options_.path, SOCK_SEQPACKET, options_.mode, 4) {
  if (daemon_.stream_channel() == nullptr)
    throw UnixListenerError("stream socket " + options_.path + ": streaming is not enabled");
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake_fd_ < 0)
    throw UnixListenerError("stream socket " + options_.path +
                            ": eventfd(): " + std::strerror(errno));
  thread_ = std::thread([this] { run(); });
}

StreamServer::~StreamServer() {
  if (thread_.joinable()) {
    const std::uint64_t one = 1;
    while (::write(wake_fd_, &one, sizeof one) < 0 && errno == EINTR) {
    }
    thread_.join();
  }
  ::close(wake_fd_);
}

StreamServerStats StreamServer::stats() const noexcept {
  StreamServerStats s;
  s.connections = connections_.load(std::memory_order_relaxed);
  s.busy_refusals = busy_refusals_.load(std::memory_order_relaxed);
  s.setpoints = setpoints_.load(std::memory_order_relaxed);
  s.refused_streams = refused_streams_.load(std::memory_order_relaxed);
  return s;
}

void StreamServer::run() noexcept {
  sigset_t all;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, nullptr);
  pthread_setname_np(pthread_self(), "ctracc-stream");
  StreamChannel& channel = *daemon_.stream_channel();
  const int notify_fd = channel.notify_fd();
  std::unique_ptr<Session> session;
  std::uint64_t next_id = 1;
  std::vector<std::uint8_t> buffer(std::size_t{64} * 1024);
  wire::Setpoint setpoint;
  const auto wait = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.loop_wait_s));

  // Ends the session: a refusal with `reason` (and the loop told, when it follows the stream).
  auto refuse = [&](const std::string& reason, bool tell_loop) {
    if (tell_loop && session->started()) {
      session->make_refusal();
      channel.ring().try_push(session->record());
    }
    refused_streams_.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn("ctraccd: stream {}: refused: {}", session->id(), reason);
    send_message(session->fd(), state_message(daemon_.view(), session->id(),
                                              wire::StreamStatus::kRefused, reason));
    session.reset();
  };

  const std::size_t max_pending = channel.ring().capacity();
  for (;;) {
    pollfd fds[4] = {
        {wake_fd_, POLLIN, 0}, {listener_.fd(), POLLIN, 0}, {notify_fd, POLLIN, 0}, {-1, 0, 0}};
    // A client may send ahead of the replies (they come in order): its messages are read while
    // fewer than the loop's queue are unanswered.
    if (session && session->pending.size() < max_pending) fds[3] = {session->fd(), POLLIN, 0};
    int timeout_ms = -1;
    if (session && !session->pending.empty()) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          session->pending.front().deadline - Clock::now());
      timeout_ms = static_cast<int>(std::clamp<std::int64_t>(left.count() + 1, 0, 1000));
    }
    if (::poll(fds, 4, timeout_ms) < 0 && errno != EINTR) {
      spdlog::error("ctraccd: stream socket: poll(): {}", std::strerror(errno));
      return;
    }
    if (fds[0].revents != 0) return;  // the destructor

    if (fds[2].revents & POLLIN) {
      std::uint64_t count = 0;
      [[maybe_unused]] const ssize_t n = ::read(notify_fd, &count, sizeof count);
    }
    if (session) {
      // What the loop made of the stream: the replies that are due, and an end it decided.
      const LoopView v = daemon_.view();
      const bool ours = v.stream.session == session->id();
      const bool ended = ours && !v.stream.active && v.stream.end != StreamEnd::kNone;
      std::deque<Session::Pending>& pending = session->pending;
      while (!pending.empty() && ours && v.stream.applied_sequence >= pending.front().sequence) {
        // The message that ended the stream gets the final reply below, not an active one.
        if (!ended || pending.front().sequence < v.stream.applied_sequence) {
          // Each reply names the setpoint it answers (several may be taken in one tick).
          wire::StateMessage reply =
              state_message(v, session->id(), wire::StreamStatus::kActive, "");
          reply.applied_sequence = pending.front().sequence;
          send_message(session->fd(), reply);
        }
        pending.pop_front();
      }
      if (ended) {
        const std::string reason = end_text(v.stream, session->names());
        if (v.stream.end != StreamEnd::kClientEnded) {
          refuse(reason, false);
        } else {
          send_message(session->fd(),
                       state_message(v, session->id(), wire::StreamStatus::kRefused, reason));
          session.reset();
        }
      } else if (!pending.empty() && Clock::now() >= pending.front().deadline) {
        refuse(fmt::format("the loop did not take the setpoint within {:.0f} ms (the daemon is "
                           "{})",
                           options_.loop_wait_s * 1e3, to_string(v.state)),
               true);
      }
    }

    if (fds[1].revents & POLLIN) {
      const int fd = ::accept4(listener_.fd(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd >= 0) {
        if (session) {
          busy_refusals_.fetch_add(1, std::memory_order_relaxed);
          send_message(fd, state_message(daemon_.view(), 0, wire::StreamStatus::kRefused,
                                         fmt::format("another client owns the stream (stream {})",
                                                     session->id())));
          ::close(fd);
        } else {
          try {
            session = std::make_unique<Session>(fd, next_id++, daemon_);
          } catch (const std::exception& e) {
            spdlog::error("ctraccd: stream socket: {}", e.what());
            ::close(fd);
          }
          if (session) {
            connections_.fetch_add(1, std::memory_order_relaxed);
            send_message(session->fd(), state_message(daemon_.view(), session->id(),
                                                      wire::StreamStatus::kWaiting, ""));
          }
        }
      }
    }

    // Every message the client has queued (up to the loop's queue), each checked and passed on.
    for (int read = 0; session && (fds[3].revents & (POLLIN | POLLHUP | POLLERR)) &&
                       session->pending.size() < max_pending && read < 256;
         ++read) {
      const ssize_t n =
          ::recv(session->fd(), buffer.data(), buffer.size(), MSG_TRUNC | MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) break;
      if (n <= 0) {
        // The client has gone: the arm decelerates to hold as for an end message.
        if (session->started()) {
          session->make_refusal();
          std::vector<double> end = session->record();
          end[0] = static_cast<double>(StreamRecordKind::kEnd);
          channel.ring().try_push(end);
        }
        session.reset();
        break;
      }
      if (static_cast<std::size_t>(n) > buffer.size()) {
        refuse(fmt::format("a message of {} bytes (at most {})", n, buffer.size()), true);
        break;
      }
      const std::string bad = wire::decode(
          std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)), setpoint);
      if (!bad.empty()) {
        refuse("not a setpoint: " + bad, true);
        break;
      }
      if (const std::string problem = session->prepare(setpoint, options_.max_interval_s);
          !problem.empty()) {
        refuse(fmt::format("setpoint {}: {}", setpoint.sequence, problem), true);
        break;
      }
      if (!channel.ring().try_push(session->record())) {
        refuse("the loop is not taking setpoints (its queue is full)", true);
        break;
      }
      setpoints_.fetch_add(1, std::memory_order_relaxed);
      session->pending.push_back({setpoint.sequence, Clock::now() + wait});
    }
  }
}

}  // namespace ctracc::app
