#pragma once
// The logs of previous runs (docs/OPERATIONS.md, "Telemetry log"): before the daemon opens its
// log it moves the last run's log aside, PATH -> PATH.1 -> PATH.2 ... -> PATH.keep, so that a
// restart after a crash does not truncate the crashed run's log. The oldest kept file is
// replaced; files beyond `keep` (left by a larger setting) are not touched.

#include <cstddef>
#include <string>

namespace ctracc::telemetry {

/// Moves `path` to `path`.1 after moving `path`.k to `path`.(k+1) for k = keep-1 .. 1. Nothing is
/// moved when keep is 0 (the log is then truncated, as it always was), when `path` does not exist,
/// or when it holds no data row (empty, or a header only: a start that failed before logging,
/// e.g. in a restart loop, must not push the crashed run's log out). Throws TelemetryError
/// naming the file when `path` is not a regular file ("PATH: is a FIFO, not a regular file") or
/// a rename fails. Returns true when `path` was moved.
bool rotate_previous_logs(const std::string& path, std::size_t keep);

}  // namespace ctracc::telemetry
