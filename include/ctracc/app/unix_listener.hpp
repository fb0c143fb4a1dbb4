#pragma once
// A listening Unix-domain socket file, created safely: a stale file nobody listens on is
// removed, anything else at the path is refused; the file's mode comes from bind(2) itself
// (never a chmod that could follow a symbolic link); the file is removed on close only if it is
// still the one this listener created. Shared by the control socket and the setpoint stream.

#include <sys/types.h>

#include <stdexcept>
#include <string>

namespace ctracc::app {

/// Thrown when the socket cannot be made: the message starts with the listener's label and path.
class UnixListenerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class UnixListener {
 public:
  /// `label` starts every error message ("control socket", "stream socket"); `type` is
  /// SOCK_STREAM or SOCK_SEQPACKET. The descriptor is non-blocking and close-on-exec. Sets the
  /// process umask for the one bind(2) call: call it before threads that create files start.
  UnixListener(std::string label, const std::string& path, int type, mode_t mode, int backlog);
  ~UnixListener();  ///< close()
  UnixListener(const UnixListener&) = delete;
  UnixListener& operator=(const UnixListener&) = delete;

  int fd() const noexcept { return fd_; }
  const std::string& path() const noexcept { return path_; }
  /// Closes the socket and removes its file if it is still the one created here. Idempotent.
  void close() noexcept;

 private:
  std::string label_, path_;
  int fd_ = -1;
  dev_t dev_ = 0;
  ino_t ino_ = 0;
};

}  // namespace ctracc::app
