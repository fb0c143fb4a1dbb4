find_package(GTest REQUIRED)

# The tests' own code is compiled at CTRACC_TEST_OPTIMIZATION (-O1; -O0 in the ASan + UBSan build)
# in the optimised builds, after the build type's -O2, so it wins: building is most of
# scripts/test, and gcc takes less time on a test file at a lower level (under ASan + UBSan with
# -g1, without the precompiled header: tests/control/riccati_test.cpp 70 s at -O1, 30 s at -O0;
# tests/ops/control_socket_server_test.cpp 40 and 17 s; tests/hal/socketcan_bus_test.cpp 27 and
# 12 s; 75 s at -O2 before that). What the tests exercise (the libraries, ctraccd,
# ctracc-plantd) keeps its flags: the process tests' 1 kHz loops need -O2 under the sanitizers
# (scripts/build, "asan").
add_compile_options("$<$<CONFIG:Release,RelWithDebInfo>:${CTRACC_TEST_OPTIMIZATION}>")

# Allocation counter shared by every test (tests/support/allocation_counter.hpp).
add_library(ctracc_test_support OBJECT support/allocation_counter.cpp)
target_include_directories(ctracc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(ctracc_test_support PUBLIC Eigen3::Eigen ${CMAKE_DL_LIBS} PRIVATE ctracc_build_flags)

# CTRACC_TEST_PCH: the headers nearly every test includes (GoogleTest and GoogleMock, Eigen,
# nlohmann-json, the standard library's heaviest) parsed once into a precompiled header that
# every test reuses (gcc's -include of a .gch). For the sanitizer build, which is built once and
# run: there it saves about a second of the 2-4 s a small test file takes. The release build
# stays without, so that a test that does not include what it uses still fails there.
if(CTRACC_TEST_PCH)
  add_library(ctracc_test_pch OBJECT support/precompiled_test_headers.cpp)
  target_link_libraries(ctracc_test_pch PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json
                        GTest::gmock GTest::gtest ctracc_build_flags)
  target_compile_definitions(ctracc_test_pch PRIVATE
    CTRACC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CTRACC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_precompile_headers(ctracc_test_pch PRIVATE
    <gmock/gmock.h> <gtest/gtest.h> <Eigen/Dense> <nlohmann/json.hpp>
    <algorithm> <array> <chrono> <cmath> <filesystem> <fstream> <functional> <map> <memory>
    <optional> <sstream> <string> <thread> <vector>)
endif()

# ctracc_add_test(NAME SOURCES ... LIBS ... LABELS unit|integration|vcan ...): one GoogleTest
# executable, registered as one CTest test carrying the given labels.
function(ctracc_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} ctracc_test_support GTest::gmock GTest::gtest GTest::gtest_main
                        ctracc_build_flags)
  target_compile_definitions(${name} PRIVATE
    CTRACC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CTRACC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(CTRACC_TEST_PCH)
    target_precompile_headers(${name} REUSE_FROM ctracc_test_pch)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
  if(T_ENVIRONMENT)
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${T_ENVIRONMENT}")
  endif()
endfunction()

# Test-only oracles: Orocos KDL and its URDF parser (ROS packaging, found through pkg-config).
pkg_check_modules(KDL_ORACLE IMPORTED_TARGET orocos-kdl)
find_library(KDL_PARSER_LIBRARY kdl_parser)

ctracc_add_test(test_allocation_counter SOURCES support/allocation_counter_test.cpp LABELS unit)

# Style: every C++ file formatted by the committed .clang-format.
add_test(NAME format_check COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
set_tests_properties(format_check PROPERTIES LABELS "unit;no_sanitizer")
# The module map: each module's includes of other modules are exactly its declared ctracc::
# dependencies (cmake/CheckModuleDeps.cmake, docs/ARCHITECTURE.md "Modules").
add_test(NAME module_deps_check
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P
                 ${PROJECT_SOURCE_DIR}/cmake/CheckModuleDeps.cmake)
set_tests_properties(module_deps_check PROPERTIES LABELS "unit;no_sanitizer")
# Comments and build files cite only what a clone contains (no design notes kept outside it, no
# issue numbers, no docs/ page that does not exist).
add_test(NAME citation_check COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-citations)
set_tests_properties(citation_check PROPERTIES LABELS "unit;no_sanitizer")

foreach(dir common client model control traj rt telemetry safety hal sim config app scope ops integration plantd vcan package docs)
  add_subdirectory(${dir})
endforeach()
