#pragma once
// What was built: the project's version (CMakeLists.txt) and the git revision of the tree it was
// built from (cmake/BuildInfo.cmake), for every executable's --version.

#include <string>

namespace ctracc::app {

/// "0.1.0".
const char* version() noexcept;
/// The abbreviated commit, "-dirty" when the tree had changes, or "unknown" (no git checkout).
const char* git_revision() noexcept;
/// "ctraccd 0.1.0 (git 1a2b3c4d5e6f)".
std::string version_text(const std::string& program);

}  // namespace ctracc::app
