// The translation unit that builds the tests' precompiled header (CTRACC_TEST_PCH,
// tests/CMakeLists.txt): the headers themselves are listed there; this file adds nothing.
