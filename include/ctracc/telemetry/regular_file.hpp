#pragma once
// Opening a file that the daemon was told to read or write (telemetry log, Θ file, lock file)
// without the two traps of a plain open(2): a FIFO with no peer blocks open() forever, and a
// symbolic link planted at the path redirects a write (as root: truncates any file). The open
// never blocks (O_NONBLOCK), never follows a final symbolic link (O_NOFOLLOW), and the opened
// object is checked with fstat(2): anything but a regular file is refused by kind, e.g.
// "is a FIFO, not a regular file".

#include <sys/types.h>

#include <string>

namespace ctracc::telemetry {

/// "a FIFO", "a socket", "a directory", "a character device", "a block device",
/// "a symbolic link", "a regular file" or "an unknown kind of file", for st_mode `mode`.
const char* file_kind(mode_t mode) noexcept;

/// What open_file_safely() did.
struct SafeOpenResult {
  int fd = -1;           ///< >= 0 when opened
  int error_number = 0;  ///< errno of the failed open(2) when refused() is empty
  std::string refusal;   ///< "is a FIFO, not a regular file" when refused for its kind
  bool regular = false;  ///< the opened file is a regular file
  bool ok() const noexcept { return fd >= 0; }
  /// "PATH: is a FIFO, not a regular file", or "PATH: <what>: <strerror>" for an open error.
  std::string message(const std::string& path, const std::string& what) const;
};

/// open(2)s `path` with `flags` (O_RDONLY, O_WRONLY | O_CREAT | O_TRUNC, ...) plus O_NONBLOCK,
/// O_NOCTTY and O_CLOEXEC, then fstat(2)s it. With `regular_only`, a final symbolic link is not
/// followed (O_NOFOLLOW) and anything but a regular file is closed again and refused by its kind
/// (O_TRUNC only ever truncates a regular file: it is ignored on FIFOs and devices). Otherwise
/// links are followed (/dev/stdout) and FIFOs, pipes and character devices are accepted too (a
/// FIFO without a reader is refused for writing: "is a FIFO with no reader").
/// A regular file's descriptor is returned blocking (O_NONBLOCK cleared); any other keeps
/// O_NONBLOCK, so that a write never waits on a reader that stalls. Never throws.
SafeOpenResult open_file_safely(const std::string& path, int flags, mode_t mode,
                                bool regular_only) noexcept;

}  // namespace ctracc::telemetry
