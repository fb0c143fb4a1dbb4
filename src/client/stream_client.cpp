#include "ctracc/client/stream_client.hpp"

#include <fmt/format.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>
#include <utility>

namespace ctracc::client {
namespace {

using Clock = std::chrono::steady_clock;

// The largest state message is 40 + 32 * 64 + 240 = 2328 bytes; a datagram that does not fit in
// 64 KiB is not one of the daemon's, and MSG_TRUNC reports it rather than decoding a fragment.
constexpr std::size_t kReceiveBufferBytes = std::size_t{64} << 10;

std::int64_t monotonic_ns() noexcept {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

// poll(2)'s timeout for what is left until `deadline`: rounded up, so that a wait never ends
// before the deadline, and clamped to poll's int.
int poll_timeout_ms(Clock::time_point deadline) noexcept {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return static_cast<int>(std::clamp<std::chrono::milliseconds::rep>(left, 0, INT_MAX));
}

bool is_disconnect(int error) noexcept {
  return error == EPIPE || error == ECONNRESET || error == ENOTCONN;
}

const char* status_name(StreamStatus status) noexcept {
  switch (status) {
    case StreamStatus::kActive:
      return "active";
    case StreamStatus::kRefused:
      return "refused";
    case StreamStatus::kWaiting:
      return "waiting";
  }
  return "unknown";
}

}  // namespace

StreamClient::StreamClient(const std::string& socket_path, std::chrono::milliseconds timeout)
    : socket_path_(socket_path), timeout_(timeout), receive_buffer_(kReceiveBufferBytes) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (socket_path.empty()) throw StreamError("the stream socket path is empty");
  // sun_path holds the path and its terminating NUL; a longer path would be cut silently.
  if (socket_path.size() >= sizeof(address.sun_path))
    throw StreamError(fmt::format(
        "the stream socket path {} is {} bytes long; a Unix socket address holds at most {}",
        socket_path, socket_path.size(), sizeof(address.sun_path) - 1));
  std::memcpy(address.sun_path, socket_path.data(), socket_path.size());

  fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd_ < 0)
    throw StreamError(
        fmt::format("socket() for the stream socket {}: {}", socket_path, std::strerror(errno)));
  try {
    // connect(2) of a Unix stream or seqpacket socket waits while the listener's backlog is
    // full; SO_SNDTIMEO bounds that wait (it fails with EAGAIN). Sends use MSG_DONTWAIT and
    // poll, so the option changes nothing else.
    const auto ms = std::max<std::chrono::milliseconds::rep>(timeout.count(), 1);
    timeval limit{};
    limit.tv_sec = static_cast<time_t>(ms / 1000);
    limit.tv_usec = static_cast<suseconds_t>((ms % 1000) * 1000);
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &limit, sizeof limit);
    int result = 0;
    do {
      result = ::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address);
    } while (result != 0 && errno == EINTR);
    if (result != 0 && errno != EISCONN) {
      const int error = errno;
      if (error == EAGAIN)
        throw StreamTimeoutError(fmt::format(
            "cannot connect to the stream socket {} within {} ms: its backlog stays full",
            socket_path, timeout.count()));
      throw StreamError(fmt::format("cannot connect to the stream socket {}: {}", socket_path,
                                    std::strerror(error)));
    }

    // docs/STREAMING.md: the first message of a connection is `waiting`, or `refused` when
    // another client owns the stream.
    initial_state_ = receive();
    if (initial_state_.status == StreamStatus::kRefused)
      throw StreamRefusedError(fmt::format("the daemon at {} refused the stream: {}", socket_path,
                                           initial_state_.reason),
                               initial_state_.reason);
    if (initial_state_.status != StreamStatus::kWaiting)
      throw StreamError(
          fmt::format("the first message from {} has the status {} ({}), not 2 "
                      "(waiting)",
                      socket_path, static_cast<int>(initial_state_.status),
                      status_name(initial_state_.status)));
  } catch (...) {
    close();
    throw;
  }
}

