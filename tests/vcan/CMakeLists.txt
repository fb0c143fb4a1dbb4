# Wire-level tests over virtual CAN (label `vcan`: `ctest -L vcan` runs exactly these).
# Each runs through scripts/vcan/run: natively where the kernel has vcan, otherwise in a QEMU VM
# booting Debian's kernel (docs/TESTING.md). Inside, CTRACC_REQUIRE_VCAN=1 is set, so a test that
# would skip without vcan fails instead.

set(CTRACC_VCAN_RUN ${PROJECT_SOURCE_DIR}/scripts/vcan/run CACHE INTERNAL "vcan test runner")
# One initramfs cache per build tree; entries are keyed by content, so a rebuilt binary makes a
# new payload and everything else is reused.
set(CTRACC_VCAN_CACHE ${PROJECT_BINARY_DIR}/vcan-cache CACHE INTERNAL "vcan initramfs cache")
# The VM's clock counts guest instructions (scripts/vcan/run --icount): what the tests inside
# measure (staleness, heartbeats, the loop's period) then does not depend on how loaded the
# host is. Without it a busy CI host stalls the VM for tens of ms and the closed loop over CAN
# goes unstable on emulation artefacts. "off" gives the VM the host's clock.
set(CTRACC_VCAN_ICOUNT 0 CACHE STRING "scripts/vcan/run --icount for the vcan tests (0..10 or off)")

# ctracc_add_vcan_test(<name> COMMAND <target-or-program> [args...]
#                      [FILES <target-or-path>...] [ENV NAME=VALUE...] [OUT <dir>...]
#                      [INTERFACES vcan0,vcan1] [MODULES can-bcm,...] [CPUS n] [MEMORY mb]
#                      [TIMEOUT s] [LABELS extra...])
# Registers CTest test <name> (labels: vcan + LABELS) running COMMAND with the vcan interfaces
# up (default vcan0). A target name as COMMAND or in FILES stands for its binary. FILES are the
# other binaries and data files COMMAND needs in the VM (same absolute paths; shared libraries
# come along); OUT directories are copied back from the VM. TIMEOUT (default 120 s) bounds the
# command; CTest gets 120 s more for building the initramfs and booting. CPUS (default 1) is
# also the test's PROCESSORS count for `ctest -j`.
function(ctracc_add_vcan_test name)
  cmake_parse_arguments(PARSE_ARGV 1 V "" "CPUS;MEMORY;TIMEOUT;INTERFACES;MODULES"
                        "COMMAND;FILES;ENV;OUT;LABELS")
  if(V_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "ctracc_add_vcan_test(${name}): unexpected arguments '${V_UNPARSED_ARGUMENTS}'")
  endif()
  if(NOT V_COMMAND)
    message(FATAL_ERROR "ctracc_add_vcan_test(${name}): COMMAND is required")
  endif()
  foreach(var CPUS:1 MEMORY:1024 TIMEOUT:120 INTERFACES:vcan0)
    string(REPLACE ":" ";" pair ${var})
    list(GET pair 0 key)
    list(GET pair 1 default)
    if(NOT DEFINED V_${key})
      set(V_${key} ${default})
    endif()
  endforeach()
  if(NOT V_CPUS MATCHES "^[1-9][0-9]*$" OR NOT V_TIMEOUT MATCHES "^[1-9][0-9]*$")
    message(FATAL_ERROR "ctracc_add_vcan_test(${name}): CPUS and TIMEOUT must be positive integers")
  endif()

  list(POP_FRONT V_COMMAND program)
  if(TARGET ${program})
    set(program $<TARGET_FILE:${program}>)
  endif()
  set(files "")
  foreach(f IN LISTS V_FILES)
    if(TARGET ${f})
      list(APPEND files $<TARGET_FILE:${f}>)
    else()
      list(APPEND files ${f})
    endif()
  endforeach()

  set(args --cpus ${V_CPUS} --memory ${V_MEMORY} --timeout ${V_TIMEOUT}
      --interfaces ${V_INTERFACES} --cache-dir ${CTRACC_VCAN_CACHE} --icount ${CTRACC_VCAN_ICOUNT})
  if(V_MODULES)
    list(APPEND args --modules ${V_MODULES})
  endif()
  foreach(e IN LISTS V_ENV)
    list(APPEND args --env ${e})
  endforeach()
  foreach(d IN LISTS V_OUT)
    list(APPEND args --out ${d})
  endforeach()
  if(files)
    list(APPEND args --files ${files})
  endif()

  add_test(NAME ${name} COMMAND ${CTRACC_VCAN_RUN} ${args} -- ${program} ${V_COMMAND})
  math(EXPR ctest_timeout "${V_TIMEOUT} + 120")
  set_tests_properties(${name} PROPERTIES LABELS "vcan;${V_LABELS}" TIMEOUT ${ctest_timeout}
                       PROCESSORS ${V_CPUS})
