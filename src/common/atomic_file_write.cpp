#include "ctracc/common/atomic_file_write.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace ctracc::common {
namespace {

// Writes all of `data`, retrying short writes; errno on failure.
bool write_all(int fd, std::string_view data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = EIO;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

void write_file_atomically(const std::string& path, std::string_view content, mode_t mode) {
  const std::filesystem::path target(path);
  const std::string name = target.filename().string();
  const std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";

  // Leftovers of a write that was interrupted (e.g. by a power cut) are ours to remove.
  const std::string temp_prefix = "." + name + ".";
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* entry = ::readdir(d)) {
      const std::string entry_name = entry->d_name;
      if (entry_name.rfind(temp_prefix, 0) == 0) ::unlinkat(::dirfd(d), entry_name.c_str(), 0);
    }
    ::closedir(d);
  }

  std::string temp = (std::filesystem::path(dir) / (temp_prefix + "XXXXXX")).string();
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) {
    throw AtomicFileWriteError(fmt::format(
        "{}: not written (cannot create a temporary file in {}: {}); the previous file is "
        "unchanged",
        path, dir, std::strerror(errno)));
  }
  // Before the rename nothing of the old file has changed; the temporary file goes.
  const auto fail = [&](const char* step, bool close_fd) {
    const int error = errno;
    if (close_fd) ::close(fd);
    ::unlink(temp.c_str());
    throw AtomicFileWriteError(
        fmt::format("{}: not written ({} of {} failed: {}); the previous file is unchanged", path,
                    step, temp, std::strerror(error)));
  };
  if (::fchmod(fd, mode) != 0) fail("fchmod", true);
  if (!write_all(fd, content)) fail("write", true);
  // A write error the kernel reports late (a full disk under delayed allocation) shows here.
  if (::fsync(fd) != 0) fail("fsync", true);
  if (::close(fd) != 0) fail("close", false);
  if (::rename(temp.c_str(), path.c_str()) != 0) fail("rename", false);
  // The rename is durable only once the directory entry is on disk.
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0 || ::fsync(dir_fd) != 0) {
    const int error = errno;
    if (dir_fd >= 0) ::close(dir_fd);
    throw AtomicFileWriteError(fmt::format(
        "{}: written, but syncing the directory {} failed ({}): a power cut may lose it", path, dir,
        std::strerror(error)));
  }
  ::close(dir_fd);
}

}  // namespace ctracc::common
