#pragma once
// Replacing a small file so that a crash, a power cut or a full disk at any point leaves either
// the old file or the new one, never a mixture (docs/OPERATIONS.md, "State directory and Θ
// persistence"). Not real-time (file I/O and fsync).

#include <sys/types.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace ctracc::common {

/// write_file_atomically() failed; the message names the file, the step and the reason.
class AtomicFileWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Replaces `path` by a file holding `content` with permissions `mode`: a temporary file
/// `.NAME.XXXXXX` beside it (mkstemp), fchmod, write, fsync, rename over `path`, fsync of the
/// directory. Temporary files of an earlier write that was interrupted (the same `.NAME.`
/// prefix) are removed first. The directory must exist.
///
/// Throws AtomicFileWriteError: "PATH: not written (STEP of TEMP failed: REASON); the previous
/// file is unchanged" up to the rename, with the temporary file removed; "PATH: written, but
/// syncing the directory DIR failed (REASON): a power cut may lose it" after it.
void write_file_atomically(const std::string& path, std::string_view content, mode_t mode = 0640);

}  // namespace ctracc::common
