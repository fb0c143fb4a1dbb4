#pragma once
// An owned file descriptor, closed by the destructor (the socket servers' listeners, clients
// and eventfds), so that no early return or exception leaks one.

#include <unistd.h>

#include <utility>

namespace ctracc::app {

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd = -1) noexcept : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const noexcept { return fd_; }
  /// Gives the descriptor up: the caller closes it.
  int release() noexcept { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace ctracc::app
