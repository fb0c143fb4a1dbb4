// A URDF path that is not a readable URDF file gives "PATH: reason" in plain words (TinyXML said
// "Error document empty" for most of these), and never blocks or reads without bound.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "ctracc/model/urdf_loader.hpp"

namespace {

using ctracc::model::load_urdf_file;
using ctracc::model::UrdfError;

std::string error_of(const std::string& path) {
  try {
    load_urdf_file(path);
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "no error";
}

class UrdfFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/ctracc_urdf_file_" + std::to_string(::getpid());
    ::mkdir(dir_.c_str(), 0755);
  }
  void TearDown() override {
    for (const auto& f : files_) std::remove(f.c_str());
    ::rmdir(dir_.c_str());
  }
  std::string file(const std::string& name, const std::string& contents) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << contents;
    files_.push_back(path);
    return path;
  }
  std::string dir_;
  std::vector<std::string> files_;
};

TEST_F(UrdfFile, Directory) {
  EXPECT_EQ(error_of(dir_), dir_ + ": is a directory");
}

TEST_F(UrdfFile, EmptyFile) {
  const std::string path = file("empty.urdf", "");
  EXPECT_EQ(error_of(path), path + ": is empty");
}

TEST_F(UrdfFile, BinaryFile) {
  const std::string png = file("robot.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  EXPECT_EQ(error_of(png), png + ": is not XML text (byte 0x89 at offset 0)");
  const std::string nul = file("nul.urdf", std::string("<robot name=\"r\">\0\0\0\0</robot>", 27));
  EXPECT_EQ(error_of(nul), nul + ": is not XML text (byte 0x00 at offset 16)");
}

TEST_F(UrdfFile, UnreadableFile) {
  const std::string path = file("secret.urdf", "<robot name=\"r\"/>");
  ASSERT_EQ(::chmod(path.c_str(), 0), 0);
  if (::geteuid() != 0) {
    EXPECT_EQ(error_of(path), path + ": cannot read: Permission denied");
    return;
  }
  // root reads any file: the load runs in a child that has given up root for "nobody".
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    std::string message = "could not drop root";
    if (::setgid(65534) == 0 && ::setuid(65534) == 0) message = error_of(path);
    const ssize_t written = ::write(pipe_fds[1], message.data(), message.size());
    ::_exit(written == static_cast<ssize_t>(message.size()) ? 0 : 1);
  }
  ::close(pipe_fds[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, n);
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_EQ(message, path + ": cannot read: Permission denied");
}

TEST_F(UrdfFile, FifoIsRefusedWithoutWaitingForAWriter) {
  const std::string path = dir_ + "/robot.fifo";
  ASSERT_EQ(::mkfifo(path.c_str(), 0644), 0);
  files_.push_back(path);
  EXPECT_EQ(error_of(path), path + ": is not a regular file (a FIFO)");
}

TEST_F(UrdfFile, DeviceIsRefusedWithoutReadingIt) {
  EXPECT_EQ(error_of("/dev/zero"), "/dev/zero: is not a regular file (a character device)");
}

TEST_F(UrdfFile, TooLargeFile) {
  // A sparse file: its size is what counts, it is refused before a byte is read.
  const std::string path = file("huge.urdf", "");
  const int fd = ::open(path.c_str(), O_WRONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, 16 * 1024 * 1024 + 1), 0);
  ::close(fd);
  EXPECT_EQ(error_of(path),
            path + ": is 16777217 bytes, more than the 16777216 bytes (16 MiB) a URDF may have");
}

TEST_F(UrdfFile, MissingFile) {
  EXPECT_EQ(error_of(dir_ + "/none.urdf"),
            dir_ + "/none.urdf: cannot read: No such file or directory");
}

}  // namespace
