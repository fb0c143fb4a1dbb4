// write_file_atomically: the new content and mode on success, and on every failure the old file
// intact with no temporary file left: a write that fails half-way (a file-size limit, and a
// full tmpfs where mounting one is allowed), a directory we may not write, a parent that is a
// regular file, a rename over a directory.

#include "ctracc/common/atomic_file_write.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../app/run_command.hpp"
#include "../ops/socket_test_support.hpp"
#include "file_size_limit.hpp"

namespace ctracc::common {
namespace {

namespace fs = std::filesystem;
using test::read_whole_file;
using test::TempDirectory;
using testing::HasSubstr;
using testing::StartsWith;

std::vector<std::string> leftovers(const std::string& dir, const std::string& name) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind("." + name + ".", 0) == 0) names.push_back(n);
  }
  return names;
}

// The message of the AtomicFileWriteError `write` throws; "" (and a test failure) when it does
// not throw.
template <typename Write>
std::string error_of(Write write) {
  try {
    write();
  } catch (const AtomicFileWriteError& e) {
    return e.what();
  }
  ADD_FAILURE() << "the write went through";
  return "";
}

TEST(AtomicFileWrite, WritesAndReplacesWithTheMode) {
  TempDirectory dir;
  const std::string path = dir.file("state.json");
  write_file_atomically(path, "first\n");
  EXPECT_EQ(read_whole_file(path), "first\n");
  EXPECT_EQ(test::file_mode(path), 0640u) << "the default mode";
  write_file_atomically(path, std::string(100000, 'x'), 0600);
  EXPECT_EQ(read_whole_file(path), std::string(100000, 'x'));
  EXPECT_EQ(test::file_mode(path), 0600u);
  write_file_atomically(path, "");
  EXPECT_EQ(read_whole_file(path), "");
  EXPECT_TRUE(leftovers(dir.path(), "state.json").empty());
}

TEST(AtomicFileWrite, LeftoversOfAnInterruptedWriteAreRemovedOthersKept) {
  TempDirectory dir;
  test::write_file(dir.file(".state.json.AbC123"), "{\"half");
  test::write_file(dir.file(".other.json.AbC123"), "another file's");
  test::write_file(dir.file("state.json.bak"), "the user's");
  write_file_atomically(dir.file("state.json"), "new");
  EXPECT_TRUE(leftovers(dir.path(), "state.json").empty());
  EXPECT_TRUE(fs::exists(dir.file(".other.json.AbC123")));
  EXPECT_TRUE(fs::exists(dir.file("state.json.bak")));
}

TEST(AtomicFileWrite, TheOldFileSurvivesAWriteThatFailsHalfWay) {
  TempDirectory dir;
  const std::string path = dir.file("state.json");
  write_file_atomically(path, "old content\n");
  // write() fails with EFBIG after the first 4 KiB of the new file.
  const int status = test::exit_status_under_file_size_limit(4096, [&] {
    try {
      write_file_atomically(path, std::string(10000, 'n'));
    } catch (const AtomicFileWriteError& e) {
      const std::string what = e.what();
      return what.rfind(path + ": not written (write of " + dir.path() + "/.state.json.", 0) == 0 &&
                     what.find("File too large); the previous file is unchanged") !=
                         std::string::npos
                 ? 0
                 : 2;
    }
    return 1;  // the write went through: the limit did not bite
  });
  EXPECT_EQ(status, 0) << "1: written despite the limit, 2: wrong message";
  EXPECT_EQ(read_whole_file(path), "old content\n");
  EXPECT_TRUE(leftovers(dir.path(), "state.json").empty()) << "the partial file is removed";
}

TEST(AtomicFileWrite, TheOldFileSurvivesAFullDisk) {
  TempDirectory dir;
  // A 64 KiB tmpfs of our own, in a mount namespace of this test process only, so that it goes
  // with the process however the test ends. Needs CAP_SYS_ADMIN (root outside a container).
  if (::unshare(CLONE_NEWNS) != 0) GTEST_SKIP() << "no mount namespace: " << std::strerror(errno);
  ASSERT_EQ(::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr), 0)
      << std::strerror(errno);
  const std::string disk = dir.file("disk");
  fs::create_directory(disk);
  if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=64k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs: " << std::strerror(errno);
  const std::string path = disk + "/state.json";
  const std::string old_content(20000, 'o');
  write_file_atomically(path, old_content);
  // 20 KB old + 60 KB new does not fit 64 KiB: the new file fails with ENOSPC part-way.
  const std::string what = error_of([&] { write_file_atomically(path, std::string(60000, 'n')); });
  EXPECT_THAT(what, StartsWith(path + ": not written ("));
  EXPECT_THAT(what, HasSubstr("No space left on device); the previous file is unchanged"));
  EXPECT_EQ(read_whole_file(path), old_content);
  EXPECT_TRUE(leftovers(disk, "state.json").empty()) << "the partial file is removed";
  // The space is free again: a write that fits goes through.
  write_file_atomically(path, std::string(30000, 'f'));
  EXPECT_EQ(read_whole_file(path), std::string(30000, 'f'));
  EXPECT_EQ(::umount(disk.c_str()), 0);
}

TEST(AtomicFileWrite, AParentThatIsARegularFileIsAnError) {
  TempDirectory dir;
  test::write_file(dir.file("plain"), "a file, not a directory");
  const std::string path = dir.file("plain/state.json");
  const std::string what = error_of([&] { write_file_atomically(path, "new"); });
  EXPECT_EQ(what, path + ": not written (cannot create a temporary file in " + dir.file("plain") +
                      ": Not a directory); the previous file is unchanged");
  EXPECT_EQ(read_whole_file(dir.file("plain")), "a file, not a directory");
}

TEST(AtomicFileWrite, AMissingDirectoryIsAnError) {
  TempDirectory dir;
  const std::string what =
      error_of([&] { write_file_atomically(dir.file("missing/state.json"), "new"); });
  EXPECT_THAT(what, HasSubstr("cannot create a temporary file in " + dir.file("missing") +
                              ": No such file or directory"));
}

TEST(AtomicFileWrite, ARenameThatFailsLeavesNoTemporaryFile) {
  TempDirectory dir;
  fs::create_directories(dir.file("state.json/occupied"));  // the target is a full directory
  const std::string what = error_of([&] { write_file_atomically(dir.file("state.json"), "new"); });
  EXPECT_THAT(what, HasSubstr("(rename of " + dir.path() + "/.state.json."));
  EXPECT_TRUE(fs::exists(dir.file("state.json/occupied")));
  EXPECT_TRUE(leftovers(dir.path(), "state.json").empty());
}

TEST(AtomicFileWrite, TheOldFileSurvivesADirectoryWeMayNotWrite) {
  TempDirectory dir;
  const std::string path = dir.file("state.json");
  write_file_atomically(path, "old");
  ASSERT_EQ(::chmod(dir.path().c_str(), 0555), 0);
  // Root writes into any directory: the write runs in a child that drops to user nobody.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) _exit(3);
    if (::access(dir.path().c_str(), W_OK) == 0) _exit(3);
    try {
      write_file_atomically(path, "new");
    } catch (const AtomicFileWriteError& e) {
      _exit(std::string(e.what()).find("cannot create a temporary file in " + dir.path() +
                                       ": Permission denied") != std::string::npos
                ? 0
                : 2);
    }
    _exit(1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ::chmod(dir.path().c_str(), 0700);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 3) GTEST_SKIP() << "cannot make the directory read-only for us";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: written into a read-only directory, 2: wrong message";
  EXPECT_EQ(read_whole_file(path), "old");
}

}  // namespace
}  // namespace ctracc::common
