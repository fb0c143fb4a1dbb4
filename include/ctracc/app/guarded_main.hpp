#pragma once
// The body of every executable's main: an exception that escapes a program's own handling
// (std::bad_alloc while building its command line, say) ends it with one line on stderr and
// exit status 1, not std::terminate's abort and core dump.

namespace ctracc::app {

/// The exit status of a program that ended on an uncaught exception.
inline constexpr int kExitUncaughtException = 1;

/// Returns body(argc, argv); if it throws, prints "PROGRAM: internal error: WHAT" on stderr
/// and returns kExitUncaughtException.
int guarded_main(const char* program, int (*body)(int, char**), int argc, char** argv) noexcept;

}  // namespace ctracc::app
