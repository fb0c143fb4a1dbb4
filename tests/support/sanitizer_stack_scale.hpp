#pragma once
// How much more stack the sanitizer builds need than the release build, for the tests that run
// code on the daemon's smallest thread stacks (loop.other_thread_stack_kib, at least 64 KiB).

#include <cstddef>

#include "sanitizer_build.hpp"

namespace ctracc::test {

#if defined(CTRACC_TEST_ASAN) || defined(CTRACC_TEST_TSAN)
// AddressSanitizer surrounds every stack object with red zones (about 3x the stack, its
// documentation says), and ThreadSanitizer's frames grow too: the sanitizer builds run the
// small-stack tests with 4x the stack. A recursion on input depth still overflows that (3000
// levels need megabytes), and an ASan-built ctraccd with 64 KiB ended silently at its first
// reload (measured here).
inline constexpr std::size_t kStackScale = 4;
#else
inline constexpr std::size_t kStackScale = 1;
#endif

}  // namespace ctracc::test
