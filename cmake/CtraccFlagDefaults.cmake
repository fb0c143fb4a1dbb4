# Defaults for the build type and the Release flags, read by CMake while it enables C++ (through
# CMAKE_USER_MAKE_RULES_OVERRIDE_CXX, set before project()) and before it creates their cache
# entries: a value the user gives (-D on the command line, a preset, an existing cache, the
# CMAKE_BUILD_TYPE environment variable) is kept as given.

# An optimised build with line tables when no build type is given (single-config generators).
set(CMAKE_BUILD_TYPE_INIT RelWithDebInfo)

# -O2 rather than CMake's -O3 for Release: gcc 12 at -O3 emits false -Wrestrict and
# -Wmaybe-uninitialized warnings inside libstdc++'s std::string (gcc PR 105329, 105651), which
# -Werror would turn into build failures. Debian builds its libraries (KDL among them) with -O2.
# The per-tick hot path gets -O3 file by file (ctracc_hot_path_sources, CtraccBuildFlags.cmake).
set(CMAKE_CXX_FLAGS_RELEASE_INIT "-O2 -DNDEBUG")
