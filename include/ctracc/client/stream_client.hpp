#pragma once
// The application's end of the setpoint stream (docs/STREAMING.md): one connection to ctraccd's
// Unix SOCK_SEQPACKET stream socket, one datagram per message, encoded and decoded by
// stream_protocol.hpp (the same code the daemon uses, so that what one writes the other reads).
//
// A client plans from initial_state() (the `waiting` message every connection starts with),
// then calls send()/receive() or exchange() once per sample, and end() when done. The daemon
// answers every message with one state message, in order; a client may send ahead of the
// replies (docs/STREAMING.md, "The endpoint").
//
// No Eigen and nothing else of ctracc: an application links ctracc_client alone. Not for a
// real-time thread of the daemon: receive() returns a StateMessage by value (it allocates);
// send() does not allocate once its buffers have grown to the joint count.

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ctracc/client/stream_protocol.hpp"

namespace ctracc::client {

/// Any failure of the stream: the socket cannot be opened or reached (the message names the path
/// and the errno text), the daemon sent what is not a valid state message (the message gives
/// decode()'s reason), a datagram longer than the receive buffer. The subclasses below are the
/// failures an application handles differently.
class StreamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The daemon refused the connection: its first state message was `refused` (another client owns
/// the stream). reason() is the daemon's text. A refusal later in a stream is not thrown: it is
/// the status of the StateMessage that receive() returns (see there).
class StreamRefusedError : public StreamError {
 public:
  StreamRefusedError(const std::string& what, std::string reason)
      : StreamError(what), reason_(std::move(reason)) {}
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string reason_;
};

/// No reply within the timeout, or the socket stayed full for it (a daemon that stopped reading).
class StreamTimeoutError : public StreamError {
 public:
  using StreamError::StreamError;
};

/// The daemon closed the connection (end of file, EPIPE, ECONNRESET): it stopped, or it closed
/// the socket after a `refused` message (docs/STREAMING.md: "the socket closes after this
/// message").
class StreamClosedError : public StreamError {
 public:
  using StreamError::StreamError;
};

/// One connection to ctraccd's setpoint stream. Move-only; the destructor closes the socket,
/// which ends a stream in progress as an end message does (docs/STREAMING.md).
class StreamClient {
 public:
  /// Connects to `socket_path` and receives the first state message, within `timeout` each (it is
  /// also receive()'s default). Throws StreamError: a path longer than a Unix socket address
  /// holds, no socket there, nobody listening, no permission (naming the path and the errno
  /// text); StreamRefusedError when the first message is `refused`, with the daemon's reason;
  /// StreamTimeoutError, StreamClosedError.
  explicit StreamClient(const std::string& socket_path,
                        std::chrono::milliseconds timeout = std::chrono::milliseconds(1000));
  ~StreamClient();
  StreamClient(StreamClient&& other) noexcept;
  StreamClient& operator=(StreamClient&& other) noexcept;
  StreamClient(const StreamClient&) = delete;
  StreamClient& operator=(const StreamClient&) = delete;

  /// The `waiting` message the connection started with: the arm's state, measured position q
  /// and held reference qd. The first setpoint is planned from qd (it must lie within the
  /// daemon's start tolerance of it; q differs from qd by the holding error).
  const StateMessage& initial_state() const noexcept { return initial_state_; }

  /// Sends the next setpoint: sequence last_sequence() + 1 (the first is 1), client time
  /// CLOCK_MONOTONIC in ns. dq and ddq are optional (the daemon differences q when they are
  /// absent). Throws std::invalid_argument for sizes encode() refuses (nothing is sent, the
  /// sequence stays), StreamClosedError when the daemon is gone (never SIGPIPE),
  /// StreamTimeoutError when the socket stays full for the timeout. Does not wait for the reply.
  void send(std::span<const double> q, std::span<const double> dq = {},
            std::span<const double> ddq = {});
  /// The same with the client's own time stamp, ns (strictly increasing within a stream; any
  /// monotonic clock: the daemon uses only the differences). A client that samples its motion at
  /// fixed deadlines passes the deadline, so that the daemon interpolates over the intended
  /// intervals rather than over the scheduling jitter of the sends.
  void send(std::int64_t client_time_ns, std::span<const double> q, std::span<const double> dq = {},
            std::span<const double> ddq = {});

  /// The next state message, waiting at most `timeout` (nullopt: the constructor's). A `refused`
  /// status (a sample failed a check, the stream timed out, a move/hold/disable/fault ended it,
  /// or the reply to end()) is returned, not thrown: the message carries the arm's state and the
  /// reason, and the socket closes after it, so that the next send()/receive() throws
  /// StreamClosedError. Throws StreamTimeoutError, StreamClosedError, StreamError (a datagram
  /// that does not decode, with decode()'s reason; one longer than 64 KiB).
  StateMessage receive(std::optional<std::chrono::milliseconds> timeout = std::nullopt);

  /// A state message that has already arrived, or nullopt at once: for a client that sends
  /// ahead of the replies (at the loop's rate a lock-step client waits a tick for each reply).
  /// Throws as receive().
  std::optional<StateMessage> receive_ready();

  /// send(q, dq, ddq), then receive(): one sample in lockstep with its reply.
  StateMessage exchange(std::span<const double> q, std::span<const double> dq = {},
                        std::span<const double> ddq = {});

  /// Sends the end message (the next sequence, the current time) and returns the reply: the
  /// daemon decelerates the arm to hold and answers `refused` with "the client ended the
  /// stream". Replies to setpoints sent ahead and not yet received come first: receive them
  /// before calling end().
  StateMessage end();

  /// The sequence of the last message sent (0 before the first).
  std::uint64_t last_sequence() const noexcept { return sequence_; }
  const std::string& socket_path() const noexcept { return socket_path_; }

 private:
  void send_setpoint();  // encodes setpoint_ into send_buffer_ and sends it as one datagram
  void close() noexcept;

  std::string socket_path_;
  std::chrono::milliseconds timeout_;
  int fd_ = -1;
  std::uint64_t sequence_ = 0;
  StateMessage initial_state_;
  Setpoint setpoint_;                         // reused: its vectors keep their capacity
  std::vector<std::uint8_t> send_buffer_;     // reused by every send
  std::vector<std::uint8_t> receive_buffer_;  // 64 KiB: far above the largest state message
};

}  // namespace ctracc::client
