#include "ctracc/telemetry/log_rotation.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "ctracc/telemetry/regular_file.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {

namespace {

// True when the file has a non-blank byte after its first newline (a data row), or no newline
// within the first 64 KiB (something that is not a header only: kept, to be safe).
bool holds_data_rows(const std::string& path) {
  const SafeOpenResult opened = open_file_safely(path, O_RDONLY, 0, true);
  if (!opened.ok()) {
    throw TelemetryError(opened.message(path, "cannot read the previous telemetry log"));
  }
  char buffer[65536];
  std::size_t size = 0;
  while (size < sizeof buffer) {
    const ssize_t n = ::read(opened.fd, buffer + size, sizeof buffer - size);
    if (n > 0) {
      size += static_cast<std::size_t>(n);
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(opened.fd);
  const char* newline = static_cast<const char*>(std::memchr(buffer, '\n', size));
  if (newline == nullptr) return size > 0;
  for (const char* p = newline + 1; p < buffer + size; ++p) {
    if (*p != '\n' && *p != '\r' && *p != ' ' && *p != '\t') return true;
  }
  return false;
}

}  // namespace

bool rotate_previous_logs(const std::string& path, std::size_t keep) {
  if (keep == 0) return false;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return false;
    throw TelemetryError(path +
                         ": cannot check the previous telemetry log: " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    throw TelemetryError(path + ": is " + file_kind(st.st_mode) + ", not a regular file");
  }
  if (!holds_data_rows(path)) return false;
  auto numbered = [&](std::size_t k) { return path + "." + std::to_string(k); };
  for (std::size_t k = keep - 1; k >= 1; --k) {
    const std::string from = numbered(k);
    if (::rename(from.c_str(), numbered(k + 1).c_str()) != 0 && errno != ENOENT) {
      throw TelemetryError(from + ": cannot keep it as " + numbered(k + 1) + ": " +
                           std::strerror(errno));
    }
  }
  if (::rename(path.c_str(), numbered(1).c_str()) != 0) {
    throw TelemetryError(path + ": cannot keep the previous log as " + numbered(1) + ": " +
                         std::strerror(errno));
  }
  return true;
}

}  // namespace ctracc::telemetry
