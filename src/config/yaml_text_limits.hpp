#pragma once
// Limits checked on the text of a configuration file before yaml-cpp parses it. yaml-cpp's
// parser recurses once (several frames) per nesting level; the daemon reloads its file on
// threads with loop.other_thread_stack_kib of stack (64 KiB at least), so the nesting depth is
// bounded here, by an iterative scan, before any recursion can happen (docs/CONFIG.md, "Limits").

#include <cstddef>
#include <string>
#include <string_view>

namespace ctracc::config::detail {

/// A configuration file is at most this large (the shipped ones are a few KiB).
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;

/// Deepest nesting of collections accepted: block mappings and sequences by indentation, `- `
/// entries, and flow `[` `{`. The deepest shipped file nests 9 levels.
inline constexpr int kMaxNestingDepth = 32;

/// Throws ConfigError "FILE: line N: nested deeper than 32 levels" when the text nests deeper
/// than kMaxNestingDepth. Iterative, on the raw text: brackets inside quoted scalars, block
/// scalars (| >), plain scalars and comments do not count. Conservative: a `- ` entry counts as
/// a level of its own, so a file it passes nests at most that deep for yaml-cpp.
void check_nesting_depth(std::string_view text, const std::string& file);

/// The deepest nesting the same scan finds, without a limit (for tests against yaml-cpp).
int nesting_depth(std::string_view text);

}  // namespace ctracc::config::detail
