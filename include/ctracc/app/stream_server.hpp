#pragma once
// The setpoint stream's endpoint (docs/STREAMING.md): a Unix SOCK_SEQPACKET socket served by its
// own thread, never the loop's. One client owns the stream at a time; each of its setpoints is
// decoded and checked here (format, sequence, time stamps, interval, limits), completed with
// differenced velocities and accelerations, and queued for the loop through the daemon's
// StreamChannel; the reply goes out once the loop has published the tick that took it. A second
// client is refused; a bad setpoint ends the stream with its reason, and the loop decelerates
// the arm to hold.

#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "ctracc/app/unix_listener.hpp"

namespace ctracc::app {

class Daemon;

struct StreamServerOptions {
  std::string path;
  mode_t mode = 0660;
  double max_interval_s = 0.1;  ///< streaming.max_interval_s
  /// How long a reply waits for the loop to take its setpoint before the stream is refused.
  double loop_wait_s = 0.25;
};

/// Counters since start (any thread).
struct StreamServerStats {
  std::uint64_t connections = 0;      ///< accepted as the stream's owner
  std::uint64_t busy_refusals = 0;    ///< connections refused: another client owned the stream
  std::uint64_t setpoints = 0;        ///< setpoints queued for the loop
  std::uint64_t refused_streams = 0;  ///< streams ended with a reason other than the client's end
};

class StreamServer {
 public:
  using Options = StreamServerOptions;
  /// Binds the socket (UnixListenerError, naming the path) and starts the thread. `daemon` must
  /// have a stream channel and outlive the server.
  StreamServer(Daemon& daemon, Options options);
  ~StreamServer();  ///< stops the thread, closes the client, removes the socket file
  StreamServer(const StreamServer&) = delete;
  StreamServer& operator=(const StreamServer&) = delete;

  const std::string& path() const noexcept { return listener_.path(); }
  StreamServerStats stats() const noexcept;

 private:
  class Session;
  void run() noexcept;

  Daemon& daemon_;
  Options options_;
  UnixListener listener_;
  int wake_fd_ = -1;  // eventfd: the destructor wakes the poll
  std::thread thread_;
  std::atomic<std::uint64_t> connections_{0}, busy_refusals_{0}, setpoints_{0}, refused_streams_{0};
};

}  // namespace ctracc::app
