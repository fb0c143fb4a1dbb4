# Benchmarks (Google Benchmark). Each module's benchmarks live in bench/<module>/.
find_package(benchmark REQUIRED)
pkg_check_modules(KDL_BENCH IMPORTED_TARGET orocos-kdl)
find_library(KDL_PARSER_BENCH_LIBRARY kdl_parser)

function(ctracc_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark ctracc_build_flags)
  target_compile_definitions(${name} PRIVATE CTRACC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

foreach(dir model control rt hal stream)
  add_subdirectory(${dir})
endforeach()
