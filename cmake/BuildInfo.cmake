# The version and git revision every executable prints for --version (app/build_info.hpp).
# The revision is read when CMake configures; CMake configures again whenever the checkout's
# HEAD or the branch it names moves (CMAKE_CONFIGURE_DEPENDS), so a build of a new commit
# names that commit. "-dirty": the tree had uncommitted changes to tracked files at that
# moment. Outside a git checkout (a source tarball) the revision is "unknown".
set(CTRACC_GIT_REVISION "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --short=12 HEAD
                  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                  OUTPUT_VARIABLE rev OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE rev_status ERROR_QUIET)
  if(rev_status EQUAL 0 AND rev)
    execute_process(COMMAND "${GIT_EXECUTABLE}" diff --quiet HEAD --
                    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                    RESULT_VARIABLE dirty ERROR_QUIET)
    set(CTRACC_GIT_REVISION "${rev}")
    if(NOT dirty EQUAL 0)
      string(APPEND CTRACC_GIT_REVISION "-dirty")
    endif()
  endif()
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --git-path HEAD
                  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                  OUTPUT_VARIABLE head_file OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  execute_process(COMMAND "${GIT_EXECUTABLE}" symbolic-ref -q HEAD
                  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                  OUTPUT_VARIABLE head_ref OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  foreach(f "${head_file}")
    if(f AND NOT IS_ABSOLUTE "${f}")
      set(f "${PROJECT_SOURCE_DIR}/${f}")
    endif()
    if(f AND EXISTS "${f}")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${f}")
    endif()
  endforeach()
  if(head_ref)
    execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --git-path "${head_ref}"
                    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                    OUTPUT_VARIABLE ref_file OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(ref_file AND NOT IS_ABSOLUTE "${ref_file}")
      set(ref_file "${PROJECT_SOURCE_DIR}/${ref_file}")
    endif()
    if(ref_file AND EXISTS "${ref_file}")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${ref_file}")
    endif()
  endif()
endif()
configure_file("${PROJECT_SOURCE_DIR}/src/app/build_info.cpp.in"
               "${PROJECT_BINARY_DIR}/generated/build_info.cpp" @ONLY)
