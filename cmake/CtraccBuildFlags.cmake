# Compiler flags shared by every ctracc target.

# Eigen's runtime allocation guard is compiled into every translation unit, so that a test can
# prove that a real-time function allocates nothing (Eigen::internal::set_is_malloc_allowed).
# The check is one branch per allocation; outside tests allocation stays allowed.
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)

# The default build type and Release flags (-O2) are in CtraccFlagDefaults.cmake: CMake has to
# read them before project() creates the cache entries, so that a user's value is kept.

add_library(ctracc_build_flags INTERFACE)
target_compile_options(ctracc_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${CTRACC_WERROR}>:-Werror>)

if((CTRACC_SANITIZE AND CTRACC_TSAN) OR (CTRACC_FUZZ AND CTRACC_TSAN))
  message(FATAL_ERROR "CTRACC_TSAN cannot be combined with CTRACC_SANITIZE or CTRACC_FUZZ "
                      "(ThreadSanitizer and AddressSanitizer exclude each other)")
endif()

if(CTRACC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ThreadSanitizer (docs/TESTING.md, "ThreadSanitizer"); scripts/build tsan uses clang++-14.
# With g++ 12 it builds, but libtsan's 768 KiB of per-thread static TLS leaves no room in the
# daemon's 256 KiB thread stacks (pthread_create fails with EINVAL). For gcc, -Wtsan (TSan does
# not model std::atomic_thread_fence) is silenced: the sequence locks that use fences
# (rt/loop_statistics, rt/latency_histogram, app/loop_snapshot) keep every shared field in a
# std::atomic, so there is no plain access for TSan to misjudge.
if(CTRACC_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-tsan)
  endif()
  add_link_options(-fsanitize=thread)
  # The test support's allocation counter (tests/support/allocation_counter.cpp) interposes
  # malloc unless it is told that a sanitizer allocator is present; under TSan that interposed,
  # instrumented malloc runs before TSan is initialised and crashes every test at start-up. With
  # this macro it counts through __sanitizer_install_malloc_and_free_hooks, which libtsan
  # provides as libasan does.
  add_compile_definitions(CTRACC_TEST_ASAN=1)
endif()

# libFuzzer harnesses (fuzz/, docs/TESTING.md "Fuzzing"): every library gets libFuzzer's coverage
# instrumentation (fuzzer-no-link) with ASan + UBSan; only the harness executables link
# libFuzzer itself (-fsanitize=fuzzer, in fuzz/CMakeLists.txt). UBSan findings abort, so that
# libFuzzer records them as crashes.
if(CTRACC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CTRACC_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14), not "
                        "${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ctracc_module(NAME SOURCES ... DEPS ...): a static library per module, headers under include/.
function(ctracc_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(ctracc_${name} STATIC ${M_SOURCES})
  add_library(ctracc::${name} ALIAS ctracc_${name})
  target_include_directories(ctracc_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
  target_link_libraries(ctracc_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS}
                        ctracc_build_flags)
  # CTRACC_UNITY_BUILD: the module's sources compiled a batch at a time, so that the headers
  # and the templates they instantiate (Eigen, fmt, nlohmann-json, yaml-cpp) are compiled once
  # per batch rather than once per file: ctracc, ctraccd, ctraccctl and ctracc-plantd took 260
  # s of CPU instead of 472 (Release, g++ 12). For the sanitizer and fuzz builds, which are
  # built once and run; the release build stays file by file, so that a source that does not
  # include what it uses still fails there. The hot path's -O3 files are compiled on their own
  # (CMake leaves files with their own COMPILE_OPTIONS out of the batches).
  set_target_properties(ctracc_${name} PROPERTIES UNITY_BUILD ${CTRACC_UNITY_BUILD})
endfunction()

# ctracc_hot_path_sources(TARGET FILE ...): the per-tick hot path's sources of TARGET at -O3 in
# every optimised build type (Release, RelWithDebInfo; per configuration with a multi-config
# generator), after the build type's own -O2. Debug and MinSizeRel keep their flags. A file that
# is not a source of TARGET is an error, so that a renamed file cannot lose -O3 unnoticed.
function(ctracc_hot_path_sources target)
  get_target_property(sources ${target} SOURCES)
  foreach(file IN LISTS ARGN)
    if(NOT file IN_LIST sources)
      message(FATAL_ERROR "ctracc_hot_path_sources: ${file} is not a source of ${target}")
    endif()
  endforeach()
  set_property(SOURCE ${ARGN} TARGET_DIRECTORY ${target} APPEND
               PROPERTY COMPILE_OPTIONS $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
endfunction()
