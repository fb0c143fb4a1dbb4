#pragma once
// Writes that fail half-way, for the tests of what survives one: a file-size limit
// (RLIMIT_FSIZE) makes a write(2) past it fail with EFBIG, as on a full disk, with SIGXFSZ
// ignored (as the daemon ignores it) so that the failure is an error return, not the end of the
// process.

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>

namespace ctracc::test {

/// The limit for the length of a scope in this process; the old limit and SIGXFSZ's handler
/// are restored when the scope ends, also when an assertion leaves it early.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(std::uint64_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = saved_;
    small.rlim_cur = static_cast<rlim_t>(bytes);
    active_ = setrlimit(RLIMIT_FSIZE, &small) == 0;
  }
  ~FileSizeLimit() { restore(); }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

  /// False when setrlimit refused the limit (the test cannot run as meant).
  bool active() const { return active_; }
  /// Lifts the limit before the scope ends (e.g. to read the file back).
  void restore() {
    if (restored_) return;
    restored_ = true;
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = SIG_DFL;
  bool active_ = false;
  bool restored_ = false;
};

/// The exit status of `body()` (an int) run under the limit in a child process, so that nothing
/// of it outlives the call; -1 when the child did not exit normally (a crash), -2 when it could
/// not be started, 99 when the limit could not be set.
template <typename Body>
int exit_status_under_file_size_limit(std::uint64_t limit_bytes, Body body) {
  const pid_t child = ::fork();
  if (child < 0) return -2;
  if (child == 0) {
    const FileSizeLimit limit(limit_bytes);
    _exit(limit.active() ? body() : 99);
  }
  int status = 0;
  if (::waitpid(child, &status, 0) != child || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

}  // namespace ctracc::test