StreamClient::~StreamClient() {
  close();
}

StreamClient::StreamClient(StreamClient&& other) noexcept
    : socket_path_(std::move(other.socket_path_)),
      timeout_(other.timeout_),
      fd_(std::exchange(other.fd_, -1)),
      sequence_(other.sequence_),
      initial_state_(std::move(other.initial_state_)),
      setpoint_(std::move(other.setpoint_)),
      send_buffer_(std::move(other.send_buffer_)),
      receive_buffer_(std::move(other.receive_buffer_)) {}

StreamClient& StreamClient::operator=(StreamClient&& other) noexcept {
  if (this != &other) {
    close();
    socket_path_ = std::move(other.socket_path_);
    timeout_ = other.timeout_;
    fd_ = std::exchange(other.fd_, -1);
    sequence_ = other.sequence_;
    initial_state_ = std::move(other.initial_state_);
    setpoint_ = std::move(other.setpoint_);
    send_buffer_ = std::move(other.send_buffer_);
    receive_buffer_ = std::move(other.receive_buffer_);
  }
  return *this;
}

void StreamClient::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void StreamClient::send(std::span<const double> q, std::span<const double> dq,
                        std::span<const double> ddq) {
  send(monotonic_ns(), q, dq, ddq);
}

void StreamClient::send(std::int64_t client_time_ns, std::span<const double> q,
                        std::span<const double> dq, std::span<const double> ddq) {
  setpoint_.kind = SetpointKind::kSetpoint;
  setpoint_.sequence = sequence_ + 1;
  setpoint_.client_time_ns = client_time_ns;
  // assign() keeps the capacity: after the first sample nothing here allocates.
  setpoint_.q.assign(q.begin(), q.end());
  setpoint_.dq.assign(dq.begin(), dq.end());
  setpoint_.ddq.assign(ddq.begin(), ddq.end());
  send_setpoint();
}

std::optional<StateMessage> StreamClient::receive_ready() {
  if (fd_ < 0) throw StreamClosedError(fmt::format("the stream to {} is closed", socket_path_));
  pollfd readable{fd_, POLLIN, 0};
  if (::poll(&readable, 1, 0) <= 0) return std::nullopt;
  return receive(std::chrono::milliseconds(0));
}

StateMessage StreamClient::exchange(std::span<const double> q, std::span<const double> dq,
                                    std::span<const double> ddq) {
  send(q, dq, ddq);
  return receive();
}

StateMessage StreamClient::end() {
  setpoint_.kind = SetpointKind::kEnd;
  setpoint_.sequence = sequence_ + 1;
  setpoint_.client_time_ns = monotonic_ns();
  setpoint_.q.clear();
  setpoint_.dq.clear();
  setpoint_.ddq.clear();
  send_setpoint();
  return receive();
}

