#include "ctracc/app/guarded_main.hpp"

#include <cstdio>
#include <exception>

namespace ctracc::app {

int guarded_main(const char* program, int (*body)(int, char**), int argc, char** argv) noexcept {
  // stdio, not iostreams: nothing here may throw, and the message must get out even when the
  // exception was std::bad_alloc.
  const auto report = [program](const char* what) {
    std::fprintf(stderr, "%s: internal error: %s\n", program, what);
    std::fflush(stderr);
  };
  try {
    return body(argc, argv);
  } catch (const std::exception& e) {
    report(e.what());
  } catch (...) {
    report("an exception that is not a std::exception");
  }
  return kExitUncaughtException;
}

}  // namespace ctracc::app
