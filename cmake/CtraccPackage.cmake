# The Debian package (scripts/package; docs/OPERATIONS.md, "Installing"): CPack's DEB
# generator over the install rules, plus what a .deb needs beyond them: man pages (help2man
# over each program's --help and --version; pandoc over docs/CONFIG.md for ctracc.yaml(5)), bash
# completion, the tmpfiles.d entry, the copyright and changelog, and the maintainer scripts of
# cmake/package/ (user and group, directories, conffile permissions; the service is not started
# by the package). Build the pages with the target `man` before `cpack`: scripts/package does.

set(ctracc_man_dir ${PROJECT_BINARY_DIR}/man)
find_program(CTRACC_HELP2MAN help2man)
find_program(CTRACC_PANDOC pandoc)
find_program(CTRACC_GZIP gzip)
# program;section;target;what it is (help2man --name)
set(ctracc_man_pages
  "ctraccd|8|ctraccd|real-time CTRACC joint-servo controller daemon"
  "ctraccctl|1|ctraccctl|control a running ctraccd through its control socket"
  "ctracc|1|ctracc|offline tools of the CTRACC joint-servo controller"
  "ctracc-plantd|8|ctracc-plantd|emulated CiA 402 and MIT drives of a simulated arm on SocketCAN"
  "ctracc-scope|8|ctracc-scope|read-only web view and Prometheus metrics of ctraccd")
set(ctracc_man_outputs)
if(CTRACC_HELP2MAN AND CTRACC_PANDOC AND CTRACC_GZIP)
  foreach(page IN LISTS ctracc_man_pages)
    string(REPLACE "|" ";" fields "${page}")
    list(GET fields 0 program)
    list(GET fields 1 section)
    list(GET fields 2 target)
    list(GET fields 3 name)
    set(out ${ctracc_man_dir}/${program}.${section}.gz)
    add_custom_command(OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${ctracc_man_dir}
      COMMAND ${CTRACC_HELP2MAN} --no-info --no-discard-stderr --section=${section}
              "--name=${name}" --output=${ctracc_man_dir}/${program}.${section}
              $<TARGET_FILE:${target}>
      COMMAND ${CTRACC_GZIP} -9nf ${ctracc_man_dir}/${program}.${section}
      DEPENDS ${target}
      COMMENT "man page ${program}(${section})" VERBATIM)
    list(APPEND ctracc_man_outputs ${out})
  endforeach()
  set(out ${ctracc_man_dir}/ctracc.yaml.5.gz)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ctracc_man_dir}
    COMMAND ${CTRACC_PANDOC} --standalone --from=gfm --to=man
            --lua-filter=${PROJECT_SOURCE_DIR}/cmake/package/tables_to_lists.lua
            --metadata=title:ctracc.yaml --metadata=section:5
            "--metadata=header:ctracc configuration" "--metadata=footer:ctracc ${PROJECT_VERSION}"
            --output=${ctracc_man_dir}/ctracc.yaml.5
            ${PROJECT_SOURCE_DIR}/cmake/package/ctracc.yaml.5.head.md
            ${PROJECT_SOURCE_DIR}/docs/CONFIG.md
    COMMAND ${CTRACC_GZIP} -9nf ${ctracc_man_dir}/ctracc.yaml.5
    DEPENDS ${PROJECT_SOURCE_DIR}/docs/CONFIG.md
            ${PROJECT_SOURCE_DIR}/cmake/package/ctracc.yaml.5.head.md
            ${PROJECT_SOURCE_DIR}/cmake/package/tables_to_lists.lua
    COMMENT "man page ctracc.yaml(5) from docs/CONFIG.md" VERBATIM)
  list(APPEND ctracc_man_outputs ${out})
  add_custom_target(man DEPENDS ${ctracc_man_outputs})
else()
  add_custom_target(man COMMAND ${CMAKE_COMMAND} -E echo
    "man pages need help2man, pandoc and gzip (scripts/bootstrap installs them)" COMMAND false)
endif()
# OPTIONAL: a plain `cmake --install` without the pages built still works.
foreach(section 1 5 8)
  set(files)
  foreach(out IN LISTS ctracc_man_outputs)
    if(out MATCHES "\\.${section}\\.gz$")
      list(APPEND files ${out})
    endif()
  endforeach()
  if(files)
    install(FILES ${files} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section} OPTIONAL)
  endif()
endforeach()

# bash completion: one file, under each program's name (bash-completion loads by command name).
foreach(program ctraccd ctraccctl ctracc ctracc-plantd ctracc-scope)
  install(FILES ${PROJECT_SOURCE_DIR}/scripts/bash-completion/ctracc
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME ${program})
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/systemd/ctracc.tmpfiles.conf DESTINATION lib/tmpfiles.d
        RENAME ctracc.conf)
install(FILES ${PROJECT_SOURCE_DIR}/cmake/package/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/docs/CONFIG.md ${PROJECT_SOURCE_DIR}/docs/PROTOCOLS.md
              ${PROJECT_SOURCE_DIR}/docs/STREAMING.md ${PROJECT_SOURCE_DIR}/README.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The changelog, compressed as Debian's policy asks (gzip -9n: reproducible).
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/package/changelog.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/package
  COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/cmake/package/changelog
          ${PROJECT_BINARY_DIR}/package/changelog
  COMMAND gzip -9nf ${PROJECT_BINARY_DIR}/package/changelog
  DEPENDS ${PROJECT_SOURCE_DIR}/cmake/package/changelog VERBATIM)
add_custom_target(package_changelog ALL DEPENDS ${PROJECT_BINARY_DIR}/package/changelog.gz)
install(FILES ${PROJECT_BINARY_DIR}/package/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME ctracc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "ctracc maintainers <maintainers@users.noreply.ctracc.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "real-time CTRACC joint-servo controller daemon")
# The synopsis is CPACK_PACKAGE_DESCRIPTION_SUMMARY; this is the extended description.
set(CPACK_PACKAGE_DESCRIPTION "ctraccd runs the CTRACC control law (computed torque, adaptive fuzzy
compensation of structured uncertainty and a robust H-infinity term, after
Chen et al. 2014) in a fixed-rate real-time loop over a SocketCAN bus of
CiA 402 or MIT-protocol drives, or an in-process simulated arm, with the
nominal dynamics from URDF and the gains from YAML. ctraccctl commands it
(enable, move, play, teach, stream, disable), ctracc-scope shows it in a
browser and to Prometheus, ctracc-plantd emulates the drives of a simulated
arm on virtual CAN, and ctracc runs the offline simulations and reports.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser: the postinst's fallback without systemd-sysusers; libjs-chart.js: the scope serves it.
# (The prerm's deb-systemd-invoke is init-system-helpers', an essential package.)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, libjs-chart.js")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd, gnuplot-nox")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "can-utils")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/cmake/package/conffiles ${PROJECT_SOURCE_DIR}/cmake/package/postinst
    ${PROJECT_SOURCE_DIR}/cmake/package/prerm ${PROJECT_SOURCE_DIR}/cmake/package/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/package)
include(CPack)