endfunction()

# can-utils sends and dumps frames; the bytes must come back exactly (1 vCPU, the CI default).
find_program(CTRACC_CANSEND cansend)
find_program(CTRACC_CANDUMP candump)
if(CTRACC_CANSEND AND CTRACC_CANDUMP)
  ctracc_add_vcan_test(vcan_smoke COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh vcan0
                       FILES ${CTRACC_CANSEND} ${CTRACC_CANDUMP} CPUS 1 TIMEOUT 60)
  # The runner itself: exit status, output streams, --env, --out, timeout and failure codes;
  # and its native path, exercised inside the VM (where the kernel does have vcan).
  add_test(NAME vcan_run_contract
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_contract.sh ${CTRACC_VCAN_RUN} ${CTRACC_VCAN_CACHE})
  # The runner tests check a shell script, so the sanitizer pass of scripts/test skips them.
  set_tests_properties(vcan_run_contract PROPERTIES LABELS "vcan;no_sanitizer" TIMEOUT 600)
  find_program(CTRACC_UNSHARE unshare)
  find_program(CTRACC_TIMEOUT timeout)
  if(CTRACC_UNSHARE AND CTRACC_TIMEOUT)
    ctracc_add_vcan_test(vcan_run_native
      COMMAND ${CTRACC_VCAN_RUN} --mode native --interfaces vcan0,vcan1 --
              ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh vcan1
      FILES ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh ${CTRACC_CANSEND} ${CTRACC_CANDUMP}
            ${CTRACC_UNSHARE} ${CTRACC_TIMEOUT}
      TIMEOUT 60 LABELS no_sanitizer)
  endif()
else()
  message(STATUS "can-utils not found: vcan_smoke is not registered (scripts/bootstrap installs it)")
endif()

# The SocketCAN link's own test (tests/hal): it skips without vcan, so here it runs with vcan up
# and CTRACC_REQUIRE_VCAN=1, where skipping would be a failure.
if(TARGET test_socketcan_link)
  ctracc_add_vcan_test(vcan_socketcan_link COMMAND test_socketcan_link
                       INTERFACES vcan0,vcan1 CPUS 1 TIMEOUT 120)
endif()

