// StateDirLock: one ctraccd per state directory, checked with real processes (flock belongs to
// the open file description, so two processes and two opens in one process must both conflict).

#include "ctracc/app/state_dir_lock.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <optional>
#include <string>

#include "../app/run_command.hpp"
#include "socket_test_support.hpp"

namespace ctracc::app {
namespace {

using test::read_whole_file;
using test::TempDirectory;

std::string error_of(const std::string& state_dir) {
  try {
    StateDirLock lock(state_dir);
  } catch (const StateDirLockError& e) {
    return e.what();
  }
  return "(locked)";
}

// A child process that holds the lock until told to go (or killed).
class LockingChild {
 public:
  explicit LockingChild(const std::string& state_dir) {
    int ready[2], go[2];
    if (::pipe(ready) != 0 || ::pipe(go) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::close(ready[0]);
      ::close(go[1]);
      char status = 'l';
      std::optional<StateDirLock> lock;
      try {
        lock.emplace(state_dir);
      } catch (const std::exception&) {
        status = 'e';
      }
      [[maybe_unused]] ssize_t n = ::write(ready[1], &status, 1);
      char c;
      n = ::read(go[0], &c, 1);  // until the parent writes or exits
      lock.reset();
      ::_exit(status == 'l' ? 0 : 1);
    }
    ::close(ready[1]);
    ::close(go[0]);
    go_ = go[1];
    char status = 0;
    locked_ = ::read(ready[0], &status, 1) == 1 && status == 'l';
    ::close(ready[0]);
  }
  ~LockingChild() { finish(); }
  pid_t pid() const { return pid_; }
  bool locked() const { return locked_; }
  int finish() {
    if (pid_ <= 0) return -1;
    ::close(go_);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = 0;
    return status;
  }
  void kill() { ::kill(pid_, SIGKILL); }

 private:
  pid_t pid_ = 0;
  int go_ = -1;
  bool locked_ = false;
};

TEST(StateDirLock, CreatesTheDirectoryAndWritesItsPid) {
  TempDirectory dir;
  const std::string state = dir.file("state");
  {
    StateDirLock lock(state);
    EXPECT_EQ(lock.path(), state + "/ctraccd.lock");
    EXPECT_EQ(test::file_mode(state), 0750u & ~test::current_umask());
    EXPECT_EQ(read_whole_file(lock.path()), std::to_string(::getpid()) + "\n");
  }
  EXPECT_EQ(read_whole_file(state + "/ctraccd.lock"), "") << "emptied when released";
  EXPECT_EQ(error_of(state), "(locked)") << "and free again";
}

// The defect: two daemons on one state directory both ran. Now the second is refused with the
// first one's PID.
TEST(StateDirLock, ASecondProcessIsRefusedWithTheHoldersPid) {
  TempDirectory dir;
  LockingChild holder(dir.path());
  ASSERT_TRUE(holder.locked());
  EXPECT_THAT(
      [&] { StateDirLock lock(dir.path()); },
      ::testing::Throws<StateDirLockError>(::testing::AllOf(
          ::testing::Property("what", &StateDirLockError::what,
                              ::testing::StrEq(dir.path() + ": held by another ctraccd (pid " +
                                               std::to_string(holder.pid()) + ")")),
          ::testing::Property("holder", &StateDirLockError::holder, holder.pid()))))
      << "locked a directory another process holds";
  const int status = holder.finish();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(error_of(dir.path()), "(locked)") << "free once the holder is gone";
}

// However the holder ends (SIGKILL here, a crash alike), the kernel releases the lock: no stale
// lock file to remove by hand, even though the dead PID is still written in it.
TEST(StateDirLock, AKilledHolderLeavesNoStaleLock) {
  TempDirectory dir;
  LockingChild holder(dir.path());
  ASSERT_TRUE(holder.locked());
  const pid_t pid = holder.pid();
  holder.kill();
  const int status = holder.finish();
  EXPECT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(read_whole_file(dir.file("ctraccd.lock")), std::to_string(pid) + "\n");
  StateDirLock lock(dir.path());
  EXPECT_EQ(read_whole_file(lock.path()), std::to_string(::getpid()) + "\n");
}

// flock is per open file description: a second StateDirLock in the same process opens the file
// again and is refused as well (with our own PID); it is not silently shared.
TEST(StateDirLock, ASecondLockInTheSameProcessIsRefusedToo) {
  TempDirectory dir;
  std::optional<StateDirLock> first(std::in_place, dir.path());
  EXPECT_EQ(error_of(dir.path()),
            dir.path() + ": held by another ctraccd (pid " + std::to_string(::getpid()) + ")");
  first.reset();
  EXPECT_EQ(error_of(dir.path()), "(locked)");
}

TEST(StateDirLock, PathsThatCannotBeLockedSayWhy) {
  TempDirectory dir;
  EXPECT_EQ(error_of(dir.file("a/b")),
            dir.file("a/b") + ": cannot create the state directory: No such file or directory");
  test::write_file(dir.file("plain"), "x");
  EXPECT_EQ(error_of(dir.file("plain")),
            dir.file("plain/ctraccd.lock") + ": cannot open the lock file: Not a directory");
  EXPECT_EQ(error_of(""), "state_dir: the path is empty");
  // A FIFO at the lock path is refused at once (opening it read-write would not block, but it
  // is no lock file); so is a symbolic link planted there.
  const std::string fifo_dir = dir.file("fifo");
  std::filesystem::create_directories(fifo_dir);
  ASSERT_EQ(::mkfifo((fifo_dir + "/ctraccd.lock").c_str(), 0600), 0);
  EXPECT_EQ(error_of(fifo_dir), fifo_dir + "/ctraccd.lock: is a FIFO, not a regular file");
  const std::string link_dir = dir.file("link");
  std::filesystem::create_directories(link_dir);
  std::filesystem::create_symlink(dir.file("plain"), link_dir + "/ctraccd.lock");
  EXPECT_EQ(error_of(link_dir),
            link_dir +
                "/ctraccd.lock: is a symbolic link, not a regular file (symbolic links "
                "are not followed)");
  EXPECT_EQ(read_whole_file(dir.file("plain")), "x");
}

}  // namespace
}  // namespace ctracc::app
