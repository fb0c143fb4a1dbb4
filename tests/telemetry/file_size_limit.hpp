#pragma once
// A file-size limit (RLIMIT_FSIZE) for the length of a scope: a write(2) past it fails with
// EFBIG, as on a full disk, with SIGXFSZ ignored (as the daemon ignores it) so that the failure
// is an error return, not the end of the test. Both are restored when the scope ends, also
// when an assertion leaves it early.

#include <sys/resource.h>

#include <csignal>
#include <cstdint>

namespace ctracc::telemetry::testing {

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

}  // namespace ctracc::telemetry::testing
