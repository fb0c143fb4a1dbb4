#include "ctracc/app/unix_listener.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "ctracc/app/file_descriptor.hpp"
#include "ctracc/common/errno_text.hpp"
#include "ctracc/telemetry/regular_file.hpp"

namespace ctracc::app {
namespace {

sockaddr_un socket_address(const std::string& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, path.data(), path.size());
  return address;
}

// Removes a socket file left behind by a daemon that died, after checking that no one accepts
// connections on it; refuses anything else that sits at the path.
void remove_stale_socket(const std::string& where, const std::string& path, int type) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw UnixListenerError(where + ": " + common::errno_text(errno));
  }
  if (!S_ISSOCK(st.st_mode))
    throw UnixListenerError(where + ": the path exists and is not a socket; not removing it");
  FileDescriptor probe(::socket(AF_UNIX, type | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (probe.get() < 0) throw UnixListenerError(where + ": socket(): " + common::errno_text(errno));
  const sockaddr_un address = socket_address(path);
  if (::connect(probe.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0 ||
      errno == EAGAIN || errno == EINPROGRESS) {
    // Accepted into (or refused only by a full) backlog: a process is listening.
    throw UnixListenerError(where +
                            ": another process is listening on it (is ctraccd already running?)");
  }
  // ECONNREFUSED: nobody listens; EPROTOTYPE: a socket of another type, left by someone else's
  // process that is gone too (a live one would have its own path).
  if (errno == ECONNREFUSED || errno == EPROTOTYPE) {
    if (::unlink(path.c_str()) != 0 && errno != ENOENT)
      throw UnixListenerError(
          where + ": cannot remove the stale socket file: " + common::errno_text(errno));
    return;
  }
  if (errno == ENOENT) return;  // removed meanwhile
  throw UnixListenerError(
      where + ": cannot check whether the existing socket is in use: " + common::errno_text(errno));
}

}  // namespace

UnixListener::UnixListener(std::string label, const std::string& path, int type, mode_t mode,
                           int backlog)
    : label_(std::move(label)), path_(path) {
  const std::string where = label_ + " " + path;
  if (path.empty()) throw UnixListenerError(label_ + ": the path is empty");
  if (path.size() >= sizeof(sockaddr_un{}.sun_path)) {
    throw UnixListenerError(where + ": the path is longer than " +
                            std::to_string(sizeof(sockaddr_un{}.sun_path) - 1) +
                            " bytes (the limit of a Unix socket address)");
  }
  if ((mode & ~mode_t{0777}) != 0)
    throw UnixListenerError(where +
                            ": invalid mode: only the permission bits 0777 apply to a socket");

  remove_stale_socket(where, path, type);

  FileDescriptor listener(::socket(AF_UNIX, type | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (listener.get() < 0)
    throw UnixListenerError(where + ": socket(): " + common::errno_text(errno));
  const sockaddr_un address = socket_address(path);
  // The socket file gets its mode from bind(2) itself, which creates it with 0777 & ~umask: a
  // chmod(2) of the path afterwards would follow a symbolic link that anyone who can write to
  // the directory put there in between (fchmod(2) of the socket before bind does set the mode
  // on Linux, but the umask is still applied to it, so it cannot add the group's write bit under
  // the usual 022). The umask is process-wide; setting it here is safe because the daemon makes
  // its listeners from its main thread before it starts any thread that creates files
  // (daemon_process.cpp: the loop and the telemetry writer start after them), and it is
  // restored right after the one call.
  const mode_t old_mask = ::umask(static_cast<mode_t>(~mode & 0777));
  const int bound =
      ::bind(listener.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address);
  const int bind_error = errno;
  ::umask(old_mask);
  if (bound != 0) {
    if (bind_error == ENOENT) throw UnixListenerError(where + ": its directory does not exist");
    if (bind_error == EADDRINUSE)
      throw UnixListenerError(where + ": the path was created by another process meanwhile");
    throw UnixListenerError(where + ": bind(): " + common::errno_text(bind_error));
  }
  // From here on the file is ours: remove it again if anything fails. The mode was set before
  // listen(), so nobody connects while the bits are wrong.
  struct stat st {};
  auto fail = [&](const std::string& what, int error) {
    ::unlink(path.c_str());
    throw UnixListenerError(where + ": " + what + ": " + common::errno_text(error));
  };
  if (::lstat(path.c_str(), &st) != 0) fail("lstat()", errno);
  if (!S_ISSOCK(st.st_mode)) {
    // Replaced between bind() and here by someone with write access to the directory: what is
    // there now is not ours to remove.
    throw UnixListenerError(where + ": replaced by " + telemetry::file_kind(st.st_mode) +
                            " right after bind(); not using it (who else writes to its "
                            "directory?)");
  }
  if (::listen(listener.get(), backlog) != 0) fail("listen()", errno);
  dev_ = st.st_dev;
  ino_ = st.st_ino;
  fd_ = listener.release();
}

UnixListener::~UnixListener() {
  close();
}

void UnixListener::close() noexcept {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  // Only our own file: a daemon started after us may have replaced it.
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && st.st_dev == dev_ && st.st_ino == ino_)
    ::unlink(path_.c_str());
}

}  // namespace ctracc::app
