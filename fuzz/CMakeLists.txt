# libFuzzer harnesses (docs/TESTING.md, "Fuzzing"): one executable fuzz_<target> per target,
# built with -DCTRACC_FUZZ=ON by clang++-14 (the instrumentation flags are set for every target
# in cmake/CtraccBuildFlags.cmake). scripts/fuzz builds and runs them with their seed corpus
# (corpus/<target>/) and dictionary (dict/<target>.dict).

# ctracc_fuzz_target(TARGET LIBS ...): fuzz_<TARGET> from targets/<TARGET>.cpp.
set(CTRACC_FUZZ_TARGETS "")
function(ctracc_fuzz_target name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} targets/${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS} ctracc_build_flags)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE CTRACC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(CTRACC_FUZZ_TARGETS ${CTRACC_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

# CAN frame codecs (hal/protocol, hal/can).
ctracc_fuzz_target(nmt LIBS ctracc::hal)
ctracc_fuzz_target(sync LIBS ctracc::hal)
ctracc_fuzz_target(emcy LIBS ctracc::hal)
ctracc_fuzz_target(sdo LIBS ctracc::hal)
ctracc_fuzz_target(pdo LIBS ctracc::hal)
ctracc_fuzz_target(cia402 LIBS ctracc::hal)
ctracc_fuzz_target(mit LIBS ctracc::hal)
ctracc_fuzz_target(can_error_frame LIBS ctracc::hal)
# Files and requests from outside the process.
ctracc_fuzz_target(config LIBS ctracc::config)
ctracc_fuzz_target(urdf LIBS ctracc::model)
ctracc_fuzz_target(control_request LIBS ctracc::app)
ctracc_fuzz_target(telemetry_csv LIBS ctracc::telemetry)
ctracc_fuzz_target(theta_store LIBS ctracc::app_daemon)
ctracc_fuzz_target(stream_message LIBS ctracc::client)

# `ninja fuzzers` builds all of them (scripts/fuzz).
set(fuzz_executables ${CTRACC_FUZZ_TARGETS})
list(TRANSFORM fuzz_executables PREPEND fuzz_)
add_custom_target(fuzzers DEPENDS ${fuzz_executables})
