#include "ctracc/telemetry/regular_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ctracc::telemetry {

const char* file_kind(mode_t mode) noexcept {
  switch (mode & S_IFMT) {
    case S_IFREG:
      return "a regular file";
    case S_IFIFO:
      return "a FIFO";
    case S_IFSOCK:
      return "a socket";
    case S_IFDIR:
      return "a directory";
    case S_IFCHR:
      return "a character device";
    case S_IFBLK:
      return "a block device";
    case S_IFLNK:
      return "a symbolic link";
    default:
      return "an unknown kind of file";
  }
}

std::string SafeOpenResult::message(const std::string& path, const std::string& what) const {
  if (!refusal.empty()) return path + ": " + refusal;
  return path + ": " + what + ": " + std::strerror(error_number);
}

SafeOpenResult open_file_safely(const std::string& path, int flags, mode_t mode,
                                bool regular_only) noexcept {
  SafeOpenResult result;
  const int fd =
      ::open(path.c_str(),
             flags | O_NONBLOCK | O_NOCTTY | O_CLOEXEC | (regular_only ? O_NOFOLLOW : 0), mode);
  if (fd < 0) {
    result.error_number = errno;
    // ELOOP: a final symbolic link (O_NOFOLLOW); ENXIO: a FIFO opened for writing without a
    // reader, or a socket file; EISDIR: a directory opened for writing. Say what is there.
    struct stat st {};
    if ((result.error_number == ELOOP || result.error_number == ENXIO ||
         result.error_number == EISDIR || result.error_number == EWOULDBLOCK) &&
        (regular_only ? ::lstat(path.c_str(), &st) : ::stat(path.c_str(), &st)) == 0 &&
        !S_ISREG(st.st_mode)) {
      if (S_ISLNK(st.st_mode)) {
        result.refusal = "is a symbolic link, not a regular file (symbolic links are not followed)";
      } else if (regular_only || !S_ISFIFO(st.st_mode)) {
        result.refusal = std::string("is ") + file_kind(st.st_mode) + ", not a regular file";
      } else {
        result.refusal = "is a FIFO with no reader";
      }
    }
    return result;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    result.error_number = errno;
    ::close(fd);
    return result;
  }
  result.regular = S_ISREG(st.st_mode);
  const bool accepted =
      result.regular || (!regular_only && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)));
  if (!accepted) {
    result.refusal = std::string("is ") + file_kind(st.st_mode) + ", not a regular file";
    ::close(fd);
    return result;
  }
  if (result.regular) {
    const int status = ::fcntl(fd, F_GETFL);
    if (status < 0 || ::fcntl(fd, F_SETFL, status & ~O_NONBLOCK) != 0) {
      result.error_number = errno;
      ::close(fd);
      return result;
    }
  }
  result.fd = fd;
  return result;
}

}  // namespace ctracc::telemetry