# ctracc-plantd and ctraccd as separate processes on vcan0 (tests/plantd/plantd_vcan_test.cpp):
# the paper scenario tracked with both protocols, and every injected fault latched by the
# daemon. One VM per group, each well under a minute on one vCPU. Release pass only
# (no_sanitizer): under ASan the pair cannot keep a 250 Hz loop inside QEMU TCG; the same
# emulation runs under ASan in tests/plantd's in-memory tests.
if(TARGET test_plantd_vcan)
  set(CTRACC_PLANTD_VCAN_FILES ctracc-plantd ctraccd ctraccctl
      ${PROJECT_SOURCE_DIR}/tests/fixtures/config/socketcan_cia402.yaml
      ${PROJECT_SOURCE_DIR}/tests/fixtures/config/socketcan_cia402_brakes.yaml
      ${PROJECT_SOURCE_DIR}/tests/fixtures/config/socketcan_cia402_teach.yaml
      ${PROJECT_SOURCE_DIR}/tests/fixtures/config/socketcan_mit.yaml
      ${PROJECT_SOURCE_DIR}/config/urdf/two_link_paper.urdf
      ${PROJECT_SOURCE_DIR}/config/urdf/two_link_paper_nominal.urdf)
  ctracc_add_vcan_test(vcan_plantd_tracking
    COMMAND test_plantd_vcan --gtest_filter=PlantdVcan.*TracksThePaperScenario
    FILES ${CTRACC_PLANTD_VCAN_FILES} CPUS 1 TIMEOUT 90 LABELS no_sanitizer)
  ctracc_add_vcan_test(vcan_plantd_cia402_faults
    COMMAND test_plantd_vcan --gtest_filter=PlantdVcan.Cia402*Latches*
    FILES ${CTRACC_PLANTD_VCAN_FILES} CPUS 1 TIMEOUT 90 LABELS no_sanitizer)
  ctracc_add_vcan_test(vcan_plantd_recovery
    COMMAND test_plantd_vcan
            --gtest_filter=PlantdVcan.MitDriveFault*:PlantdVcan.*Dropped*:PlantdVcan.*DaemonDies*
    FILES ${CTRACC_PLANTD_VCAN_FILES} CPUS 1 TIMEOUT 90 LABELS no_sanitizer)
  # The motion interface through the CiA 402 power state machine: enable, move, disable with
  # the emulated drives' brakes; teach with a simulated hand; ctraccctl sdo while disabled.
  ctracc_add_vcan_test(vcan_plantd_motion
    COMMAND test_plantd_vcan
            --gtest_filter=PlantdVcan.Cia402EnableMoveDisable*:PlantdVcan.Cia402Sdo*:PlantdVcan.Cia402Teach*
    FILES ${CTRACC_PLANTD_VCAN_FILES} CPUS 1 TIMEOUT 150 LABELS no_sanitizer)
  set_tests_properties(vcan_plantd_motion PROPERTIES PROCESSORS 2)
  # Drives that fail the daemon's start from power-on (SDO abort, mode stuck): ctraccd exits 1
  # naming the joint, its node and what was wrong.
  ctracc_add_vcan_test(vcan_plantd_start_faults
    COMMAND test_plantd_vcan --gtest_filter=PlantdVcan.*FailsTheStart
    FILES ${CTRACC_PLANTD_VCAN_FILES} CPUS 1 TIMEOUT 90 LABELS no_sanitizer)
  set_tests_properties(vcan_plantd_start_faults PROPERTIES PROCESSORS 2)
  # candump beside the pair: the captures of docs/PROTOCOLS.md land in <build>/tests/vcan/
  # plantd-capture/candump_{cia402,mit}.log.
  if(CTRACC_CANDUMP)
    set(capture_dir ${CMAKE_CURRENT_BINARY_DIR}/plantd-capture)
    ctracc_add_vcan_test(vcan_plantd_candump
      COMMAND test_plantd_vcan --gtest_filter=PlantdVcan.Candump*
      FILES ${CTRACC_PLANTD_VCAN_FILES} ${CTRACC_CANDUMP}
      ENV CTRACC_CANDUMP=${CTRACC_CANDUMP} CTRACC_CAPTURE_DIR=${capture_dir}
      OUT ${capture_dir} CPUS 1 TIMEOUT 90 LABELS no_sanitizer)
    set_tests_properties(vcan_plantd_candump PROPERTIES PROCESSORS 2)
  endif()
  # The host side alone (SocketCanBus in the test) against plantd: per tick, the time from the
  # write to the last reply drained (printed; in the VM it is TCG's timing, not a machine's).
  ctracc_add_vcan_test(vcan_plantd_latency
    COMMAND test_plantd_vcan --gtest_filter=PlantdVcan.TickLatency*
    FILES ${CTRACC_PLANTD_VCAN_FILES} CPUS 1 TIMEOUT 90 LABELS no_sanitizer)
  set_tests_properties(vcan_plantd_latency PROPERTIES PROCESSORS 2)
  # One vCPU each, but two processors for `ctest -j`: the real-time pair in the VM needs the
  # host's other core free of a second VM (two at once stall both beyond the staleness limit).
  set_tests_properties(vcan_plantd_tracking vcan_plantd_cia402_faults vcan_plantd_recovery
                       PROPERTIES PROCESSORS 2)
endif()
