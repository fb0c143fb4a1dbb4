# Install rules of the systemd integration and the default configuration (docs/OPERATIONS.md,
# "Installing"), included from src/app/CMakeLists.txt next to the executables' rules:
#   lib/systemd/system/ctraccd.service   the unit (paths rewritten for a prefix other than /usr)
#   lib/sysusers.d/ctracc.conf           the user and group ctracc
#   <sysconfdir>/ctracc/ctracc.yaml      config/paper/tuned.yaml with absolute URDF paths and
#                                        the daemon's socket, state and log paths (an existing
#                                        file is kept)
#   share/doc/ctracc/OPERATIONS.md
# The paths depend on the prefix given to `cmake --install --prefix`, so they are computed by a
# script that runs at install time (systemd/install_files.cmake.in). "lib" is literal: systemd
# looks in /usr/lib/systemd and /usr/local/lib/systemd, never in a multiarch libdir.
configure_file(${PROJECT_SOURCE_DIR}/systemd/install_files.cmake.in
               ${PROJECT_BINARY_DIR}/systemd/install_files.cmake @ONLY)
install(SCRIPT ${PROJECT_BINARY_DIR}/systemd/install_files.cmake)
install(FILES ${PROJECT_SOURCE_DIR}/docs/OPERATIONS.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
