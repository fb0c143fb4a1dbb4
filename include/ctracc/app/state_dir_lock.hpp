#pragma once
// One daemon per state directory (docs/OPERATIONS.md, "State directory"): two ctraccd on one
// state_dir would both save Θ, and each save removes the other's temporary file. The daemon
// holds an exclusive flock(2) on STATE_DIR/ctraccd.lock for as long as it runs, with its PID
// written in the file for the message the second one gets. flock belongs to the open file
// description: the kernel releases it when the process exits, however it exits (no stale lock
// to clean up), and a second open of the file, even in the same process, does not get it.

#include <sys/types.h>

#include <stdexcept>
#include <string>

namespace ctracc::app {

/// The lock cannot be taken: held by another process ("STATE_DIR: held by another ctraccd
/// (pid 1234)"), or the directory or file cannot be made or opened (the path and the reason).
class StateDirLockError : public std::runtime_error {
 public:
  StateDirLockError(const std::string& message, pid_t holder)
      : std::runtime_error(message), holder_(holder) {}
  /// The PID written by the holder, 0 when the failure is not a held lock or the file holds none.
  pid_t holder() const noexcept { return holder_; }

 private:
  pid_t holder_;
};

/// RAII holder of STATE_DIR/ctraccd.lock.
class StateDirLock {
 public:
  static constexpr const char* kFileName = "ctraccd.lock";

  /// Creates `state_dir` if missing (mode 0750, one level, as ThetaStore::save does), opens or
  /// creates the lock file (0640; never blocking, never following a symbolic link, a regular file
  /// only), takes flock(LOCK_EX | LOCK_NB) and writes this process's PID into it. Throws
  /// StateDirLockError.
  explicit StateDirLock(std::string state_dir);
  /// Empties the file and releases the lock.
  ~StateDirLock();
  StateDirLock(const StateDirLock&) = delete;
  StateDirLock& operator=(const StateDirLock&) = delete;

  const std::string& state_dir() const noexcept { return state_dir_; }
  /// STATE_DIR/ctraccd.lock.
  const std::string& path() const noexcept { return path_; }

 private:
  std::string state_dir_;
  std::string path_;
  int fd_ = -1;
};

}  // namespace ctracc::app
