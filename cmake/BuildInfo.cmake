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
  # CMake configures again when this git file (HEAD, or the branch ref HEAD names) changes.
  function(ctracc_configure_depends_on_git_path name)
    execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --git-path "${name}"
                    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                    OUTPUT_VARIABLE f OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(f AND NOT IS_ABSOLUTE "${f}")
      set(f "${PROJECT_SOURCE_DIR}/${f}")
    endif()
    if(f AND EXISTS "${f}")
      set_property(DIRECTORY "${PROJECT_SOURCE_DIR}" APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${f}")
    endif()
  endfunction()
  ctracc_configure_depends_on_git_path(HEAD)
  execute_process(COMMAND "${GIT_EXECUTABLE}" symbolic-ref -q HEAD
                  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                  OUTPUT_VARIABLE head_ref OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(head_ref)
    ctracc_configure_depends_on_git_path("${head_ref}")
  endif()
endif()
configure_file("${PROJECT_SOURCE_DIR}/src/app/build_info.cpp.in"
               "${PROJECT_BINARY_DIR}/generated/build_info.cpp" @ONLY)
