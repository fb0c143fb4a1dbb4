#include "ctracc/app/state_dir_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <thread>
#include <utility>

#include "ctracc/telemetry/regular_file.hpp"

namespace ctracc::app {
namespace {

// The PID at the start of the file; 0 when there is none (yet).
pid_t read_pid(int fd) {
  char buffer[32];
  const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
  if (n <= 0) return 0;
  std::string_view text(buffer, static_cast<std::size_t>(n));
  const auto end = text.find_first_not_of("0123456789");
  text = text.substr(0, end);
  pid_t pid = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), pid);
  return ec == std::errc{} && ptr == text.data() + text.size() && pid > 0 ? pid : 0;
}

}  // namespace

StateDirLock::StateDirLock(std::string state_dir)
    : state_dir_(std::move(state_dir)),
      path_((std::filesystem::path(state_dir_) / kFileName).string()) {
  if (state_dir_.empty()) throw StateDirLockError("state_dir: the path is empty", 0);
  if (::mkdir(state_dir_.c_str(), 0750) != 0 && errno != EEXIST) {
    throw StateDirLockError(
        state_dir_ + ": cannot create the state directory: " + std::strerror(errno), 0);
  }
  const telemetry::SafeOpenResult opened =
      telemetry::open_file_safely(path_, O_RDWR | O_CREAT, 0640, true);
  if (!opened.ok()) {
    throw StateDirLockError(opened.message(path_, "cannot open the lock file"), 0);
  }
  fd_ = opened.fd;
  int result = 0;
  do {
    result = ::flock(fd_, LOCK_EX | LOCK_NB);
  } while (result != 0 && errno == EINTR);
  if (result != 0) {
    const int error = errno;
    if (error != EWOULDBLOCK) {
      ::close(fd_);
      throw StateDirLockError(path_ + ": flock: " + std::strerror(error), 0);
    }
    // The holder writes its PID right after taking the lock: give it a moment to do so.
    pid_t holder = read_pid(fd_);
    for (int i = 0; i < 20 && holder == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      holder = read_pid(fd_);
    }
    ::close(fd_);
    throw StateDirLockError(state_dir_ + ": held by another ctraccd (pid " +
                                (holder > 0 ? std::to_string(holder) : std::string("unknown")) +
                                ")",
                            holder);
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::close(fd_);  // releases the lock
    throw StateDirLockError(path_ + ": cannot write the PID: " + std::strerror(error), 0);
  }
}

StateDirLock::~StateDirLock() {
  // Emptied before the lock goes, so that nobody reads a PID that no longer holds it. The file
  // itself stays: unlinking it would let a third daemon lock a new file while a second holds the
  // old one.
  [[maybe_unused]] const int truncated = ::ftruncate(fd_, 0);
  ::close(fd_);
}

}  // namespace ctracc::app