void StreamClient::send_setpoint() {
  if (fd_ < 0) throw StreamClosedError(fmt::format("the stream to {} is closed", socket_path_));
  encode(setpoint_, send_buffer_);  // std::invalid_argument before anything is sent
  const auto deadline = Clock::now() + timeout_;
  for (;;) {
    // One datagram per message: a SEQPACKET send is whole or fails. MSG_NOSIGNAL: a daemon that
    // has gone is an EPIPE here, not a SIGPIPE that kills the application.
    const ssize_t sent =
        ::send(fd_, send_buffer_.data(), send_buffer_.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent >= 0) {
      if (static_cast<std::size_t>(sent) != send_buffer_.size())
        throw StreamError(fmt::format("a send to {} took {} of {} bytes", socket_path_, sent,
                                      send_buffer_.size()));
      sequence_ = setpoint_.sequence;
      return;
    }
    const int error = errno;
    if (error == EINTR) continue;
    if (is_disconnect(error)) {
      // The daemon ended the stream by itself (a timeout, a fault, another command) and said
      // why in a last message that is still queued here: that reason, not the broken pipe.
      // Replies not read yet come first (a client that sends ahead).
      StateMessage last;
      for (int unread = 0; unread < 1024; ++unread) {
        const ssize_t n = ::recv(fd_, receive_buffer_.data(), receive_buffer_.size(), MSG_DONTWAIT);
        if (n <= 0) break;
        if (decode(
                std::span<const std::uint8_t>(receive_buffer_.data(), static_cast<std::size_t>(n)),
                last)
                .empty() &&
            last.status == StreamStatus::kRefused)
          throw StreamRefusedError(
              fmt::format("the daemon ended the stream on {}: {}", socket_path_, last.reason),
              last.reason);
      }
      throw StreamClosedError(fmt::format("the daemon closed the stream socket {}: {}",
                                          socket_path_, std::strerror(error)));
    }
    if (error != EAGAIN && error != EWOULDBLOCK)
      throw StreamError(
          fmt::format("send to the stream socket {}: {}", socket_path_, std::strerror(error)));
    pollfd writable{fd_, POLLOUT, 0};
    const int ready = ::poll(&writable, 1, poll_timeout_ms(deadline));
    if (ready < 0 && errno != EINTR)
      throw StreamError(
          fmt::format("poll on the stream socket {}: {}", socket_path_, std::strerror(errno)));
    if (ready == 0)
      throw StreamTimeoutError(
          fmt::format("the stream socket {} stayed full for {} ms: the daemon does not read it",
                      socket_path_, timeout_.count()));
  }
}

StateMessage StreamClient::receive(std::optional<std::chrono::milliseconds> timeout) {
  if (fd_ < 0) throw StreamClosedError(fmt::format("the stream to {} is closed", socket_path_));
  const auto limit = timeout.value_or(timeout_);
  const auto deadline = Clock::now() + limit;
  for (;;) {
    pollfd readable{fd_, POLLIN, 0};
    const int ready = ::poll(&readable, 1, poll_timeout_ms(deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      throw StreamError(
          fmt::format("poll on the stream socket {}: {}", socket_path_, std::strerror(errno)));
    }
    if (ready == 0)
      throw StreamTimeoutError(fmt::format(
          "no state message from the stream socket {} within {} ms", socket_path_, limit.count()));
    iovec vector{receive_buffer_.data(), receive_buffer_.size()};
    msghdr header{};
    header.msg_iov = &vector;
    header.msg_iovlen = 1;
    const ssize_t received = ::recvmsg(fd_, &header, MSG_DONTWAIT);
    if (received < 0) {
      const int error = errno;
      if (error == EINTR || error == EAGAIN || error == EWOULDBLOCK) continue;
      if (is_disconnect(error))
        throw StreamClosedError(fmt::format("the daemon closed the stream socket {}: {}",
                                            socket_path_, std::strerror(error)));
      throw StreamError(
          fmt::format("recv from the stream socket {}: {}", socket_path_, std::strerror(error)));
    }
    // A SEQPACKET read of 0 bytes is the end of the connection (no valid message is empty).
    if (received == 0)
      throw StreamClosedError(
          fmt::format("the daemon closed the stream socket {} (end of file)", socket_path_));
    if ((header.msg_flags & MSG_TRUNC) != 0)
      throw StreamError(
          fmt::format("a datagram from the stream socket {} is longer than the {}-byte "
                      "receive buffer: not a state message",
                      socket_path_, receive_buffer_.size()));
    StateMessage state;
    const std::string why = decode(
        std::span<const std::uint8_t>(receive_buffer_.data(), static_cast<std::size_t>(received)),
        state);
    if (!why.empty())
      throw StreamError(fmt::format("the stream socket {} sent what is not a state message: {}",
                                    socket_path_, why));
    return state;
  }
}

}  // namespace ctracc::client
