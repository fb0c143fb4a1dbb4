# cmake -DSOURCE_DIR=<repo> -P cmake/CheckModuleDeps.cmake
# The module map of docs/ARCHITECTURE.md, enforced: every `#include "ctracc/<m>/..."` in a
# module's headers (include/ctracc/<module>/) and sources names a module the module's
# ctracc_module(...) call declares (PUBLIC_DEPS or PRIVATE_DEPS ctracc::<m>), and every declared
# ctracc:: dependency is included somewhere. Every module shares one include root, so without
# this check CMake would not see an undeclared edge (a header of another module compiles as long
# as it needs no library). Prints each mismatch with the file that causes it; fails on any.

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "CheckModuleDeps: give -DSOURCE_DIR=<the repository>")
endif()

# module -> the directory of its CMakeLists.txt and sources
set(modules common client model control traj rt telemetry safety hal sim config app scope)
set(dir_hal hal)
set(dir_sim sim)
foreach(m IN LISTS modules)
  if(NOT DEFINED dir_${m})
    set(dir_${m} src/${m})
  endif()
endforeach()

set(problems "")
foreach(m IN LISTS modules)
  set(cmakelists "${SOURCE_DIR}/${dir_${m}}/CMakeLists.txt")
  if(NOT EXISTS "${cmakelists}")
    string(APPEND problems "module ${m}: no ${dir_${m}}/CMakeLists.txt\n")
    continue()
  endif()
  file(READ "${cmakelists}" text)
  # The ctracc_module(<m> ...) calls up to their closing parentheses: the module's library, and
  # where a module is built as several libraries (app: one per executable family), each
  # ctracc_module(<m>_<family> ...) too; the module's dependencies are those of them all.
  string(REGEX MATCHALL "ctracc_module\\(${m}(_[a-z]+)?[ \t\n][^)]*\\)" call "${text}")
  if(NOT call)
    string(APPEND problems "module ${m}: no ctracc_module(${m} ...) in ${dir_${m}}/CMakeLists.txt\n")
    continue()
  endif()
  string(REGEX MATCHALL "ctracc::[a-z_]+" declared_tokens "${call}")
  set(declared "")
  foreach(t IN LISTS declared_tokens)
    string(REPLACE "ctracc::" "" d "${t}")
    # ctracc::<module>_<family> is a library of <module>: its headers are ctracc/<module>/.
    string(REGEX REPLACE "^([a-z]+)_[a-z]+$" "\\1" d "${d}")
    if(NOT d STREQUAL m)
      list(APPEND declared "${d}")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES declared)

  file(GLOB_RECURSE files
       "${SOURCE_DIR}/include/ctracc/${m}/*.hpp"
       "${SOURCE_DIR}/${dir_${m}}/*.hpp" "${SOURCE_DIR}/${dir_${m}}/*.cpp"
       "${SOURCE_DIR}/${dir_${m}}/*.cpp.in")
  set(used "")
  foreach(f IN LISTS files)
    file(STRINGS "${f}" includes REGEX "^[ \t]*#[ \t]*include[ \t]+\"ctracc/[a-z_]+/")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE ".*\"ctracc/([a-z_]+)/.*" "\\1" other "${line}")
      if(other STREQUAL m)
        continue()
      endif()
      list(FIND declared "${other}" at)
      if(at EQUAL -1)
        file(RELATIVE_PATH rel "${SOURCE_DIR}" "${f}")
        string(APPEND problems
               "module ${m}: ${rel} includes ctracc/${other}/, but ${dir_${m}}/CMakeLists.txt does "
               "not declare ctracc::${other}\n")
      endif()
      list(APPEND used "${other}")
    endforeach()
  endforeach()
  foreach(d IN LISTS declared)
    list(FIND used "${d}" at)
    if(at EQUAL -1)
      string(APPEND problems
             "module ${m}: ${dir_${m}}/CMakeLists.txt declares ctracc::${d}, which none of its "
             "files includes\n")
    endif()
  endforeach()
endforeach()

if(problems)
  message(FATAL_ERROR "module dependencies differ from the includes:\n${problems}")
endif()
list(LENGTH modules count)
message(STATUS "module dependencies: the includes of all ${count} modules match their declared ctracc:: dependencies")
