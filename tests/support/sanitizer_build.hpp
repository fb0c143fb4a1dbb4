#pragma once
// Which sanitizer this translation unit is built with, for the test support that must know:
// CTRACC_TEST_ASAN (AddressSanitizer) and CTRACC_TEST_TSAN (ThreadSanitizer), each defined to 1
// or not at all. g++ says it with __SANITIZE_ADDRESS__ / __SANITIZE_THREAD__, clang with
// __has_feature (clang 14 defines neither of g++'s macros).

#if defined(__SANITIZE_ADDRESS__)
#define CTRACC_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CTRACC_TEST_ASAN 1
#endif
#endif

#if defined(__SANITIZE_THREAD__)
#define CTRACC_TEST_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define CTRACC_TEST_TSAN 1
#endif
#endif
