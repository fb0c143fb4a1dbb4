#pragma once
// Reading a URDF file into memory with plain-word errors (private to the model module).

#include <string>

namespace ctracc::model::detail {

/// The whole text of the regular file `path`, at most kMaxUrdfBytes. Throws UrdfError
/// "PATH: reason": "cannot read: No such file or directory" (or Permission denied, ...),
/// "is a directory", "is not a regular file (a FIFO)", "is N bytes, more than ...".
/// Never blocks on a FIFO and never reads more than kMaxUrdfBytes + 1 bytes (a device such as
/// /dev/zero would otherwise fill memory).
std::string read_urdf_text(const std::string& path);

}  // namespace ctracc::model::detail
