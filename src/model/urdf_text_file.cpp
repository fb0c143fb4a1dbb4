#include "urdf_text_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>
#include <vector>

#include "ctracc/model/urdf_loader.hpp"
#include "xml_text_check.hpp"

namespace ctracc::model::detail {
namespace {

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor() { ::close(fd_); }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw UrdfError(fmt::format("{}: {}", path, reason));
}

[[noreturn]] void fail_errno(const std::string& path, int error) {
  fail(path, "cannot read: " + std::generic_category().message(error));
}

const char* kind_of(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a file";
}

[[noreturn]] void fail_size(const std::string& path, unsigned long long bytes) {
  fail(path, fmt::format("is {} bytes, more than the {} bytes (16 MiB) a URDF may have", bytes,
                         kMaxUrdfBytes));
}

}  // namespace

std::string read_urdf_text(const std::string& path) {
  // O_NONBLOCK: opening a FIFO without a writer would otherwise wait forever.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) fail_errno(path, errno);
  const FileDescriptor file(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail_errno(path, errno);
  if (S_ISDIR(st.st_mode)) fail(path, "is a directory");
  if (!S_ISREG(st.st_mode))
    fail(path, fmt::format("is not a regular file ({})", kind_of(st.st_mode)));
  if (static_cast<unsigned long long>(st.st_size) > kMaxUrdfBytes) {
    fail_size(path, static_cast<unsigned long long>(st.st_size));
  }
  // st_size only sizes the buffer: /proc files say 0, and a file may grow while it is read.
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  // On the heap: the loader may run on a thread with a 64 KiB stack.
  std::vector<char> buffer(std::size_t{64} * 1024);
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno(path, errno);
    }
    if (n == 0) break;
    text.append(buffer.data(), static_cast<std::size_t>(n));
    if (text.size() > kMaxUrdfBytes) {
      fail(path,
           fmt::format("is more than {} bytes (16 MiB), the most a URDF may have", kMaxUrdfBytes));
    }
  }
  return text;
}

}  // namespace ctracc::model::detail
